// Poses over time as the renderer sees them: a caller-provided sampler of world_T_body, and the
// frame timeline of DESIGN.md: frame k = 0, 1, ... shows t_k = start + k / fps for every
// t_k <= end. Times are seconds on the caller's clock (dqpose uses seconds since the first
// pose of the log).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>

namespace dqpose::render {

/// world_T_body: p_world = rotation * p_body + position.
struct Pose {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

/// world_T_body at a time in seconds. Must be callable for any time (clamp outside the data),
/// deterministic and thread-compatible (the renderer calls it from one thread at a time).
using PoseSampler = std::function<Pose(double t_s)>;

struct Timeline {
  double start_s = 0.0;
  double end_s = 0.0;
  double fps = 30.0;

  /// Slack when comparing t_k with end: half a nanosecond (pose logs have ns resolution), so
  /// that 0 + 6 / 4 <= 1.5 and 0.1 + 2 / 10 <= 0.3 both hold.
  static constexpr double kEndSlack_s = 0.5e-9;

  /// t_k = start + k / fps.
  double frameTime(std::int64_t k) const { return start_s + static_cast<double>(k) / fps; }

  /// Number of frames with t_k <= end (+ slack); 0 when end < start. Precondition: fps > 0.
  std::int64_t frameCount() const {
    if (!(end_s + kEndSlack_s >= start_s)) return 0;
    if (!((end_s - start_s) * fps < 1e15))
      return std::int64_t{1} << 50;  // absurd: callers refuse it
    auto k = static_cast<std::int64_t>((end_s - start_s) * fps);
    while (k > 0 && frameTime(k) > end_s + kEndSlack_s) --k;
    while (frameTime(k + 1) <= end_s + kEndSlack_s) ++k;
    return k + 1;
  }
};

}  // namespace dqpose::render
