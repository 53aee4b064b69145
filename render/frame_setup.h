// Setting up frame k (pbrt-v4's per-sample camera and lights, once a frame here): the frame
// time and seed, the body and ghost instances moved to their poses (motion keys with blur),
// the camera rays' basis and the key light in the frame the rays are traced in (the body frame
// when nothing else is in the scene, see WorldScene::body_frame).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "render/camera.h"
#include "render/world_scene.h"

namespace dqpose::render {

/// What the tiles of one frame read, besides the world.
struct FrameState {
  std::uint32_t seed = 0;  ///< the low 32 bits of k: seeds every sample pattern of the frame
  double time_s = 0.0;
  int motion_keys = 1;
  Eigen::Matrix3f body_normal = Eigen::Matrix3f::Identity();  ///< body -> trace frame, for normals
  CameraRayBasis basis;                                       ///< camera rays in the trace frame
  Eigen::Vector3f key_trace;                  ///< direction to the key light, trace frame
  std::vector<Eigen::Matrix3f> ghost_normal;  ///< per ghost, body -> world
};

/// Places the instances of `world` for frame k and commits the world scene; fills `frame`.
/// Throws InputError on a non-finite pose, RenderError on Embree failures.
void setUpFrame(WorldScene& world, std::int64_t k, FrameState& frame);

}  // namespace dqpose::render
