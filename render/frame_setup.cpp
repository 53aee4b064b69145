#include "render/frame_setup.h"

#include <Eigen/Geometry>
#include <array>
#include <string>

#include "render/camera_framing.h"
#include "render/instance_pose.h"
#include "render/motion_blur.h"

namespace dqpose::render {
namespace {

/// The body's instance over the shutter [t - half, t + half]: quaternion keys (motionKeys).
int placeBlurredBody(WorldScene& world, double time_s, RTCGeometry inst) {
  const double half = 0.5 * world.settings.shutter / world.timeline.fps;
  std::vector<Pose> keys =
      motionKeys(world.sampler, time_s - half, time_s + half, world.body->radius(),
                 1e-3 * world.body->radius(), world.settings.motion_keys);
  for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = checkedPose(keys[i], time_s);
  // checkedPose renormalizes; keep the sign alignment motionKeys made.
  rtcSetGeometryTimeStepCount(inst, static_cast<unsigned>(keys.size()));
  for (std::size_t i = 0; i < keys.size(); ++i) {
    RTCQuaternionDecomposition qd;
    rtcInitQuaternionDecomposition(&qd);
    const Eigen::Quaterniond& q = keys[i].rotation;
    rtcQuaternionDecompositionSetQuaternion(&qd, static_cast<float>(q.w()),
                                            static_cast<float>(q.x()), static_cast<float>(q.y()),
                                            static_cast<float>(q.z()));
    rtcQuaternionDecompositionSetTranslation(&qd, static_cast<float>(keys[i].position.x()),
                                             static_cast<float>(keys[i].position.y()),
                                             static_cast<float>(keys[i].position.z()));
    rtcSetGeometryTransformQuaternion(inst, static_cast<unsigned>(i), &qd);
  }
  return static_cast<int>(keys.size());
}

/// Ghost j at t_k - (j + 1) spacing, disabled before the timeline's start.
void placeGhosts(WorldScene& world, FrameState& frame) {
  frame.ghost_normal.resize(static_cast<std::size_t>(world.settings.ghosts),
                            Eigen::Matrix3f::Identity());
  for (int j = 0; j < world.settings.ghosts; ++j) {
    RTCGeometry ghost = world.ghost_instances[static_cast<std::size_t>(j)].get();
    const double t = frame.time_s - (j + 1) * world.ghost_spacing_s;
    if (t >= world.timeline.start_s - Timeline::kEndSlack_s) {
      const std::array<float, 12> m = columnMajor3x4(checkedPose(world.sampler(t), t));
      rtcSetGeometryTransform(ghost, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
      frame.ghost_normal[static_cast<std::size_t>(j)] = normalMatrix(m);
      rtcEnableGeometry(ghost);
    } else {
      rtcDisableGeometry(ghost);
    }
    rtcCommitGeometry(ghost);
  }
}

}  // namespace

void setUpFrame(WorldScene& world, std::int64_t k, FrameState& frame) {
  const RenderSettings& settings = world.settings;
  frame.seed = static_cast<std::uint32_t>(static_cast<std::uint64_t>(k) & 0xffffffffu);
  frame.time_s = world.timeline.frameTime(k);
  PinholeCamera camera = settings.camera;
  if (settings.follow_distance > 0) {
    camera.world_p_camera =
        followPosition(camera, checkedPose(world.sampler(frame.time_s), frame.time_s).position,
                       settings.follow_distance);
  }
  RTCGeometry inst = world.body_instance.get();
  if (world.blur) {
    frame.motion_keys = placeBlurredBody(world, frame.time_s, inst);
  } else {
    const Pose pose = checkedPose(world.sampler(frame.time_s), frame.time_s);
    const std::array<float, 12> m = columnMajor3x4(pose);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
    frame.body_normal = normalMatrix(m);
    frame.motion_keys = 1;
    if (world.body_frame) {
      // body_T_camera = (world_T_body)^-1 world_T_camera: the same pixels, seen from the body.
      PinholeCamera in_body = camera;
      const Eigen::Quaterniond body_R_world = pose.rotation.conjugate();
      in_body.world_R_camera = body_R_world * camera.world_R_camera;
      in_body.world_p_camera = body_R_world * (camera.world_p_camera - pose.position);
      frame.basis = in_body.rayBasis();
      frame.key_trace = (body_R_world.cast<float>() * world.key_world).normalized();
      frame.body_normal = Eigen::Matrix3f::Identity();
    }
  }
  if (!world.body_frame) {
    frame.basis = camera.rayBasis();
    frame.key_trace = world.key_world;
  }
  rtcCommitGeometry(inst);
  placeGhosts(world, frame);
  rtcCommitScene(world.world.get());
  world.device->check("placing the body for frame " + std::to_string(k));
}

}  // namespace dqpose::render
