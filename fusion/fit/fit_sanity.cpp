#include "fusion/fit/fit_sanity.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "fusion/interp/time_grid.h"
#include "fusion/io/input_error.h"

namespace dqpose::fusion {
namespace {

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[320];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

std::string streamName(const StreamReport& s) { return s.kind + " '" + s.path + "'"; }

/// Per-axis RMS of v's deviation from its mean over the samples with keep[j].
double signalRms(const std::vector<Eigen::Vector3d>& v, const std::vector<char>& keep) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t j = 0; j < v.size(); ++j)
    if (keep[j]) sum += v[j], ++n;
  if (n == 0) return 0.0;
  const Eigen::Vector3d mean = sum / static_cast<double>(n);
  double sq = 0.0;
  for (std::size_t j = 0; j < v.size(); ++j)
    if (keep[j]) sq += (v[j] - mean).squaredNorm();
  return std::sqrt(sq / (3.0 * static_cast<double>(n)));
}

void checkFinite(const FitResult& r, std::vector<std::string>* out) {
  auto finite = [](const Eigen::Ref<const Eigen::MatrixXd>& m) { return m.allFinite(); };
  bool ok = finite(r.gravity) && finite(r.gyro_intrinsics) && finite(r.accel_intrinsics);
  for (const Eigen::Vector3d& b : r.gyro_bias) ok = ok && finite(b);
  for (const Eigen::Vector3d& b : r.accel_bias) ok = ok && finite(b);
  for (const StreamReport& s : r.streams)
    ok = ok && std::isfinite(s.rotation_sigma) && std::isfinite(s.translation_sigma) &&
         std::isfinite(s.sigma) && std::isfinite(s.rotation_rms) &&
         std::isfinite(s.translation_rms) && std::isfinite(s.rms);
  ok = ok && std::isfinite(r.final_cost);
  if (!ok)
    out->push_back(
        "the fit diverged: its noise levels, residuals, biases or gravity are not finite");
}

}  // namespace

std::vector<std::string> fitContradictions(const FitInputs& inputs, const FitResult& result,
                                           bool imu_checks) {
  std::vector<std::string> out;
  checkFinite(result, &out);

  // 1, 2: the trajectory at the pose times and on a grid over the poses' coverage (the span may
  // reach further, where the IMU alone says where the body went), against their bounding box.
  std::vector<std::int64_t> times;
  std::int64_t first = result.span_end_ns, last = result.span_begin_ns;
  Eigen::AlignedBox3d box;
  for (const PoseStream& s : inputs.streams) {
    for (std::size_t k = 0; k < s.log.size(); ++k) {
      if (s.log.t_ns[k] < result.span_begin_ns || s.log.t_ns[k] > result.span_end_ns) continue;
      times.push_back(s.log.t_ns[k]);
      first = std::min(first, s.log.t_ns[k]);
      last = std::max(last, s.log.t_ns[k]);
      if (!s.rotation_only) box.extend(s.log.position[k]);
    }
  }
  if (first < last) {
    const std::vector<std::int64_t> grid = timeGrid(first, last, kSanityGridHz);
    times.insert(times.end(), grid.begin(), grid.end());
  }
  if (result.trajectory && !times.empty()) {
    std::sort(times.begin(), times.end());
    times.erase(std::unique(times.begin(), times.end()), times.end());
    const PoseLog fused = sampleTrajectory(result, times, /*clamp=*/true);
    const double margin =
        box.isEmpty() ? 0.0 : std::max(kSanityBoxMarginM, kSanityBoxGrowth * box.diagonal().norm());
    double worst = 0.0;
    std::size_t worst_k = 0;
    bool finite = true;
    for (std::size_t k = 0; k < fused.size(); ++k) {
      if (!fused.position[k].allFinite() || !fused.rotation[k].coeffs().allFinite()) {
        finite = false;
        continue;
      }
      if (box.isEmpty()) continue;
      const double outside = box.exteriorDistance(fused.position[k]);
      if (outside > worst) worst = outside, worst_k = k;
    }
    if (!finite) out.push_back("the fit diverged: the fused trajectory is not finite");
    if (worst > margin)
      out.push_back(format(
          "the fused position at %.3f s lies %.3g m outside the bounding box of the pose streams "
          "(allowed: %.3g m): the trajectory contradicts the poses",
          1e-9 * static_cast<double>(fused.t_ns[worst_k] - result.origin_ns), worst, margin));
  }

  // 3, 4, 5: per stream.
  std::vector<char> in_span;
  if (inputs.imu) {
    in_span.resize(inputs.imu->size());
    for (std::size_t j = 0; j < inputs.imu->size(); ++j) {
      const std::int64_t t = inputs.imu->t_ns[j] - result.time_offset_ns;
      in_span[j] = t >= result.span_begin_ns && t <= result.span_end_ns;
    }
  }
  for (const StreamReport& s : result.streams) {
    const double n = static_cast<double>(std::max<std::size_t>(s.samples, 1));
    const double rejected = static_cast<double>(s.rejected) / n;
    const bool imu = s.kind == "gyro" || s.kind == "accel";
    if (!imu && rejected > kSanityMaxPoseRejected)
      out.push_back(
          streamName(s) +
          format(": %.0f of %.0f poses (%.3g %%) disagree with the fit by more than 10 sigma "
                 "(allowed: %.3g %%): the fused trajectory contradicts this stream",
                 static_cast<double>(s.rejected), static_cast<double>(s.samples), 100.0 * rejected,
                 100.0 * kSanityMaxPoseRejected));
    if (!imu || !inputs.imu || !imu_checks) continue;
    const char* unit = s.kind == "gyro" ? "rad/s" : "m/s^2";
    if (rejected > kSanityMaxImuGated)
      out.push_back(
          streamName(s) +
          format(
              ": %.0f of %.0f samples (%.3g %%) were gated out as glitches "
              "(allowed: %.3g %%): the IMU contradicts the poses (units, extrinsic, clock offset?)",
              static_cast<double>(s.rejected), static_cast<double>(s.samples), 100.0 * rejected,
              100.0 * kSanityMaxImuGated));
    const double signal =
        signalRms(s.kind == "gyro" ? inputs.imu->gyro : inputs.imu->accel, in_span);
    if (signal > kSanityMinSignalNoise * s.white_sigma &&
        s.rms > kSanityMaxImuResidualRatio * signal)
      out.push_back(streamName(s) + ": the fit leaves a residual RMS of " + num(s.rms) + " " +
                    unit + ", " + num(s.rms / signal) +
                    " of the measured signal's own variation (" + num(signal) + " " + unit +
                    "; allowed: " + num(kSanityMaxImuResidualRatio) +
                    "): the IMU does not match the poses (wrong extrinsic, units or clock offset, "
                    "or another recording?)");
  }
  return out;
}

void requireConsistentFit(const FitInputs& inputs, const FitResult& result, bool imu_checks) {
  const std::vector<std::string> c = fitContradictions(inputs, result, imu_checks);
  if (c.empty()) return;
  std::string message = "the fit contradicts its inputs, nothing written: " + c.front();
  for (std::size_t k = 1; k < c.size(); ++k) message += "; " + c[k];
  throw InputError(message);
}

}  // namespace dqpose::fusion
