// The renderer: a body (mesh or point cloud) placed along a trajectory, seen by a pinhole
// camera, traced with Embree, shaded with Lambert (headlight + key light, optional shadows and
// ambient occlusion), with optional motion blur, trajectory overlay and ghosts.
//
// Per frame k (t_k = timeline.frameTime(k)):
//  - the body is one Embree instance of a scene built once; its transform is world_T_body(t_k)
//    (rtcSetGeometryTransform), or, with motion blur, quaternion keys sampled inside the shutter
//    [t_k - s / (2 fps), t_k + s / (2 fps)] (rtcSetGeometryTransformQuaternion, motionKeys);
//    normals go to the world with the inverse transpose of the instance's linear part;
//  - with nothing else in the scene (no overlay, ghosts or blur) camera rays are traced in the
//    body frame instead, against the body's scene: the same transform, applied once per frame
//    to the camera rather than per ray by Embree's instance level (25-35 % of the ray time on
//    small meshes);
//  - ghosts j = 1..G are instances at t_k - j * spacing (only times >= timeline.start_s),
//    drawn translucent (opacity ghost_opacity * (1 - (j - 1) / G));
//  - a strobe (strobe_times_s not empty) replaces the body at t_k by opaque instances at each
//    strobe time, placed once (every frame shows them; the overlay still colours the path
//    travelled up to t_k);
//  - primary rays go through the image in 16 x 16 tiles (TBB) as coherent streams
//    (rtcIntersect1M), shadow and AO rays as streams too (rtcOccluded1M); every tile sets
//    flush-to-zero / denormals-are-zero on its thread.
// Sample positions: with spp == 1 the pixel centre (alpha is exactly 0 or 1); otherwise
// correlated multi-jittered samples seeded by (frame, pixel, sample). Nothing depends on thread
// count or scheduling, and frame k never depends on the frames rendered before it.
// The stages (as pbrt-v4 splits them): world_scene.h builds the world once, frame_setup.h places
// it for frame k, tile_integrator.h renders a tile (surface_hit.h: a hit's surface and its one
// shade()); renderer.cpp runs them. Writing the frames: image_output.h (render/io/).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/embree_device.h"
#include "render/scene.h"
#include "render/shading.h"
#include "render/timeline.h"

namespace dqpose::render {

inline constexpr int kMaxGhosts = 16;
inline constexpr int kMaxSpp = 4096;
inline constexpr int kMaxAoSamples = 256;
inline constexpr int kMaxStrobes = 256;

struct RenderSettings {
  /// The camera; with auto_camera its pose is replaced, with follow_distance its position.
  PinholeCamera camera;
  /// View the whole trajectory and body (camera_framing.h: autoViewRotation, placeToSeeAll over
  /// the body origin's path in [start, end], each point grown by the body radius).
  bool auto_camera = false;
  /// > 0: chase camera, this far [m] behind the body origin along the viewing axis in every frame
  /// (the orientation stays: the camera's, or autoViewRotation's with auto_camera).
  double follow_distance = 0.0;
  /// > 0: the overlay tube's diameter in pixels at the distance of the trajectory's centre (the
  /// follow distance when following); overrides path_radius.
  float path_width_px = 0.0f;
  /// A grid plane under the trajectory and body (ground_plane.h, world z up) that receives the
  /// key light's shadows (shading.shadows is then on).
  bool ground = false;
  int spp = 1;  ///< camera samples per pixel, 1..kMaxSpp
  double shutter =
      0.0;  ///< motion blur: open time as a fraction of 1 / fps (centred on t_k); 0: off
  int motion_keys = 0;  ///< keys per frame with motion blur; 0: adaptive (motionKeys)
  bool draw_trajectory = false;
  float path_radius = 0.0f;  ///< tube radius of the overlay; 0: auto (2 % of the body radius, at
                             ///< least 0.2 % of the path size)
  std::vector<double>
      path_knot_times_s;  ///< times the overlay polyline must pass through (keyframes)
  /// Draw the path_knot_times_s inside the drawn path as dots (not when they are denser than
  /// two dot diameters apart, median: then they are a sampled curve, not keyframes).
  bool mark_path_knots = false;
  int ghosts = 0;              ///< 0..kMaxGhosts
  double ghost_spacing_s = 0;  ///< time between ghosts; 0: 4 frame intervals
  /// Strobe: the body drawn opaque at each of these times (at most kMaxStrobes, finite) instead of
  /// at the frame time; not with motion blur or ghosts. Empty: off. Models without vertex colours
  /// get colours from shading.strobe_first_color (first time) to strobe_last_color (last).
  std::vector<double> strobe_times_s;
  ShadingOptions shading;
  int threads = 0;  ///< render threads; 0: all cores
  std::string device_config = kDefaultDeviceConfig;
};

/// A rendered frame: linear RGB premultiplied by coverage, alpha = coverage, row-major, top row
/// first, 4 floats per pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;

  float alpha(int i, int j) const {
    return rgba[4 * (static_cast<std::size_t>(j) * width + i) + 3];
  }
  Eigen::Vector4f pixel(int i, int j) const {
    return Eigen::Vector4f::Map(&rgba[4 * (static_cast<std::size_t>(j) * width + i)]);
  }
};

struct FrameStats {
  std::int64_t frame = 0;
  double time_s = 0.0;
  int motion_keys = 1;             ///< keys used for the body (1: no blur)
  std::size_t covered_pixels = 0;  ///< pixels with alpha > 0
  std::size_t primary_rays = 0;    ///< camera rays (width * height * spp)
  std::size_t secondary_rays = 0;  ///< shadow, AO and look-through-ghost rays
};

class Renderer {
 public:
  /// Builds the body's Embree scene once, the overlay (if asked) and the instances. Throws
  /// InputError on bad settings or a bad body, RenderError on Embree failures.
  Renderer(BodyModel body, PoseSampler sampler, Timeline timeline, RenderSettings settings);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  std::int64_t frameCount() const;
  const Timeline& timeline() const;
  const RenderSettings& settings() const;
  double bodyRadius() const;

  /// Renders frame k (any k, in any order; k may lie outside [0, frameCount())) into `out`
  /// (resized, its storage reused). Not reentrant: one frame at a time per Renderer.
  void renderFrame(std::int64_t k, Image& out, FrameStats* stats = nullptr);

  /// Leave one core to other work (when there are at least two): frames render on one thread
  /// fewer until this is called with false. Never changes a pixel.
  void reserveCore(bool reserve);
  Image renderFrame(std::int64_t k, FrameStats* stats = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dqpose::render
