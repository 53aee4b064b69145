// The world a Renderer traces, built once (pbrt-v4's scene): the body's own Embree scene, the
// trajectory tube and the ground, and one world scene of instances of them (the body, its
// ghosts, the strobe copies), each instance tagged with its role; the camera placed (auto /
// follow) and the key light turned into the world. Frames only move instances
// (frame_setup.h); tiles only read it (tile_integrator.h).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "render/embree_device.h"
#include "render/ground_plane.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/timeline.h"
#include "render/trajectory_overlay.h"

namespace dqpose::render {

struct WorldScene {
  // Instance masks: camera rays see everything; shadow and AO rays only kMaskBody; a ray that
  // has looked through ghost j has ghostMask(j) removed.
  static constexpr unsigned kMaskBody = 1u;
  static constexpr unsigned kMaskPath = 2u;
  static constexpr unsigned ghostMask(int j) { return 1u << (2 + j); }
  static constexpr unsigned kMaskGround = 1u << 30;  // seen, receives shadows, casts none

  // Roles of the world scene's instances, indexed by their geometry id (role_of).
  static constexpr int kRoleBody = 0;
  static constexpr int kRolePath = 1;
  static constexpr int kRoleGhost0 = 2;                          // ghost j: kRoleGhost0 + j
  static constexpr int kRoleStrobe0 = kRoleGhost0 + kMaxGhosts;  // strobe copy j: kRoleStrobe0 + j
  static constexpr int kRoleGround = kRoleStrobe0 + kMaxStrobes;

  /// Roles drawn opaque: the body, the path, the strobe copies and the ground (ghosts are
  /// translucent).
  static constexpr bool isOpaqueRole(int role) {
    return role < kRoleGhost0 || role >= kRoleStrobe0;
  }

  /// The role of the instance a ray hit (hit.instID[0]); the body for anything unknown (the
  /// body's own scene, traced in the body frame, has no instances).
  int roleOf(unsigned instance_id) const {
    return instance_id < role_of.size() && role_of[instance_id] >= 0 ? role_of[instance_id]
                                                                     : kRoleBody;
  }

  /// Throws InputError on settings out of range (spp, shutter, ghosts, strobe, AO, fps ...).
  void validate() const;
  /// Builds every scene from `model` (inside the render arena: Embree builds with TBB).
  void build(BodyModel model);
  /// The body's normal matrix (body -> world) at shutter time `time` in [0, 1] (motion blur).
  Eigen::Matrix3f bodyNormalMatrixAt(float time) const;

  RenderSettings settings;
  Timeline timeline;
  PoseSampler sampler;
  std::unique_ptr<EmbreeDevice> device;
  std::unique_ptr<BodyScene> body;
  std::unique_ptr<PathScene> path;
  std::unique_ptr<GroundScene> ground;
  EmbreeScene world;
  EmbreeGeometry body_instance;
  std::vector<EmbreeGeometry> ghost_instances;
  std::vector<EmbreeGeometry> strobe_instances;
  std::vector<Eigen::Matrix3f> strobe_normal;  // per strobe copy, body -> world, for normals
  std::vector<Eigen::Vector3f> strobe_color;   // per strobe copy, albedo without vertex colours
  std::vector<float> ghost_alpha;              // per ghost, its opacity
  std::vector<int> role_of;                    // world geometry id -> role
  bool blur = false;
  // Nothing but the static body in the scene: trace camera rays in the body frame against the
  // body's own scene. The instance transform is then applied once per frame to the camera (its
  // ray basis) instead of per ray by Embree's instance level, which costs 25-35 % on small
  // meshes. Overlays, ghosts and motion blur need the world scene of instances.
  bool body_frame = false;
  RTCScene trace_scene = nullptr;
  float scale = 1.0f;  // body radius, for offsets
  float ao_radius = 0.0f;
  double ghost_spacing_s = 0.0;
  Eigen::Vector3f key_world;  // direction to the key light, world frame

 private:
  /// The corners of the body's box at (at most ~500 of) the sampled poses.
  std::vector<Eigen::Vector3d> placedBodyCorners(const TrajectoryPath& samples) const;
  void frameCamera(const TrajectoryPath& samples);
  void buildGround(const TrajectoryPath& samples);
  void buildPath(const TrajectoryPath& samples);
  EmbreeGeometry makeInstance(RTCScene child, unsigned mask, int role);
};

}  // namespace dqpose::render
