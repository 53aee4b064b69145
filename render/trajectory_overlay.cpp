#include "render/trajectory_overlay.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "render/curve_geometry.h"
#include "render/errors.h"

namespace dqpose::render {

std::vector<double> curveSampleTimes(double t0_s, double t1_s,
                                     const std::vector<double>& extra_times_s, double rate_hz,
                                     int max_points) {
  std::vector<double> times;
  if (!(t1_s > t0_s) || !std::isfinite(t0_s) || !std::isfinite(t1_s)) return times;
  const double span = t1_s - t0_s;
  const double wanted = std::ceil(span * std::max(rate_hz, 1.0));
  const int segments =
      static_cast<int>(std::clamp(wanted, 1.0, static_cast<double>(std::max(max_points - 1, 1))));
  times.reserve(static_cast<std::size_t>(segments) + 1 + extra_times_s.size());
  for (int i = 0; i <= segments; ++i)
    times.push_back(i == segments ? t1_s : t0_s + span * i / segments);
  for (double t : extra_times_s) {
    if (t > t0_s && t < t1_s) times.push_back(t);
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

TrajectoryPath sampleTrajectoryPath(const PoseSampler& sampler, double t0_s, double t1_s,
                                    const std::vector<double>& extra_times_s, double rate_hz,
                                    int max_points) {
  TrajectoryPath path;
  for (double t : curveSampleTimes(t0_s, t1_s, extra_times_s, rate_hz, max_points)) {
    const Eigen::Vector3d p = sampler(t).position;
    if (!p.allFinite())
      throw InputError("trajectory: position at t = " + std::to_string(t) + " s is not finite");
    path.points.push_back(p);
    path.times_s.push_back(t);
  }
  return path;
}

PathScene::PathScene(EmbreeDevice& device, const TrajectoryPath& path, float radius,
                     const std::vector<Eigen::Vector3d>& knot_marks)
    : scene_(newScene(device)), times_s_(path.times_s) {
  const std::size_t n = path.points.size();
  if (n < 2 || path.times_s.size() != n)
    throw RenderError("trajectory overlay needs at least two points");
  CurveBuffers curve;
  curve.addPolyline(path.points, radius);
  attachCurves(device, scene_.get(), RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE, curve);
  if (!knot_marks.empty()) {
    std::vector<Eigen::Vector4f> marks;
    for (const Eigen::Vector3d& p : knot_marks) {
      marks.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                         static_cast<float>(p.z()), kKnotMarkRadius * radius);
    }
    marks_id_ = attachSpheres(device, scene_.get(), marks);
  }
  rtcCommitScene(scene_.get());
  device.check("building the trajectory overlay");
}

double PathScene::timeAt(unsigned segment, float u) const {
  if (times_s_.size() < 2) return 0.0;
  const std::size_t i = std::min<std::size_t>(segment, times_s_.size() - 2);
  const double w = std::clamp(static_cast<double>(u), 0.0, 1.0);
  return times_s_[i] + w * (times_s_[i + 1] - times_s_[i]);
}

}  // namespace dqpose::render
