#include "render/world_scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "render/camera_framing.h"
#include "render/curve_geometry.h"
#include "render/direction_math.h"
#include "render/errors.h"
#include "render/instance_pose.h"
#include "render/motion_blur.h"

namespace dqpose::render {

void WorldScene::validate() const {
  const RenderSettings& s = settings;
  if (s.spp < 1 || s.spp > kMaxSpp) throw InputError("spp must be 1.." + std::to_string(kMaxSpp));
  if (!std::isfinite(s.shutter) || s.shutter < 0)
    throw InputError("motion blur shutter must be >= 0 and finite");
  if (s.motion_keys != 0 && (s.motion_keys < 2 || s.motion_keys > kMaxMotionKeys)) {
    throw InputError("motion keys must be 0 (automatic) or 2.." + std::to_string(kMaxMotionKeys));
  }
  if (s.ghosts < 0 || s.ghosts > kMaxGhosts)
    throw InputError("ghosts must be 0.." + std::to_string(kMaxGhosts));
  if (!std::isfinite(s.ghost_spacing_s) || s.ghost_spacing_s < 0)
    throw InputError("ghost spacing must be >= 0");
  if (s.strobe_times_s.size() > static_cast<std::size_t>(kMaxStrobes)) {
    throw InputError("strobe: at most " + std::to_string(kMaxStrobes) + " poses");
  }
  for (double t : s.strobe_times_s) {
    if (!std::isfinite(t)) throw InputError("strobe: times must be finite");
  }
  if (!s.strobe_times_s.empty() && (s.shutter > 0 || s.ghosts > 0)) {
    throw InputError("strobe: cannot be combined with motion blur or ghosts");
  }
  if (!std::isfinite(s.path_radius) || s.path_radius < 0)
    throw InputError("path radius must be >= 0");
  if (!std::isfinite(s.path_width_px) || s.path_width_px < 0)
    throw InputError("path width must be >= 0");
  if (!std::isfinite(s.follow_distance) || s.follow_distance < 0 ||
      s.follow_distance > kMaxCoordinate) {
    throw InputError("follow distance must be >= 0 and at most 1e12 m");
  }
  if (s.shading.ao_samples < 0 || s.shading.ao_samples > kMaxAoSamples) {
    throw InputError("ao samples must be 0.." + std::to_string(kMaxAoSamples));
  }
  if (!std::isfinite(s.shading.ao_radius) || s.shading.ao_radius < 0)
    throw InputError("ao radius must be >= 0");
  if (s.threads < 0) throw InputError("threads must be >= 0");
  if (!(std::isfinite(timeline.fps) && timeline.fps > 0)) throw InputError("fps must be positive");
  if (!std::isfinite(timeline.start_s) || !std::isfinite(timeline.end_s))
    throw InputError("start and end must be finite");
  if (!sampler) throw InputError("no trajectory sampler");
}

EmbreeGeometry WorldScene::makeInstance(RTCScene child, unsigned mask, int role) {
  static const std::array<float, 12> identity = columnMajor3x4(Pose{});
  EmbreeGeometry instance = newGeometry(*device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(instance.get(), child);
  rtcSetGeometryMask(instance.get(), mask);
  rtcSetGeometryTransform(instance.get(), 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity.data());
  rtcCommitGeometry(instance.get());
  const unsigned id = rtcAttachGeometry(world.get(), instance.get());
  if (id >= role_of.size()) role_of.resize(id + 1, -1);
  role_of[id] = role;
  return instance;
}

void WorldScene::build(BodyModel model) {
  body = std::make_unique<BodyScene>(*device, std::move(model));
  scale = static_cast<float>(std::max(body->radius(), 1e-6));
  ao_radius = settings.shading.ao_radius > 0 ? settings.shading.ao_radius : 0.5f * scale;
  ghost_spacing_s = settings.ghost_spacing_s > 0 ? settings.ghost_spacing_s : 4.0 / timeline.fps;
  // The body origin's path over the frames: for the overlay, the automatic camera, the ground.
  TrajectoryPath samples;
  if ((settings.draw_trajectory || settings.auto_camera || settings.ground) &&
      timeline.frameCount() > 0) {
    const double t1 = timeline.frameTime(timeline.frameCount() - 1);
    samples = sampleTrajectoryPath(sampler, timeline.start_s, std::max(t1, timeline.end_s),
                                   settings.path_knot_times_s);
  }
  const bool placed_camera = settings.auto_camera || settings.follow_distance > 0;
  if (samples.points.empty() &&
      (placed_camera || settings.ground)) {  // one frame: the pose at the start
    samples.points.push_back(checkedPose(sampler(timeline.start_s), timeline.start_s).position);
    samples.times_s.push_back(timeline.start_s);
  }
  frameCamera(samples);
  key_world = safeNormalize(
      (settings.camera.world_R_camera.cast<float>() * settings.shading.key_direction_camera),
      Eigen::Vector3f(0, 0, -1));

  world = newScene(*device);
  body_instance = makeInstance(body->scene(), kMaskBody, kRoleBody);
  if (settings.draw_trajectory && timeline.frameCount() > 0 && samples.points.size() >= 2)
    buildPath(samples);
  for (int j = 0; j < settings.ghosts; ++j) {
    ghost_instances.push_back(makeInstance(body->scene(), ghostMask(j), kRoleGhost0 + j));
    rtcDisableGeometry(ghost_instances.back().get());
  }
  for (std::size_t j = 0; j < settings.strobe_times_s.size(); ++j) {
    const double t = settings.strobe_times_s[j];
    const std::array<float, 12> m = columnMajor3x4(checkedPose(sampler(t), t));
    strobe_instances.push_back(
        makeInstance(body->scene(), kMaskBody, kRoleStrobe0 + static_cast<int>(j)));
    rtcSetGeometryTransform(strobe_instances.back().get(), 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                            m.data());
    rtcCommitGeometry(strobe_instances.back().get());
    strobe_normal.push_back(normalMatrix(m));
    const float w = settings.strobe_times_s.size() > 1
                        ? static_cast<float>(j) / (settings.strobe_times_s.size() - 1)
                        : 0.0f;
    strobe_color.push_back((1.0f - w) * settings.shading.strobe_first_color +
                           w * settings.shading.strobe_last_color);
  }
  if (!strobe_instances.empty()) rtcDisableGeometry(body_instance.get());
  if (settings.ground) {
    buildGround(samples);
    makeInstance(ground->scene(), kMaskGround, kRoleGround);
  }
  ghost_alpha.assign(static_cast<std::size_t>(settings.ghosts), 0.0f);
  for (int j = 0; j < settings.ghosts; ++j) {
    ghost_alpha[static_cast<std::size_t>(j)] =
        settings.shading.ghost_opacity *
        (1.0f - static_cast<float>(j) / static_cast<float>(settings.ghosts));
  }
  rtcCommitScene(world.get());
  device->check("building the scene");
  body_frame = !blur && !path && !ground && settings.ghosts == 0 && strobe_instances.empty();
  trace_scene = body_frame ? body->scene() : world.get();
}

void WorldScene::buildPath(const TrajectoryPath& samples) {
  Eigen::AlignedBox3d box;
  for (const auto& p : samples.points) box.extend(p);
  float radius = settings.path_radius;
  if (settings.path_width_px > 0) {
    const PinholeCamera& cam = settings.camera;
    const double depth =
        settings.follow_distance > 0
            ? settings.follow_distance
            : (cam.world_R_camera.conjugate() * (box.center() - cam.world_p_camera)).z();
    radius = static_cast<float>(0.5 * settings.path_width_px * std::abs(depth) / cam.fx);
  }
  if (radius <= 0) {
    radius = static_cast<float>(std::max(0.02 * body->radius(), 0.002 * box.sizes().norm()));
    if (!(radius > 0)) radius = 1e-3f;
  }
  std::vector<Eigen::Vector3d> marks;
  if (settings.mark_path_knots) {
    for (double t : settings.path_knot_times_s) {
      if (t >= samples.times_s.front() && t <= samples.times_s.back())
        marks.push_back(checkedPose(sampler(t), t).position);
    }
    // Knots closer than two mark diameters (median) are a sampled curve, not keyframes: no marks.
    if (marks.size() >= 3 && medianStep(marks) < 4.0 * PathScene::kKnotMarkRadius * radius)
      marks.clear();
  }
  path = std::make_unique<PathScene>(*device, samples, radius, marks);
  makeInstance(path->scene(), kMaskPath, kRolePath);
}

std::vector<Eigen::Vector3d> WorldScene::placedBodyCorners(const TrajectoryPath& samples) const {
  const Eigen::AlignedBox3f& b = body->bounds();
  std::vector<Eigen::Vector3d> corners;
  const std::size_t stride = std::max<std::size_t>(1, samples.times_s.size() / 500);
  for (std::size_t i = 0; i < samples.times_s.size(); i += stride) {
    const Pose pose = checkedPose(sampler(samples.times_s[i]), samples.times_s[i]);
    for (int c = 0; c < 8; ++c) {
      corners.push_back(
          pose.rotation * b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c)).cast<double>() +
          pose.position);
    }
  }
  return corners;
}

void WorldScene::frameCamera(const TrajectoryPath& samples) {
  PinholeCamera& cam = settings.camera;
  if (settings.auto_camera) {
    cam.world_R_camera = autoViewRotation(samples.points);
    if (settings.follow_distance <= 0) placeToSeeAll(cam, placedBodyCorners(samples), 0.0);
  }
  if (settings.follow_distance > 0) {
    cam.world_p_camera = followPosition(cam, samples.points.front(), settings.follow_distance);
  }
  if (settings.auto_camera || settings.follow_distance > 0) cam.validate();  // a placed camera
}

void WorldScene::buildGround(const TrajectoryPath& samples) {
  // Under the lowest corner of the body's box over the sampled poses.
  Eigen::AlignedBox3d placed;
  for (const Eigen::Vector3d& p : placedBodyCorners(samples)) placed.extend(p);
  Eigen::AlignedBox2d xy(placed.min().head<2>(), placed.max().head<2>());
  const double grow = 0.35 * xy.sizes().maxCoeff() + 2.0 * body->radius();
  xy.extend(xy.min() - Eigen::Vector2d::Constant(grow));
  xy.extend(xy.max() + Eigen::Vector2d::Constant(grow));
  ground = std::make_unique<GroundScene>(*device, xy, placed.min().z());
  settings.shading.shadows = true;
}

Eigen::Matrix3f WorldScene::bodyNormalMatrixAt(float time) const {
  std::array<float, 12> m{};
  rtcGetGeometryTransform(body_instance.get(), time, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
  return normalMatrix(m);
}

}  // namespace dqpose::render
