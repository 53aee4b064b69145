// A camera ray as Embree's stream calls take it (the renderer's tiles and bench_render's bare
// loop build their rays with this one function, so both trace the same rays).
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <limits>

namespace dqpose::render {

/// `r` set to a ray from `origin` along the unit `dir` at shutter time `time`, unbounded, every
/// mask bit, no hit yet; `id` is its index in the stream.
inline void setCameraRay(RTCRayHit& r, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                         float time, unsigned id) {
  r.ray.org_x = origin.x();
  r.ray.org_y = origin.y();
  r.ray.org_z = origin.z();
  r.ray.tnear = 0.0f;
  r.ray.dir_x = dir.x();
  r.ray.dir_y = dir.y();
  r.ray.dir_z = dir.z();
  r.ray.time = time;
  r.ray.tfar = std::numeric_limits<float>::infinity();
  r.ray.mask = 0xffffffffu;
  r.ray.id = id;
  r.ray.flags = 0;
  r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  r.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace dqpose::render
