#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "render/camera_framing.h"
#include "render/curve_geometry.h"
#include "render/errors.h"
#include "render/ground_plane.h"
#include "render/motion_blur.h"
#include "render/sampler.h"
#include "render/trajectory_overlay.h"

namespace render {
namespace {

using Mat3f = Eigen::Matrix3f;
using Vec3f = Eigen::Vector3f;

constexpr int kTileSize = 16;
constexpr unsigned kMaskBody = 1u;
constexpr unsigned kMaskPath = 2u;
constexpr unsigned ghostMask(int j) { return 1u << (2 + j); }
constexpr unsigned kMaskGround = 1u << 30;  // seen, receives shadows, casts none

// Roles of the world scene's instances, indexed by their geometry id.
constexpr int kRoleBody = 0;
constexpr int kRolePath = 1;
constexpr int kRoleGhost0 = 2;  // ghost j has role kRoleGhost0 + j
constexpr int kRoleStrobe0 = kRoleGhost0 + kMaxGhosts;  // strobe copy j has role kRoleStrobe0 + j
constexpr int kRoleGround = kRoleStrobe0 + kMaxStrobes;

/// Roles drawn opaque: the body, the path, the strobe copies and the ground (ghosts are translucent).
constexpr bool isOpaqueRole(int role) { return role < kRoleGhost0 || role >= kRoleStrobe0; }

enum class HitKind : std::uint8_t { kMiss, kBody, kPath };

/// 3x4 column-major world_T_body for rtcSetGeometryTransform.
std::array<float, 12> columnMajor3x4(const Pose& pose) {
  const Eigen::Matrix3d r = pose.rotation.toRotationMatrix();
  std::array<float, 12> m{};
  for (int c = 0; c < 3; ++c) {
    for (int row = 0; row < 3; ++row) m[static_cast<std::size_t>(3 * c + row)] = static_cast<float>(r(row, c));
  }
  for (int row = 0; row < 3; ++row) m[static_cast<std::size_t>(9 + row)] = static_cast<float>(pose.position[row]);
  return m;
}

/// Normals transform with the inverse transpose of the linear part (rigid: the rotation itself).
Mat3f normalMatrix(const Mat3f& linear) {
  const float det = linear.determinant();
  if (!(std::abs(det) > 1e-30f) || !std::isfinite(det)) return Mat3f::Identity();
  return linear.inverse().transpose();
}

Pose checkedPose(const Pose& pose, double t_s) {
  const double norm = pose.rotation.norm();
  if (!std::isfinite(norm) || norm < 1e-6 || !pose.position.allFinite() ||
      pose.position.cwiseAbs().maxCoeff() > kMaxCoordinate) {
    throw InputError("trajectory: the pose at t = " + std::to_string(t_s) + " s is not finite");
  }
  Pose out = pose;
  out.rotation.normalize();
  return out;
}

/// Orthonormal basis (b1, b2, n) for a unit n (Duff et al., "Building an Orthonormal Basis,
/// Revisited", JCGT 2017).
void orthonormalBasis(const Vec3f& n, Vec3f& b1, Vec3f& b2) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float b = n.x() * n.y() * a;
  b1 = Vec3f(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
  b2 = Vec3f(b, sign + n.y() * n.y() * a, -n.y());
}

Vec3f safeNormalize(const Vec3f& v, const Vec3f& fallback) {
  const float len2 = v.squaredNorm();
  if (!(len2 > 1e-30f) || !std::isfinite(len2)) return fallback;
  return v * (1.0f / std::sqrt(len2));
}

/// Stores one RGBA pixel of the output (built in registers: no store-forwarding stall).
/// Streaming stores were measured too: no gain at 640x480, plus an sfence stall per tile.
inline void storePixel(float* dst, float r, float g, float b, float a) {
#if defined(__SSE__) || defined(__x86_64__)
  _mm_storeu_ps(dst, _mm_setr_ps(r, g, b, a));
#else
  dst[0] = r;
  dst[1] = g;
  dst[2] = b;
  dst[3] = a;
#endif
}

inline void storePixel(float* dst, const Eigen::Vector4f& v) { storePixel(dst, v.x(), v.y(), v.z(), v.w()); }

/// Everything one camera sample needs between intersection and shading.
struct SampleHit {
  Vec3f dir;
  Vec3f position;
  Vec3f ng;  // geometric normal, facing the viewer
  Vec3f ns;  // shading normal, same side as ng
  Vec3f albedo;
  Vec3f ghost_rgb;  // premultiplied colour of the ghosts in front
  float time;
  float transmit;   // product of (1 - opacity) of the ghosts in front
  float key_cos;    // max(0, ns . l), 0 when the geometric normal faces away from the light
  float visible;    // key light not shadowed
  float ao_open;    // fraction of AO rays that escaped
  float eps;        // ray offset for secondary rays
  int ray;          // index of the camera ray in the tile
  HitKind kind;
};

/// Per-thread scratch memory, reused from tile to tile.
struct TileScratch {
  std::vector<RTCRayHit> rays;
  std::vector<SampleHit> hits;  // compact: only rays that met something
  std::vector<int> slot;        // per ray: index into hits, or -1 (nothing there)
  std::vector<RTCRay> occlusion;
  std::vector<int> owner;
  std::vector<Eigen::Vector4f> accum;
};

}  // namespace

struct Renderer::Impl {
  RenderSettings settings;
  Timeline timeline;
  PoseSampler sampler;
  std::unique_ptr<EmbreeDevice> device;
  std::unique_ptr<tbb::task_arena> arena;
  std::unique_ptr<tbb::task_arena> arena_minus_one;  // one thread fewer (nullptr with one thread)
  bool reserve_core = false;
  std::unique_ptr<BodyScene> body;
  std::unique_ptr<PathScene> path;
  std::unique_ptr<GroundScene> ground;
  EmbreeScene world;
  EmbreeGeometry body_instance;
  std::vector<EmbreeGeometry> ghost_instances;
  std::vector<EmbreeGeometry> strobe_instances;
  std::vector<Mat3f> strobe_normal;  // per strobe copy, body -> world, for normals
  std::vector<Vec3f> strobe_color;   // per strobe copy, albedo without vertex colours
  std::vector<int> role_of;  // world geometry id -> role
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
  Vec3f key_world;

  // Per frame.
  std::uint32_t frame_seed = 0;
  double frame_time_s = 0.0;
  int motion_keys = 1;
  Mat3f body_normal = Mat3f::Identity();  // body -> trace frame, for normals
  CameraRayBasis basis;                   // camera rays in the trace frame
  Vec3f key_trace;                        // direction to the key light, trace frame
  std::vector<Mat3f> ghost_normal;
  std::vector<float> ghost_alpha;

  void validate() const;
  void build(BodyModel model);
  /// The corners of the body's box at (at most ~500 of) the sampled poses.
  std::vector<Eigen::Vector3d> placedBodyCorners(const TrajectoryPath& samples) const;
  void frameCamera(const TrajectoryPath& samples);
  void buildGround(const TrajectoryPath& samples);
  void prepareFrame(std::int64_t k);
  void renderTile(int tile, int tiles_x, Image& out, std::atomic<std::size_t>& covered,
                  std::atomic<std::size_t>& secondary) const;
  int resolveHit(const RTCRayHit& first, SampleHit& h, RTCIntersectContext& ctx) const;
  template <bool kFull>
  void surface(const RTCRayHit& rh, int role, SampleHit& h) const;
  Mat3f bodyNormalMatrixAt(float time) const;
};

void Renderer::Impl::validate() const {
  const RenderSettings& s = settings;
  if (s.spp < 1 || s.spp > kMaxSpp) throw InputError("spp must be 1.." + std::to_string(kMaxSpp));
  if (!std::isfinite(s.shutter) || s.shutter < 0) throw InputError("motion blur shutter must be >= 0 and finite");
  if (s.motion_keys != 0 && (s.motion_keys < 2 || s.motion_keys > kMaxMotionKeys)) {
    throw InputError("motion keys must be 0 (automatic) or 2.." + std::to_string(kMaxMotionKeys));
  }
  if (s.ghosts < 0 || s.ghosts > kMaxGhosts) throw InputError("ghosts must be 0.." + std::to_string(kMaxGhosts));
  if (!std::isfinite(s.ghost_spacing_s) || s.ghost_spacing_s < 0) throw InputError("ghost spacing must be >= 0");
  if (s.strobe_times_s.size() > static_cast<std::size_t>(kMaxStrobes)) {
    throw InputError("strobe: at most " + std::to_string(kMaxStrobes) + " poses");
  }
  for (double t : s.strobe_times_s) {
    if (!std::isfinite(t)) throw InputError("strobe: times must be finite");
  }
  if (!s.strobe_times_s.empty() && (s.shutter > 0 || s.ghosts > 0)) {
    throw InputError("strobe: cannot be combined with motion blur or ghosts");
  }
  if (!std::isfinite(s.path_radius) || s.path_radius < 0) throw InputError("path radius must be >= 0");
  if (!std::isfinite(s.path_width_px) || s.path_width_px < 0) throw InputError("path width must be >= 0");
  if (!std::isfinite(s.follow_distance) || s.follow_distance < 0 || s.follow_distance > kMaxCoordinate) {
    throw InputError("follow distance must be >= 0 and at most 1e12 m");
  }
  if (s.shading.ao_samples < 0 || s.shading.ao_samples > kMaxAoSamples) {
    throw InputError("ao samples must be 0.." + std::to_string(kMaxAoSamples));
  }
  if (!std::isfinite(s.shading.ao_radius) || s.shading.ao_radius < 0) throw InputError("ao radius must be >= 0");
  if (s.threads < 0) throw InputError("threads must be >= 0");
  if (!(std::isfinite(timeline.fps) && timeline.fps > 0)) throw InputError("fps must be positive");
  if (!std::isfinite(timeline.start_s) || !std::isfinite(timeline.end_s)) throw InputError("start and end must be finite");
  if (!sampler) throw InputError("no trajectory sampler");
}

void Renderer::Impl::build(BodyModel model) {
  body = std::make_unique<BodyScene>(*device, std::move(model));
  scale = static_cast<float>(std::max(body->radius(), 1e-6));
  ao_radius = settings.shading.ao_radius > 0 ? settings.shading.ao_radius : 0.5f * scale;
  ghost_spacing_s = settings.ghost_spacing_s > 0 ? settings.ghost_spacing_s : 4.0 / timeline.fps;
  // The body origin's path over the frames: for the overlay, the automatic camera, the ground.
  TrajectoryPath samples;
  if ((settings.draw_trajectory || settings.auto_camera || settings.ground) && timeline.frameCount() > 0) {
    const double t1 = timeline.frameTime(timeline.frameCount() - 1);
    samples = sampleTrajectoryPath(sampler, timeline.start_s, std::max(t1, timeline.end_s), settings.path_knot_times_s);
  }
  const bool placed_camera = settings.auto_camera || settings.follow_distance > 0;
  if (samples.points.empty() && (placed_camera || settings.ground)) {  // one frame: the pose at the start
    samples.points.push_back(checkedPose(sampler(timeline.start_s), timeline.start_s).position);
    samples.times_s.push_back(timeline.start_s);
  }
  frameCamera(samples);
  key_world = safeNormalize((settings.camera.world_R_camera.cast<float>() * settings.shading.key_direction_camera),
                            Vec3f(0, 0, -1));

  world = newScene(*device);
  const Pose identity;
  const std::array<float, 12> identity_m = columnMajor3x4(identity);
  auto makeInstance = [&](RTCScene child, unsigned mask, int role) {
    EmbreeGeometry instance = newGeometry(*device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(instance.get(), child);
    rtcSetGeometryMask(instance.get(), mask);
    rtcSetGeometryTransform(instance.get(), 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity_m.data());
    rtcCommitGeometry(instance.get());
    const unsigned id = rtcAttachGeometry(world.get(), instance.get());
    if (id >= role_of.size()) role_of.resize(id + 1, -1);
    role_of[id] = role;
    return instance;
  };
  body_instance = makeInstance(body->scene(), kMaskBody, kRoleBody);

  if (settings.draw_trajectory && timeline.frameCount() > 0) {
    if (samples.points.size() >= 2) {
      Eigen::AlignedBox3d box;
      for (const auto& p : samples.points) box.extend(p);
      float radius = settings.path_radius;
      if (settings.path_width_px > 0) {
        const PinholeCamera& cam = settings.camera;
        const double depth = settings.follow_distance > 0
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
          if (t >= samples.times_s.front() && t <= samples.times_s.back()) marks.push_back(checkedPose(sampler(t), t).position);
        }
        // Knots closer than two mark diameters (median) are a sampled curve, not keyframes: no marks.
        if (marks.size() >= 3 && medianStep(marks) < 4.0 * PathScene::kKnotMarkRadius * radius) marks.clear();
      }
      path = std::make_unique<PathScene>(*device, samples, radius, marks);
      makeInstance(path->scene(), kMaskPath, kRolePath);
    }
  }
  for (int j = 0; j < settings.ghosts; ++j) {
    ghost_instances.push_back(makeInstance(body->scene(), ghostMask(j), kRoleGhost0 + j));
    rtcDisableGeometry(ghost_instances.back().get());
  }
  for (std::size_t j = 0; j < settings.strobe_times_s.size(); ++j) {
    const double t = settings.strobe_times_s[j];
    const Pose pose = checkedPose(sampler(t), t);
    const std::array<float, 12> m = columnMajor3x4(pose);
    strobe_instances.push_back(makeInstance(body->scene(), kMaskBody, kRoleStrobe0 + static_cast<int>(j)));
    rtcSetGeometryTransform(strobe_instances.back().get(), 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
    rtcCommitGeometry(strobe_instances.back().get());
    strobe_normal.push_back(normalMatrix(Eigen::Map<const Eigen::Matrix<float, 3, 4>>(m.data()).leftCols<3>()));
    const float w = settings.strobe_times_s.size() > 1 ? static_cast<float>(j) / (settings.strobe_times_s.size() - 1) : 0.0f;
    strobe_color.push_back((1.0f - w) * settings.shading.strobe_first_color + w * settings.shading.strobe_last_color);
  }
  if (!strobe_instances.empty()) rtcDisableGeometry(body_instance.get());
  if (settings.ground) {
    buildGround(samples);
    makeInstance(ground->scene(), kMaskGround, kRoleGround);
  }
  ghost_normal.assign(static_cast<std::size_t>(settings.ghosts), Mat3f::Identity());
  ghost_alpha.assign(static_cast<std::size_t>(settings.ghosts), 0.0f);
  for (int j = 0; j < settings.ghosts; ++j) {
    ghost_alpha[static_cast<std::size_t>(j)] =
        settings.shading.ghost_opacity * (1.0f - static_cast<float>(j) / static_cast<float>(settings.ghosts));
  }
  rtcCommitScene(world.get());
  device->check("building the scene");
  body_frame = !blur && !path && !ground && settings.ghosts == 0 && strobe_instances.empty();
  trace_scene = body_frame ? body->scene() : world.get();
}

std::vector<Eigen::Vector3d> Renderer::Impl::placedBodyCorners(const TrajectoryPath& samples) const {
  const Eigen::AlignedBox3f& b = body->bounds();
  std::vector<Eigen::Vector3d> corners;
  const std::size_t stride = std::max<std::size_t>(1, samples.times_s.size() / 500);
  for (std::size_t i = 0; i < samples.times_s.size(); i += stride) {
    const Pose pose = checkedPose(sampler(samples.times_s[i]), samples.times_s[i]);
    for (int c = 0; c < 8; ++c) {
      corners.push_back(pose.rotation * b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c)).cast<double>() +
                        pose.position);
    }
  }
  return corners;
}

void Renderer::Impl::frameCamera(const TrajectoryPath& samples) {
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

void Renderer::Impl::buildGround(const TrajectoryPath& samples) {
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

void Renderer::Impl::prepareFrame(std::int64_t k) {
  frame_seed = static_cast<std::uint32_t>(static_cast<std::uint64_t>(k) & 0xffffffffu);
  frame_time_s = timeline.frameTime(k);
  PinholeCamera camera = settings.camera;
  if (settings.follow_distance > 0) {
    camera.world_p_camera =
        followPosition(camera, checkedPose(sampler(frame_time_s), frame_time_s).position, settings.follow_distance);
  }
  RTCGeometry inst = body_instance.get();
  if (blur) {
    const double half = 0.5 * settings.shutter / timeline.fps;
    std::vector<Pose> keys = motionKeys(sampler, frame_time_s - half, frame_time_s + half, body->radius(),
                                        1e-3 * body->radius(), settings.motion_keys);
    for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = checkedPose(keys[i], frame_time_s);
    // checkedPose renormalizes; keep the sign alignment motionKeys made.
    motion_keys = static_cast<int>(keys.size());
    rtcSetGeometryTimeStepCount(inst, static_cast<unsigned>(keys.size()));
    for (std::size_t i = 0; i < keys.size(); ++i) {
      RTCQuaternionDecomposition qd;
      rtcInitQuaternionDecomposition(&qd);
      const Eigen::Quaterniond& q = keys[i].rotation;
      rtcQuaternionDecompositionSetQuaternion(&qd, static_cast<float>(q.w()), static_cast<float>(q.x()),
                                              static_cast<float>(q.y()), static_cast<float>(q.z()));
      rtcQuaternionDecompositionSetTranslation(&qd, static_cast<float>(keys[i].position.x()),
                                               static_cast<float>(keys[i].position.y()),
                                               static_cast<float>(keys[i].position.z()));
      rtcSetGeometryTransformQuaternion(inst, static_cast<unsigned>(i), &qd);
    }
  } else {
    const Pose pose = checkedPose(sampler(frame_time_s), frame_time_s);
    const std::array<float, 12> m = columnMajor3x4(pose);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
    body_normal = normalMatrix(Eigen::Map<const Eigen::Matrix<float, 3, 4>>(m.data()).leftCols<3>());
    motion_keys = 1;
    if (body_frame) {
      // body_T_camera = (world_T_body)^-1 world_T_camera: the same pixels, seen from the body.
      PinholeCamera in_body = camera;
      const Eigen::Quaterniond body_R_world = pose.rotation.conjugate();
      in_body.world_R_camera = body_R_world * camera.world_R_camera;
      in_body.world_p_camera = body_R_world * (camera.world_p_camera - pose.position);
      basis = in_body.rayBasis();
      key_trace = (body_R_world.cast<float>() * key_world).normalized();
      body_normal = Mat3f::Identity();
    }
  }
  if (!body_frame) {
    basis = camera.rayBasis();
    key_trace = key_world;
  }
  rtcCommitGeometry(inst);

  for (int j = 0; j < settings.ghosts; ++j) {
    RTCGeometry ghost = ghost_instances[static_cast<std::size_t>(j)].get();
    const double t = frame_time_s - (j + 1) * ghost_spacing_s;
    if (t >= timeline.start_s - Timeline::kEndSlack_s) {
      const Pose pose = checkedPose(sampler(t), t);
      const std::array<float, 12> m = columnMajor3x4(pose);
      rtcSetGeometryTransform(ghost, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
      ghost_normal[static_cast<std::size_t>(j)] =
          normalMatrix(Eigen::Map<const Eigen::Matrix<float, 3, 4>>(m.data()).leftCols<3>());
      rtcEnableGeometry(ghost);
    } else {
      rtcDisableGeometry(ghost);
    }
    rtcCommitGeometry(ghost);
  }
  rtcCommitScene(world.get());
  device->check("placing the body for frame " + std::to_string(k));
}

Mat3f Renderer::Impl::bodyNormalMatrixAt(float time) const {
  std::array<float, 12> m{};
  rtcGetGeometryTransform(body_instance.get(), time, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
  return normalMatrix(Eigen::Map<const Eigen::Matrix<float, 3, 4>>(m.data()).leftCols<3>());
}

template <bool kFull>
void Renderer::Impl::surface(const RTCRayHit& rh, int role, SampleHit& h) const {
  const Vec3f ng_local(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  Vec3f ng;  // geometric normal in the trace frame, unnormalized, facing the viewer
  if (role == kRolePath) {
    h.kind = HitKind::kPath;
    ng = ng_local.dot(h.dir) > 0 ? Vec3f(-ng_local) : ng_local;
    h.ns = safeNormalize(ng, -h.dir);
    if (path->isKnotMark(rh.hit.geomID)) {
      h.albedo = settings.shading.path_knot_color;
    } else {
      const double t_hit = path->timeAt(rh.hit.primID, rh.hit.u);
      // A strobe shows the whole path as travelled.
      const bool travelled = t_hit <= frame_time_s + Timeline::kEndSlack_s || !strobe_instances.empty();
      h.albedo = travelled ? settings.shading.path_color : settings.shading.path_future_color;
    }
  } else if (role == kRoleGround) {
    h.kind = HitKind::kBody;
    ng = h.dir.z() > 0 ? Vec3f(0, 0, -1) : Vec3f(0, 0, 1);
    h.ns = ng;
    h.albedo = ground->albedo(Vec3f(rh.ray.org_x, rh.ray.org_y, rh.ray.org_z) + rh.ray.tfar * h.dir);
  } else {
    h.kind = HitKind::kBody;
    // Normals go to the trace frame with the inverse transpose of the instance's linear part
    // (identity when tracing in the body frame).
    Mat3f at_time;
    const Mat3f* nmat = nullptr;
    if (role == kRoleBody) {
      if (blur) {
        at_time = bodyNormalMatrixAt(h.time);
        nmat = &at_time;
      } else if (!body_frame) {
        nmat = &body_normal;
      }
    } else if (role >= kRoleStrobe0) {
      nmat = &strobe_normal[static_cast<std::size_t>(role - kRoleStrobe0)];
    } else {
      nmat = &ghost_normal[static_cast<std::size_t>(role - kRoleGhost0)];
    }
    ng = nmat ? Vec3f(*nmat * ng_local) : ng_local;
    if (ng.dot(h.dir) > 0) ng = -ng;
    const Vec3f ns_local = body->smoothNormal(rh.hit.primID, rh.hit.u, rh.hit.v);
    const Vec3f ns = nmat ? Vec3f(*nmat * ns_local) : ns_local;
    const float len2 = ns.squaredNorm();
    if (len2 > 1e-30f && std::isfinite(len2)) {
      h.ns = ns * (1.0f / std::sqrt(len2));
      if (h.ns.dot(ng) < 0) h.ns = -h.ns;
    } else {
      h.ns = safeNormalize(ng, -h.dir);  // points, or a vertex normal that is unusable
    }
    h.albedo = body->albedo(rh.hit.primID, rh.hit.u, rh.hit.v,
                            role >= kRoleStrobe0 ? strobe_color[static_cast<std::size_t>(role - kRoleStrobe0)]
                                                 : settings.shading.body_color);
  }
  const float nl = h.ns.dot(key_trace);
  h.key_cos = (nl > 0 && ng.dot(key_trace) > 0) ? nl : 0.0f;
  if constexpr (kFull) {
    // What secondary rays need: the hit point, the unit geometric normal, an offset.
    const float t = rh.ray.tfar;
    h.ng = safeNormalize(ng, -h.dir);
    h.position = Vec3f(rh.ray.org_x, rh.ray.org_y, rh.ray.org_z) + t * h.dir;
    h.eps = 1e-4f * scale + 4e-6f * (h.position.cwiseAbs().maxCoeff() + t);
  }
}

/// Returns the number of extra rays traced through ghosts.
int Renderer::Impl::resolveHit(const RTCRayHit& first, SampleHit& h, RTCIntersectContext& ctx) const {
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
    const unsigned id = current->hit.instID[0];
    const int role = id < role_of.size() && role_of[id] >= 0 ? role_of[id] : kRoleBody;
    if (isOpaqueRole(role)) {
      surface<true>(*current, role, h);
      return extra;
    }
    // A ghost: composite it, then look through it (its mask bit removed).
    const int j = role - kRoleGhost0;
    SampleHit g = h;
    surface<false>(*current, role, g);
    const Vec3f rgb = g.albedo * (settings.shading.headlight * std::max(0.0f, -g.ns.dot(h.dir)) +
                                  settings.shading.key * g.key_cos + settings.shading.ambient);
    const float a = ghost_alpha[static_cast<std::size_t>(j)];
    h.ghost_rgb += h.transmit * a * rgb;
    h.transmit *= 1.0f - a;
    mask &= ~ghostMask(j);
    again = first;
    again.ray.tfar = std::numeric_limits<float>::infinity();
    again.ray.mask = mask;
    again.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    again.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(world.get(), &ctx, &again);
    ++extra;
    current = &again;
  }
  h.kind = HitKind::kMiss;
  return extra;
}

void Renderer::Impl::renderTile(int tile, int tiles_x, Image& out, std::atomic<std::size_t>& covered,
                                std::atomic<std::size_t>& secondary) const {
  ScopedFlushDenormals flush_denormals;
  thread_local TileScratch scratch;
  const PinholeCamera& cam = settings.camera;
  const int x0 = (tile % tiles_x) * kTileSize;
  const int y0 = (tile / tiles_x) * kTileSize;
  const int w = std::min(kTileSize, cam.width - x0);
  const int hgt = std::min(kTileSize, cam.height - y0);
  const int n = w * hgt;
  const int spp = settings.spp;
  scratch.rays.resize(static_cast<std::size_t>(n));
  scratch.hits.resize(static_cast<std::size_t>(n));
  scratch.slot.resize(static_cast<std::size_t>(n));
  if (spp > 1) scratch.accum.assign(static_cast<std::size_t>(n), Eigen::Vector4f::Zero());

  const ShadingOptions& shade = settings.shading;
  const int ao_n = shade.ao_samples;
  const bool staged = shade.shadows || ao_n > 0 || !ghost_instances.empty();
  const auto image_width = static_cast<std::size_t>(cam.width);

  RTCIntersectContext coherent;
  rtcInitIntersectContext(&coherent);
  coherent.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  RTCIntersectContext incoherent;
  rtcInitIntersectContext(&incoherent);
  std::size_t tile_secondary = 0;
  std::size_t tile_covered = 0;

  for (int s = 0; s < spp; ++s) {
    const auto sample = static_cast<std::uint32_t>(s);
    // 1. Camera rays of sample s for every pixel of the tile, as one coherent stream.
    for (int jj = 0, q = 0; jj < hgt; ++jj) {
      const int j = y0 + jj;
      for (int ii = 0; ii < w; ++ii, ++q) {
        const int i = x0 + ii;
        const auto pixel = static_cast<std::uint32_t>(j * cam.width + i);
        float ox = 0.5f;
        float oy = 0.5f;
        if (spp > 1) {
          const Eigen::Vector2f o = sampling::cmj(sample, static_cast<std::uint32_t>(spp),
                                                  sampling::patternSeed(frame_seed, pixel, sampling::kPixelPosition));
          ox = o.x();
          oy = o.y();
        }
        const float time = blur ? sampling::stratified1D(sample, static_cast<std::uint32_t>(spp),
                                                         sampling::patternSeed(frame_seed, pixel, sampling::kShutterTime))
                                : 0.0f;
        Vec3f dir = basis.direction(static_cast<float>(i) + ox, static_cast<float>(j) + oy);
        dir *= 1.0f / std::sqrt(dir.squaredNorm());
        RTCRayHit& r = scratch.rays[static_cast<std::size_t>(q)];
        r.ray.org_x = basis.origin.x();
        r.ray.org_y = basis.origin.y();
        r.ray.org_z = basis.origin.z();
        r.ray.tnear = 0.0f;
        r.ray.dir_x = dir.x();
        r.ray.dir_y = dir.y();
        r.ray.dir_z = dir.z();
        r.ray.time = time;
        r.ray.tfar = std::numeric_limits<float>::infinity();
        r.ray.mask = 0xffffffffu;
        r.ray.id = static_cast<unsigned>(q);
        r.ray.flags = 0;
        r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        r.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      }
    }
    rtcIntersect1M(trace_scene, &coherent, scratch.rays.data(), static_cast<unsigned>(n), sizeof(RTCRayHit));

    // Without secondary rays or ghosts: shade each hit at once, straight into the output.
    if (!staged) {
      for (int jj = 0, q = 0; jj < hgt; ++jj) {
        float* row = &out.rgba[4 * ((static_cast<std::size_t>(y0 + jj)) * image_width + static_cast<std::size_t>(x0))];
        for (int ii = 0; ii < w; ++ii, ++q) {
          const RTCRayHit& r = scratch.rays[static_cast<std::size_t>(q)];
          if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            if (spp == 1) storePixel(row + 4 * ii, 0.0f, 0.0f, 0.0f, 0.0f);
            continue;
          }
          SampleHit h;
          h.dir = Vec3f(r.ray.dir_x, r.ray.dir_y, r.ray.dir_z);
          h.time = r.ray.time;
          const unsigned id = r.hit.instID[0];
          surface<false>(r, id < role_of.size() && role_of[id] >= 0 ? role_of[id] : kRoleBody, h);
          const float light =
              shade.headlight * std::max(0.0f, -h.ns.dot(h.dir)) + shade.key * h.key_cos + shade.ambient;
          const Vec3f rgb = light * h.albedo;
          if (spp == 1) {
            storePixel(row + 4 * ii, rgb.x(), rgb.y(), rgb.z(), 1.0f);
            ++tile_covered;
          } else {
            scratch.accum[static_cast<std::size_t>(q)] += Eigen::Vector4f(rgb.x(), rgb.y(), rgb.z(), 1.0f);
          }
        }
      }
      continue;
    }

    // 2. Surfaces (looking through ghosts), kept compactly: most rays meet nothing.
    int hit_count = 0;
    for (int q = 0; q < n; ++q) {
      const RTCRayHit& r = scratch.rays[static_cast<std::size_t>(q)];
      int& slot = scratch.slot[static_cast<std::size_t>(q)];
      slot = -1;
      if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      SampleHit& h = scratch.hits[static_cast<std::size_t>(hit_count)];
      h.dir = Vec3f(r.ray.dir_x, r.ray.dir_y, r.ray.dir_z);
      h.time = r.ray.time;
      h.ray = q;
      tile_secondary += static_cast<std::size_t>(resolveHit(r, h, incoherent));
      if (h.kind == HitKind::kMiss && h.transmit == 1.0f) continue;
      slot = hit_count++;
    }

    // 3. Shadow rays towards the key light.
    auto occlusionRay = [](RTCRay& ray, const SampleHit& h, const Vec3f& dir, float tfar) {
      const Vec3f o = h.position + h.eps * h.ng;
      ray.org_x = o.x();
      ray.org_y = o.y();
      ray.org_z = o.z();
      ray.tnear = 0.0f;
      ray.dir_x = dir.x();
      ray.dir_y = dir.y();
      ray.dir_z = dir.z();
      ray.time = h.time;
      ray.tfar = tfar;
      ray.mask = kMaskBody;
      ray.id = 0;
      ray.flags = 0;
    };
    if (shade.shadows) {
      scratch.occlusion.resize(static_cast<std::size_t>(n));
      scratch.owner.resize(static_cast<std::size_t>(n));
      unsigned count = 0;
      for (int k = 0; k < hit_count; ++k) {
        const SampleHit& h = scratch.hits[static_cast<std::size_t>(k)];
        if (h.kind == HitKind::kMiss || h.key_cos <= 0) continue;
        occlusionRay(scratch.occlusion[count], h, key_trace, std::numeric_limits<float>::infinity());
        scratch.owner[count++] = k;
      }
      if (count > 0) rtcOccluded1M(trace_scene, &incoherent, scratch.occlusion.data(), count, sizeof(RTCRay));
      tile_secondary += count;
      for (unsigned c = 0; c < count; ++c) {
        if (scratch.occlusion[c].tfar < 0) scratch.hits[static_cast<std::size_t>(scratch.owner[c])].visible = 0.0f;
      }
    }

    // 4. Ambient occlusion: cosine-weighted rays of length ao_radius.
    if (ao_n > 0) {
      scratch.occlusion.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(ao_n));
      scratch.owner.resize(static_cast<std::size_t>(n));
      unsigned count = 0;
      int hits = 0;
      for (int k = 0; k < hit_count; ++k) {
        const SampleHit& h = scratch.hits[static_cast<std::size_t>(k)];
        if (h.kind == HitKind::kMiss) continue;
        const auto pixel = static_cast<std::uint32_t>((y0 + h.ray / w) * cam.width + x0 + h.ray % w);
        const std::uint32_t seed =
            sampling::hashCombine(sampling::patternSeed(frame_seed, pixel, sampling::kAmbientOcclusion), sample);
        Vec3f b1, b2;
        orthonormalBasis(h.ng, b1, b2);
        for (int a = 0; a < ao_n; ++a) {
          const Vec3f d = sampling::cosineHemisphere(
              sampling::cmj(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(ao_n), seed));
          occlusionRay(scratch.occlusion[count++], h, d.x() * b1 + d.y() * b2 + d.z() * h.ng, ao_radius);
        }
        scratch.owner[static_cast<std::size_t>(hits++)] = k;
      }
      if (count > 0) rtcOccluded1M(trace_scene, &incoherent, scratch.occlusion.data(), count, sizeof(RTCRay));
      tile_secondary += count;
      for (int k = 0; k < hits; ++k) {
        int open = 0;
        for (int a = 0; a < ao_n; ++a) {
          open += scratch.occlusion[static_cast<std::size_t>(k * ao_n + a)].tfar >= 0 ? 1 : 0;
        }
        scratch.hits[static_cast<std::size_t>(scratch.owner[static_cast<std::size_t>(k)])].ao_open =
            static_cast<float>(open) / static_cast<float>(ao_n);
      }
    }

    // 5. Shade; with one sample straight into the image, else accumulate.
    for (int jj = 0, q = 0; jj < hgt; ++jj) {
      float* row = &out.rgba[4 * ((static_cast<std::size_t>(y0 + jj)) * image_width + static_cast<std::size_t>(x0))];
      for (int ii = 0; ii < w; ++ii, ++q) {
        const int slot = scratch.slot[static_cast<std::size_t>(q)];
        Eigen::Vector4f v = Eigen::Vector4f::Zero();
        if (slot >= 0) {
          const SampleHit& h = scratch.hits[static_cast<std::size_t>(slot)];
          v = Eigen::Vector4f(h.ghost_rgb.x(), h.ghost_rgb.y(), h.ghost_rgb.z(), 1.0f - h.transmit);
          if (h.kind != HitKind::kMiss) {
            const float light = shade.headlight * std::max(0.0f, -h.ns.dot(h.dir)) +
                                shade.key * h.key_cos * h.visible + shade.ambient * h.ao_open;
            v.head<3>() += (h.transmit * light) * h.albedo;
            v.w() = 1.0f;
          }
        }
        if (spp == 1) {
          storePixel(row + 4 * ii, v);
          tile_covered += v.w() > 0 ? 1 : 0;
        } else {
          scratch.accum[static_cast<std::size_t>(q)] += v;
        }
      }
    }
  }

  if (spp > 1) {
    const float inv_spp = 1.0f / static_cast<float>(spp);
    for (int jj = 0, q = 0; jj < hgt; ++jj) {
      float* row = &out.rgba[4 * ((static_cast<std::size_t>(y0 + jj)) * image_width + static_cast<std::size_t>(x0))];
      for (int ii = 0; ii < w; ++ii, ++q) {
        const Eigen::Vector4f v = scratch.accum[static_cast<std::size_t>(q)] * inv_spp;
        storePixel(row + 4 * ii, v);
        tile_covered += v.w() > 0 ? 1 : 0;
      }
    }
  }
  covered.fetch_add(tile_covered, std::memory_order_relaxed);
  secondary.fetch_add(tile_secondary, std::memory_order_relaxed);
}

Renderer::Renderer(BodyModel body, PoseSampler sampler, Timeline timeline, RenderSettings settings)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.settings = std::move(settings);
  d.timeline = timeline;
  d.sampler = std::move(sampler);
  d.settings.camera.validate();
  d.validate();
  d.blur = d.settings.shutter > 0;
  d.device = std::make_unique<EmbreeDevice>(d.settings.device_config);
  // More threads than cores only oversubscribes (and makes TBB warn); pixels never depend on it.
  const int threads = std::min(d.settings.threads, tbb::info::default_concurrency());
  d.arena = threads > 0 ? std::make_unique<tbb::task_arena>(threads) : std::make_unique<tbb::task_arena>();
  const int concurrency = threads > 0 ? threads : tbb::info::default_concurrency();
  if (concurrency > 1) d.arena_minus_one = std::make_unique<tbb::task_arena>(concurrency - 1);
  d.arena->execute([&] { d.build(std::move(body)); });
}

Renderer::~Renderer() = default;

std::int64_t Renderer::frameCount() const { return impl_->timeline.frameCount(); }
const Timeline& Renderer::timeline() const { return impl_->timeline; }
const RenderSettings& Renderer::settings() const { return impl_->settings; }
double Renderer::bodyRadius() const { return impl_->body->radius(); }

void Renderer::renderFrame(std::int64_t k, Image& out, FrameStats* stats) {
  Impl& d = *impl_;
  const PinholeCamera& cam = d.settings.camera;
  out.width = cam.width;
  out.height = cam.height;
  out.rgba.resize(4 * static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height));
  const int tiles_x = (cam.width + kTileSize - 1) / kTileSize;
  const int tiles_y = (cam.height + kTileSize - 1) / kTileSize;
  std::atomic<std::size_t> covered{0};
  std::atomic<std::size_t> secondary{0};
  tbb::task_arena& arena = d.reserve_core && d.arena_minus_one ? *d.arena_minus_one : *d.arena;
  arena.execute([&] {
    d.prepareFrame(k);
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](const tbb::blocked_range<int>& range) {
      for (int tile = range.begin(); tile != range.end(); ++tile) d.renderTile(tile, tiles_x, out, covered, secondary);
    });
  });
  d.device->check("rendering frame " + std::to_string(k));
  if (stats) {
    stats->frame = k;
    stats->time_s = d.frame_time_s;
    stats->motion_keys = d.motion_keys;
    stats->covered_pixels = covered.load();
    stats->primary_rays = static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height) *
                          static_cast<std::size_t>(d.settings.spp);
    stats->secondary_rays = secondary.load();
  }
}

void Renderer::reserveCore(bool reserve) { impl_->reserve_core = reserve; }

Image Renderer::renderFrame(std::int64_t k, FrameStats* stats) {
  Image out;
  renderFrame(k, out, stats);
  return out;
}

}  // namespace render
