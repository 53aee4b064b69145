// The scenes of the interpolation golden images (test_golden_interpolation.cpp): fixed keyframes
// with large rotations, a near-pi step and antipodal sign flips in the input, every method of
// dq::PoseInterpolator on them, and the two pictures of each: (a) the sphere view of the rotation
// curve, (b) spot strobed at 12 in-between poses with the path drawn.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ostream>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "render/image_output.h"
#include "render/renderer.h"
#include "render/sphere_view.h"
#include "render/timeline.h"

namespace dqpose::test {

/// Keyframes world_T_body at t = 0, 1, ..., 5 s, as a user's file would hold them.
struct Keyframes {
  std::vector<double> t_s;
  std::vector<Eigen::Quaterniond>
      rotation;  ///< input signs: two antipodal flips (see goldenKeyframes)
  std::vector<Eigen::Vector3d> position;
};

/// The golden keyframes: key 0 turns spot upright (body y to world z); then steps of 110, 150,
/// 172 (near pi), 140 and 110 degrees about changing world axes, the middle three about nearby
/// axes (the interpolating B-spline needs control-point steps below pi, dq/bspline_interpolate.h);
/// positions on a zigzag from x = -4 to 4. Every key is given on the side of its predecessor
/// except key 3, given as -q: the input flips sign from key 2 to 3 and again from 3 to 4.
Keyframes goldenKeyframes();

/// One method of the golden set, with the file-name stem of its references.
struct GoldenMethod {
  std::string name;   ///< "nlerp", ..., "bspline_split", "bspline_dq"
  std::string label;  ///< legend title, as `dqpose render --sphere` labels it ("bspline k=4 split")
  dq::PoseInterpolatorOptions options;
};
std::vector<GoldenMethod> goldenMethods();
/// gtest prints a method by its name.
inline void PrintTo(const GoldenMethod& m, std::ostream* os) { *os << m.name; }

/// world_T_body(t) of the keys interpolated with `options` (dq::PoseInterpolator, clamped ends).
render::PoseSampler interpolatedSampler(const Keyframes& keys,
                                        const dq::PoseInterpolatorOptions& options);

/// (a) The sphere view of `sampler` over the keys' span, titled `label`: 400x300, the default
/// camera, dots every 0.1 s.
render::Image sphereImage(const Keyframes& keys, const render::PoseSampler& sampler,
                          const std::string& label);

/// (b) spot (scaled to 0.36) at the midpoints of 12 equal parts of the span, the path drawn with
/// the keyframes marked, seen from above: 400x240. Spot's Y-up body frame stands upright at key 0.
render::Image strobeImage(const Keyframes& keys, const render::PoseSampler& sampler);

/// How the goldens are written: over an opaque white background, zlib level 9.
render::OutputOptions goldenOutput();

}  // namespace dqpose::test
