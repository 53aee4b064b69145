// What a camera sample met (pbrt-v4's SurfaceInteraction), and its one shading rule.
//  - surfaceAt: the hit's normals (to the trace frame, facing the viewer), albedo and the key
//    light's cosine; with kFull also the point, unit geometric normal and ray offset that
//    secondary rays need;
//  - resolveHit: looks through translucent ghosts (compositing each, see renderer.h) to the
//    first opaque surface;
//  - shade: the Lambert sum of shading.h for a hit, shared by every path of the integrator.
// Header-only on purpose: the tile loops call these per pixel and must inline them.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "render/direction_math.h"
#include "render/frame_setup.h"
#include "render/shading.h"
#include "render/world_scene.h"

namespace dqpose::render {

enum class HitKind : std::uint8_t { kMiss, kBody, kPath };

/// Everything one camera sample needs between intersection and shading.
struct SampleHit {
  Eigen::Vector3f dir;
  Eigen::Vector3f position;
  Eigen::Vector3f ng;  // geometric normal, facing the viewer
  Eigen::Vector3f ns;  // shading normal, same side as ng
  Eigen::Vector3f albedo;
  Eigen::Vector3f ghost_rgb;  // premultiplied colour of the ghosts in front
  float time;
  float transmit = 1.0f;  // product of (1 - opacity) of the ghosts in front
  float key_cos;          // max(0, ns . l), 0 when the geometric normal faces away from the light
  float visible = 1.0f;   // key light not shadowed
  float ao_open = 1.0f;   // fraction of AO rays that escaped
  float eps;              // ray offset for secondary rays
  int ray;                // index of the camera ray in the tile
  HitKind kind;
};

/// (weight * light) * albedo, light = headlight * max(0, -ns . dir) + key * key_cos * visible
/// + ambient * ao_open (shading.h); weight 1 for an unoccluded surface or a ghost, the
/// transmittance of the ghosts in front otherwise.
inline Eigen::Vector3f shade(const ShadingOptions& s, const SampleHit& h, float weight) {
  const float light = s.headlight * std::max(0.0f, -h.ns.dot(h.dir)) +
                      s.key * h.key_cos * h.visible + s.ambient * h.ao_open;
  return (weight * light) * h.albedo;
}

/// Fills h's surface from the hit `rh` of an instance with `role` (h.dir and h.time set).
template <bool kFull>
inline void surfaceAt(const WorldScene& world, const FrameState& frame, const RTCRayHit& rh,
                      int role, SampleHit& h) {
  using Mat3f = Eigen::Matrix3f;
  using Vec3f = Eigen::Vector3f;
  const ShadingOptions& shading = world.settings.shading;
  const Vec3f ng_local(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  Vec3f ng;  // geometric normal in the trace frame, unnormalized, facing the viewer
  if (role == WorldScene::kRolePath) {
    h.kind = HitKind::kPath;
    ng = ng_local.dot(h.dir) > 0 ? Vec3f(-ng_local) : ng_local;
    h.ns = safeNormalize(ng, -h.dir);
    if (world.path->isKnotMark(rh.hit.geomID)) {
      h.albedo = shading.path_knot_color;
    } else {
      const double t_hit = world.path->timeAt(rh.hit.primID, rh.hit.u);
      // A strobe shows the whole path as travelled.
      const bool travelled =
          t_hit <= frame.time_s + Timeline::kEndSlack_s || !world.strobe_instances.empty();
      h.albedo = travelled ? shading.path_color : shading.path_future_color;
    }
  } else if (role == WorldScene::kRoleGround) {
    h.kind = HitKind::kBody;
    ng = h.dir.z() > 0 ? Vec3f(0, 0, -1) : Vec3f(0, 0, 1);
    h.ns = ng;
    h.albedo =
        world.ground->albedo(Vec3f(rh.ray.org_x, rh.ray.org_y, rh.ray.org_z) + rh.ray.tfar * h.dir);
  } else {
    h.kind = HitKind::kBody;
    // Normals go to the trace frame with the inverse transpose of the instance's linear part
    // (identity when tracing in the body frame).
    Mat3f at_time;
    const Mat3f* nmat = nullptr;
    if (role == WorldScene::kRoleBody) {
      if (world.blur) {
        at_time = world.bodyNormalMatrixAt(h.time);
        nmat = &at_time;
      } else if (!world.body_frame) {
        nmat = &frame.body_normal;
      }
    } else if (role >= WorldScene::kRoleStrobe0) {
      nmat = &world.strobe_normal[static_cast<std::size_t>(role - WorldScene::kRoleStrobe0)];
    } else {
      nmat = &frame.ghost_normal[static_cast<std::size_t>(role - WorldScene::kRoleGhost0)];
    }
    ng = nmat ? Vec3f(*nmat * ng_local) : ng_local;
    if (ng.dot(h.dir) > 0) ng = -ng;
    const Vec3f ns_local = world.body->smoothNormal(rh.hit.primID, rh.hit.u, rh.hit.v);
    const Vec3f ns = nmat ? Vec3f(*nmat * ns_local) : ns_local;
    const float len2 = ns.squaredNorm();
    if (len2 > 1e-30f && std::isfinite(len2)) {
      h.ns = ns * (1.0f / std::sqrt(len2));
      if (h.ns.dot(ng) < 0) h.ns = -h.ns;
    } else {
      h.ns = safeNormalize(ng, -h.dir);  // points, or a vertex normal that is unusable
    }
    h.albedo = world.body->albedo(
        rh.hit.primID, rh.hit.u, rh.hit.v,
        role >= WorldScene::kRoleStrobe0
            ? world.strobe_color[static_cast<std::size_t>(role - WorldScene::kRoleStrobe0)]
            : shading.body_color);
  }
  const float nl = h.ns.dot(frame.key_trace);
  h.key_cos = (nl > 0 && ng.dot(frame.key_trace) > 0) ? nl : 0.0f;
  if constexpr (kFull) {
    // What secondary rays need: the hit point, the unit geometric normal, an offset.
    const float t = rh.ray.tfar;
    h.ng = safeNormalize(ng, -h.dir);
    h.position = Vec3f(rh.ray.org_x, rh.ray.org_y, rh.ray.org_z) + t * h.dir;
    h.eps = 1e-4f * world.scale + 4e-6f * (h.position.cwiseAbs().maxCoeff() + t);
  }
}

/// Resolves the camera ray `first` (h.dir, h.time set) through ghosts to the first opaque
/// surface (h.kind kMiss when there is none): fills h with its surface (surfaceAt<true>) and
/// the ghosts' colour and transmittance in front of it. Returns the number of extra rays
/// traced through ghosts.
inline int resolveHit(const WorldScene& world, const FrameState& frame, const RTCRayHit& first,
                      SampleHit& h, RTCIntersectContext& ctx) {
  h.transmit = 1.0f;
  h.ghost_rgb.setZero();
  h.kind = HitKind::kMiss;
  h.visible = 1.0f;
  h.ao_open = 1.0f;
  h.key_cos = 0.0f;
  const RTCRayHit* current = &first;
  RTCRayHit again;
  unsigned mask = 0xffffffffu;
  int extra = 0;
  for (int step = 0; step <= kMaxGhosts; ++step) {
    if (current->hit.geomID == RTC_INVALID_GEOMETRY_ID) return extra;
    const int role = world.roleOf(current->hit.instID[0]);
    if (WorldScene::isOpaqueRole(role)) {
      surfaceAt<true>(world, frame, *current, role, h);
      return extra;
    }
    // A ghost: composite it, then look through it (its mask bit removed).
    const int j = role - WorldScene::kRoleGhost0;
    SampleHit g = h;
    surfaceAt<false>(world, frame, *current, role, g);
    const Eigen::Vector3f rgb = shade(world.settings.shading, g, 1.0f);
    const float a = world.ghost_alpha[static_cast<std::size_t>(j)];
    h.ghost_rgb += h.transmit * a * rgb;
    h.transmit *= 1.0f - a;
    mask &= ~WorldScene::ghostMask(j);
    again = first;
    again.ray.tfar = std::numeric_limits<float>::infinity();
    again.ray.mask = mask;
    again.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    again.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(world.world.get(), &ctx, &again);
    ++extra;
    current = &again;
  }
  h.kind = HitKind::kMiss;
  return extra;
}

}  // namespace dqpose::render
