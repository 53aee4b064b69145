// The trajectory overlay: the path of the body origin as Embree round linear curves (a tube of
// cones with round joints), and the time of every point on it, so that shading can tell the
// travelled part from the part still ahead.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "render/embree_device.h"
#include "render/timeline.h"

namespace dqpose::render {

/// Polyline of the body origin: points[i] = position(times_s[i]), times strictly increasing.
struct TrajectoryPath {
  std::vector<Eigen::Vector3d> points;
  std::vector<double> times_s;
};

/// Times to sample a curve over [t0, t1] at: `rate_hz` evenly spaced times (at least 2, at most
/// `max_points`) merged with the `extra_times_s` inside (t0, t1) (e.g. keyframe times, so a
/// polyline through them passes through the keyframes); sorted, without duplicates. Empty
/// unless t0 < t1, both finite.
std::vector<double> curveSampleTimes(double t0_s, double t1_s,
                                     const std::vector<double>& extra_times_s,
                                     double rate_hz = 240.0, int max_points = 20000);

/// Samples the body origin at curveSampleTimes(...). Throws InputError on a non-finite position.
TrajectoryPath sampleTrajectoryPath(const PoseSampler& sampler, double t0_s, double t1_s,
                                    const std::vector<double>& extra_times_s,
                                    double rate_hz = 240.0, int max_points = 20000);

/// A committed Embree scene holding the path as one RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE
/// geometry (FLOAT4 x y z radius, one UINT start index per segment), and optionally marks at
/// some of its points (the keyframes) as spheres of kKnotMarkRadius x the path radius.
class PathScene {
 public:
  static constexpr float kKnotMarkRadius = 2.2f;

  /// Precondition: path has at least 2 points. Throws RenderError on Embree failures.
  PathScene(EmbreeDevice& device, const TrajectoryPath& path, float radius,
            const std::vector<Eigen::Vector3d>& knot_marks = {});

  RTCScene scene() const { return scene_.get(); }
  /// True when Embree's geomID (inside this scene) is a knot mark, not the path.
  bool isKnotMark(unsigned geom_id) const { return geom_id == marks_id_; }

  /// Time at parameter u in [0, 1] of segment `segment` (Embree's primID and hit.u).
  double timeAt(unsigned segment, float u) const;

 private:
  EmbreeScene scene_;
  std::vector<double> times_s_;
  unsigned marks_id_ = RTC_INVALID_GEOMETRY_ID;
};

}  // namespace dqpose::render
