// Motion-blur keys: poses sampled from the trajectory inside the shutter, for Embree's
// quaternion motion blur (rtcSetGeometryTransformQuaternion). Embree interpolates between
// evenly spaced keys with SLERP on the rotation and linearly on the translation, so a curved or
// spinning motion needs enough keys to follow its true path; motionKeys picks the count.
#pragma once

#include <vector>

#include "render/timeline.h"

namespace dqpose::render {

/// Smallest and largest number of keys motionKeys chooses by itself.
inline constexpr int kMinMotionKeys = 3;
inline constexpr int kMaxMotionKeys = 129;

/// Poses at N evenly spaced times t0 + (t1 - t0) i / (N - 1), i = 0..N-1, signs of consecutive
/// quaternions aligned (dot >= 0). With fixed_count >= 2, N = fixed_count; otherwise the
/// smallest N in {3, 5, 9, ..., 129} for which key interpolation (SLERP + linear) stays within
/// `tolerance` of the sampler at the quarter points of every interval, where the error of a
/// pose is |dp| + body_radius * angle(dq) (a bound on the displacement of body points).
std::vector<Pose> motionKeys(const PoseSampler& sampler, double t0_s, double t1_s,
                             double body_radius, double tolerance, int fixed_count = 0);

/// The pose Embree's quaternion motion blur uses at u in [0, 1] between keys (SLERP + linear).
Pose interpolateKeys(const std::vector<Pose>& keys, double u);

}  // namespace dqpose::render
