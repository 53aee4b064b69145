#include "render/sphere_view.h"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "render/color.h"
#include "render/curve_geometry.h"
#include "render/errors.h"
#include "render/image_annotation.h"
#include "render/sampler.h"
#include "render/trajectory_overlay.h"

namespace dqpose::render {
namespace {

using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;

constexpr double kPi = 3.14159265358979323846;

// Sizes relative to the first curve's tube radius r.
constexpr float kKeyRadius = 2.3f;     // keyframe points
constexpr float kDotRadius = 1.45f;    // equal-time dots (of each curve's own radius)
constexpr float kArrowRadius = 2.7f;   // arrowhead base (of each curve's own radius)
constexpr float kArrowLength = 10.0f;  // arrowhead length along the trace (of r)
constexpr float kGridRadius = 0.22f;   // grid lines
constexpr float kThinning = 0.5f;      // curve c has radius r kThinning^c
constexpr float kBackDim = 0.38f;      // wireframe: opacity of what lies on the far half

Vec3f srgb(double r, double g, double b) {
  return Vec3f(static_cast<float>(srgbToLinear(r)), static_cast<float>(srgbToLinear(g)),
               static_cast<float>(srgbToLinear(b)));
}
Vec3f hex(unsigned rgb) {
  return srgb(((rgb >> 16) & 255) / 255.0, ((rgb >> 8) & 255) / 255.0, (rgb & 255) / 255.0);
}

const Vec3f kKeyColor = hex(0x262626);
const Vec3f kDotColor = hex(0xffffff);
const Vec3f kGridColor = hex(0xa7b0bd);
const Vec3f kShellColor = hex(0xc9d3e1);
const Vec3f kTextColor = hex(0x1a1a1a);
const Vec3f kBoxColor = hex(0xffffff);
const Vec3f kBorderColor = hex(0xa8a8a8);

const char* const kAxisNames[3] = {"x", "y", "z"};

/// Curve c's tube radius, and how far its centre line is moved towards the camera (along the
/// ray to the eye, so it projects where it is): c > 0 lies inside curve c - 1's tube but for a
/// ridge of 0.45 of its own radius facing the camera, a stripe along it.
struct CurveShape {
  float toward = 0.0f;
  float radius = 0.0f;
};

CurveShape curveShape(std::size_t c, float r) {
  CurveShape s;
  s.radius = r;
  for (std::size_t k = 0; k < c; ++k) {
    const float next = s.radius * kThinning;
    s.toward += (s.radius - next) + 0.45f * next;
    s.radius = next;
  }
  return s;
}

/// One body axis of one curve, sampled: unit vectors R(t) e_a (the polyline, the equal-time dots
/// and the keyframes), before the curve is moved towards the camera (CurveShape).
struct Trace {
  std::size_t curve = 0;
  int axis = 0;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> dots;
  std::vector<Eigen::Vector3d> keys;
};

/// Samples every chosen axis of every curve over the window (InputError on a non-finite rotation).
std::vector<Trace> sampleTraces(const std::vector<SphereCurve>& curves, const SphereViewSettings& s,
                                double interval, SphereViewReport& report) {
  std::vector<Trace> traces;
  const double window = s.end_s - s.start_s;
  const double rate_hz = std::max(240.0, window > 0 ? 2000.0 / window : 240.0);
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const SphereCurve& curve = curves[c];
    const double a = std::max(s.start_s, curve.start_s);
    const double b = std::min(s.end_s, curve.end_s);
    if (!(b >= a)) {
      report.warnings.push_back("curve '" + curve.label +
                                "' lies outside the time window: not drawn");
      continue;
    }
    ++report.curves_drawn;
    auto rotations = [&](const std::vector<double>& times) {
      std::vector<Eigen::Matrix3d> out;
      out.reserve(times.size());
      for (double t : times) {
        const Eigen::Quaterniond q = curve.sampler(t).rotation;
        const double n = q.norm();
        if (!std::isfinite(n) || n < 1e-6) {
          throw InputError("curve '" + curve.label + "': the rotation at t = " + std::to_string(t) +
                           " s is not finite");
        }
        out.push_back(Eigen::Quaterniond(q.coeffs() / n).toRotationMatrix());
      }
      return out;
    };
    std::vector<double> times = curveSampleTimes(a, b, curve.key_times_s, rate_hz, 20000);
    if (times.empty()) times = {a, a};
    std::vector<double> dot_times;
    if (interval > 0) {
      const double last = std::floor((b - s.start_s) / interval + 1e-9);
      for (double j = std::max(std::ceil((a - s.start_s) / interval - 1e-9), 0.0); j <= last;
           j += 1.0) {
        dot_times.push_back(s.start_s + j * interval);
      }
    }
    std::vector<double> key_times;
    for (double t : curve.key_times_s) {
      if (t >= a && t <= b) key_times.push_back(t);
    }
    const std::vector<Eigen::Matrix3d> line = rotations(times), dots = rotations(dot_times),
                                       keys = rotations(key_times);
    for (int axis = 0; axis < 3; ++axis) {
      if (!s.axes[static_cast<std::size_t>(axis)]) continue;
      Trace trace;
      trace.curve = c;
      trace.axis = axis;
      for (const Eigen::Matrix3d& m : line) trace.points.push_back(m.col(axis));
      for (const Eigen::Matrix3d& m : dots) trace.dots.push_back(m.col(axis));
      for (const Eigen::Matrix3d& m : keys) trace.keys.push_back(m.col(axis));
      report.dots += trace.dots.size();
      traces.push_back(std::move(trace));
    }
  }
  return traces;
}

/// Half the angle the image spans from the principal point to its nearest edge [rad].
double halfFieldOfView(const PinholeCamera& c) {
  const double x = std::min(c.cx, c.width - c.cx) / c.fx;
  const double y = std::min(c.cy, c.height - c.cy) / c.fy;
  return std::atan(std::max(1e-6, std::min(x, y)));
}

/// Angular radius [rad] of the smallest cap about `m` holding every point of the traces.
double capRadius(const std::vector<Trace>& traces, const Eigen::Vector3d& m) {
  double cos_min = 1.0;
  for (const Trace& t : traces) {
    for (const auto* set : {&t.points, &t.dots, &t.keys}) {
      for (const Eigen::Vector3d& p : *set) cos_min = std::min(cos_min, p.dot(m));
    }
  }
  return std::acos(std::clamp(cos_min, -1.0, 1.0));
}

/// The camera of SphereViewSettings::zoom: on the mean direction m of the traces, looking at the
/// centre, world z up (y when m is along z), at the distance where the cap about m holding the
/// traces fills 85 % of the half field of view (at least 0.05 above the surface). Returns the
/// cap's angular radius, or nullopt (camera unchanged) when the traces have no mean direction.
std::optional<double> zoomOnTraces(const std::vector<Trace>& traces, PinholeCamera& camera) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Trace& t : traces) {
    for (const Eigen::Vector3d& p : t.points) sum += p;
  }
  if (!(sum.norm() > 1e-6)) return std::nullopt;
  const Eigen::Vector3d m = sum.normalized();
  const double cap = std::max(capRadius(traces, m), 0.5 * kPi / 180);
  if (cap > 0.5 * kPi)
    return std::nullopt;  // more than a hemisphere: the whole-sphere view is better
  const double distance =
      std::max(1.05, std::cos(cap) + std::sin(cap) / std::tan(0.85 * halfFieldOfView(camera)));
  const Eigen::Vector3d up =
      std::abs(m.z()) < 0.99 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
  camera.world_p_camera = distance * m;
  camera.world_R_camera = lookAtRotation(camera.world_p_camera, Eigen::Vector3d::Zero(), up);
  return cap;
}

/// Grid spacing [deg] for a view of the cap of angular radius `cap` [rad] (whole sphere: 30).
double gridSpacingDeg(std::optional<double> cap) {
  if (!cap) return 30.0;
  const double wanted = 2.0 * (*cap * 180 / kPi) / 4.0;  // about four lines across the cap
  for (double d : {30.0, 15.0, 10.0, 5.0, 2.0, 1.0, 0.5}) {
    if (d <= wanted) return d;
  }
  return 0.5;
}

/// The point of a polyline at arc length `distance` before its end; nullopt if it is shorter.
std::optional<Eigen::Vector3d> pointBeforeEnd(const std::vector<Eigen::Vector3d>& points,
                                              double distance) {
  double walked = 0.0;
  for (std::size_t i = points.size(); i-- > 1;) {
    const double step = (points[i] - points[i - 1]).norm();
    if (walked + step >= distance && step > 0) {
      return points[i] + (points[i - 1] - points[i]) * ((distance - walked) / step);
    }
    walked += step;
  }
  return std::nullopt;
}

/// Radius of the keyframe points: kKeyRadius r, but no more than 0.3 of the median distance
/// between consecutive keys (dense keys would hide the trace); nullopt (not drawn) when that is
/// below 1.3 r: keys that dense are a sampled curve, not keyframes worth marking.
std::optional<float> keyRadius(const std::vector<Eigen::Vector3d>& keys, float r) {
  if (keys.size() < 3) return kKeyRadius * r;
  const float fit = static_cast<float>(0.3 * medianStep(keys));
  if (fit < 1.3f * r) return std::nullopt;
  return std::min(fit, kKeyRadius * r);
}

/// Lambert with a headlight and a key light; n faces the viewer, dir is the ray direction.
float lambert(const Vec3f& n, const Vec3f& dir, const Vec3f& key, const ShadingOptions& s) {
  return s.headlight * std::max(0.0f, -n.dot(dir)) + s.key * std::max(0.0f, n.dot(key)) + s.ambient;
}

std::string formatSeconds(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g s", s);
  return text;
}

/// Tube radius [world units] of `radius_px` pixels where the sphere is nearest the camera.
float worldRadius(const PinholeCamera& camera, float radius_px) {
  const double depth = std::max(camera.world_p_camera.norm() - 1.0, 1e-3);
  return static_cast<float>(std::clamp(radius_px * depth / camera.fy, 1e-6, 0.1));
}

class SphereScene {
 public:
  /// The traces as Embree geometry (first curve's tube radius r) and the grid every
  /// `grid_deg` degrees, near the direction `grid_centre` within `grid_cap` radians (pi: all).
  SphereScene(const std::vector<Trace>& traces, std::size_t curve_count, float r, double grid_deg,
              const Eigen::Vector3d& grid_centre, double grid_cap, const SphereViewSettings& s)
      : settings_(s), device_(s.device_config), scene_(newScene(device_)) {
    key_world_ =
        (s.camera.world_R_camera.cast<float>() * s.shading.key_direction_camera).normalized();
    for (const Trace& t : traces) addTrace(t, curve_count, r);
    addGrid(grid_deg, grid_centre, grid_cap, kGridRadius * r);
    rtcCommitScene(scene_.get());
    device_.check("building the sphere view");
  }

  Image trace() const;
  std::size_t keysDrawn() const { return keys_drawn_; }

 private:
  void addTrace(const Trace& trace, std::size_t curve_count, float r);
  void addGrid(double spacing_deg, const Eigen::Vector3d& centre, double cap, float radius);
  void material(unsigned id, const Vec3f& albedo) {
    if (id >= albedo_.size()) albedo_.resize(id + 1, Vec3f::Zero());
    albedo_[id] = albedo;
  }
  Vec4f shadeSample(const Vec3f& origin, const Vec3f& dir, RTCIntersectContext& ctx) const;

  const SphereViewSettings& settings_;
  mutable EmbreeDevice device_;  // check() records and clears errors
  EmbreeScene scene_;
  std::vector<Vec3f> albedo_;  // by geometry id
  Vec3f key_world_;
  std::size_t keys_drawn_ = 0;
};

void SphereScene::addTrace(const Trace& trace, std::size_t curve_count, float r) {
  const CurveShape shape = curveShape(trace.curve, r);
  const Vec3f color = sphereCurveColor(trace.curve, trace.axis, curve_count);
  const Eigen::Vector3d eye = settings_.camera.world_p_camera;
  auto moved = [&](const Eigen::Vector3d& p, double toward) -> Eigen::Vector3d {
    return toward > 0 ? Eigen::Vector3d(p + toward * (eye - p).normalized()) : p;
  };
  std::vector<Eigen::Vector3d> points;
  points.reserve(trace.points.size());
  for (const Eigen::Vector3d& p : trace.points) points.push_back(moved(p, shape.toward));
  CurveBuffers tube;
  tube.addPolyline(points, shape.radius);
  material(attachCurves(device_, scene_.get(), RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE, tube), color);
  // Arrowhead: a cone ending just clear of the last keyframe point, kArrowLength r long.
  const std::optional<Eigen::Vector3d> tip = pointBeforeEnd(points, (kKeyRadius + 0.6) * r);
  const std::optional<Eigen::Vector3d> base =
      pointBeforeEnd(points, (kKeyRadius + 0.6 + kArrowLength) * r);
  if (tip && base) {
    CurveBuffers cone;
    cone.addSegment(*base, kArrowRadius * shape.radius, *tip, 0.0f);
    material(attachCurves(device_, scene_.get(), RTC_GEOMETRY_TYPE_CONE_LINEAR_CURVE, cone), color);
  }
  auto spheres = [&](const std::vector<Eigen::Vector3d>& centres, double toward, float radius) {
    std::vector<Vec4f> out;
    for (const Eigen::Vector3d& p : centres) {
      const Vec3f q = moved(p, toward).cast<float>();
      out.emplace_back(q.x(), q.y(), q.z(), radius);
    }
    return out;
  };
  if (!trace.dots.empty()) {
    material(attachSpheres(device_, scene_.get(),
                           spheres(trace.dots, shape.toward, kDotRadius * shape.radius)),
             kDotColor);
  }
  if (const std::optional<float> key_radius = keyRadius(trace.keys, r);
      key_radius && !trace.keys.empty()) {
    material(attachSpheres(device_, scene_.get(), spheres(trace.keys, 0.0, *key_radius)),
             kKeyColor);
    keys_drawn_ += trace.keys.size();
  }
}

void SphereScene::addGrid(double spacing_deg, const Eigen::Vector3d& centre, double cap,
                          float radius) {
  CurveBuffers grid;
  const double spacing = spacing_deg * kPi / 180;
  const double step = std::min(2.0 * kPi / 180, spacing / 5);
  const int n = static_cast<int>(std::ceil(2 * kPi / step));
  const double cos_cap = std::cos(std::min(cap, kPi));
  std::vector<Eigen::Vector3d> run;
  // Keeps the pieces of a circle (points f(0..n), nullopt: a gap) that lie inside the cap.
  auto addCircle = [&](auto&& f) {
    run.clear();
    for (int i = 0; i <= n; ++i) {
      const std::optional<Eigen::Vector3d> p = f(2 * kPi * i / n);
      if (p && (cap >= kPi || p->dot(centre) >= cos_cap)) {
        run.push_back(*p);
      } else {
        grid.addPolyline(run, radius);
        run.clear();
      }
    }
    grid.addPolyline(run, radius);
  };
  // Meridians (great circles through the poles). Finer than 30 degrees they would crowd the
  // poles: meridian m stops at the latitude where the meridians that go on (those whose index has
  // more factors 2) are still 0.6 x spacing apart: cos(lat) >= 0.6 / 2^v, v the 2-adic valuation of
  // m.
  const int meridians = static_cast<int>(std::lround(kPi / spacing));
  for (int m = 0; m < meridians; ++m) {
    const double phi = m * spacing;
    int v = 0;
    while (m > 0 && ((m >> v) & 1) == 0) ++v;
    const double max_lat =
        m == 0 || spacing_deg >= 30 ? kPi : std::acos(std::min(1.0, 0.6 / std::ldexp(1.0, v)));
    addCircle([&](double th) -> std::optional<Eigen::Vector3d> {
      if (std::abs(std::asin(std::sin(th))) > max_lat + 1e-9) return std::nullopt;
      return Eigen::Vector3d(std::cos(th) * std::cos(phi), std::cos(th) * std::sin(phi),
                             std::sin(th));
    });
  }
  const int parallels = static_cast<int>(std::lround(0.5 * kPi / spacing));
  for (int p = 1 - parallels; p < parallels; ++p) {
    const double lat = p * spacing;
    addCircle([&](double ph) -> std::optional<Eigen::Vector3d> {
      return Eigen::Vector3d(std::cos(lat) * std::cos(ph), std::cos(lat) * std::sin(ph),
                             std::sin(lat));
    });
  }
  if (!grid.empty())
    material(attachCurves(device_, scene_.get(), RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE, grid),
             kGridColor);
}

Vec4f SphereScene::shadeSample(const Vec3f& origin, const Vec3f& dir,
                               RTCIntersectContext& ctx) const {
  const ShadingOptions& sh = settings_.shading;
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_.get(), &ctx, &rh);
  const bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  const float t_hit = hit ? rh.ray.tfar : std::numeric_limits<float>::infinity();

  // The unit sphere along the ray: |o + t d|^2 = 1.
  const float b = origin.dot(dir);
  const float disc = b * b - (origin.squaredNorm() - 1.0f);
  const bool crosses = disc > 0;
  const float root = crosses ? std::sqrt(disc) : 0.0f;
  const float t0 = -b - root, t1 = -b + root;

  Vec4f out = Vec4f::Zero();
  if (hit) {
    Vec3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    const float len = n.norm();
    n = len > 1e-30f ? Vec3f(n / len) : Vec3f(-dir);
    if (n.dot(dir) > 0) n = -n;
    const Vec3f rgb = lambert(n, dir, key_world_, sh) * albedo_[rh.hit.geomID];
    out = Vec4f(rgb.x(), rgb.y(), rgb.z(), 1.0f);
    if (settings_.style == SphereStyle::kWireframe && crosses && t_hit > 0.5f * (t0 + t1))
      out *= kBackDim;
  }
  if (settings_.style == SphereStyle::kTranslucent && crosses) {
    for (const float t : {t1, t0}) {  // back layer first, then the front one over it
      if (!(t > 0.0f && t < t_hit)) continue;
      Vec3f n = origin + t * dir;
      n.normalize();
      const float facing = std::abs(n.dot(dir));
      if (n.dot(dir) > 0) n = -n;
      const float edge = 1.0f - facing;
      const float alpha = 0.1f + 0.5f * edge * edge * edge;
      const Vec3f rgb = lambert(n, dir, key_world_, sh) * kShellColor;
      out = Vec4f(alpha * rgb.x(), alpha * rgb.y(), alpha * rgb.z(), alpha) + (1.0f - alpha) * out;
    }
  }
  return out;
}

Image SphereScene::trace() const {
  const PinholeCamera& cam = settings_.camera;
  Image image;
  image.width = cam.width;
  image.height = cam.height;
  image.rgba.assign(4 * static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height),
                    0.0f);
  const CameraRayBasis basis = cam.rayBasis();
  const int spp = settings_.spp;
  auto rows = [&](const tbb::blocked_range<int>& range) {
    ScopedFlushDenormals flush;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int j = range.begin(); j != range.end(); ++j) {
      for (int i = 0; i < cam.width; ++i) {
        const auto pixel = static_cast<std::uint32_t>(j * cam.width + i);
        Vec4f sum = Vec4f::Zero();
        for (int k = 0; k < spp; ++k) {
          Eigen::Vector2f o(0.5f, 0.5f);
          if (spp > 1) {
            o = sampling::cmj(static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(spp),
                              sampling::patternSeed(0, pixel, sampling::kPixelPosition));
          }
          const Vec3f dir =
              basis.direction(static_cast<float>(i) + o.x(), static_cast<float>(j) + o.y())
                  .normalized();
          sum += shadeSample(basis.origin, dir, ctx);
        }
        Vec4f::Map(&image.rgba[4 * static_cast<std::size_t>(pixel)]) =
            sum / static_cast<float>(spp);
      }
    }
  };
  // More threads than cores only oversubscribes; pixels never depend on the count.
  const int threads = std::min(settings_.threads, tbb::info::default_concurrency());
  std::unique_ptr<tbb::task_arena> arena = threads > 0 ? std::make_unique<tbb::task_arena>(threads)
                                                       : std::make_unique<tbb::task_arena>();
  arena->execute([&] { tbb::parallel_for(tbb::blocked_range<int>(0, cam.height, 4), rows); });
  device_.check("rendering the sphere view");
  return image;
}

/// Legend entries: a swatch (a line in a colour, or a disc) and a text.
struct LegendEntry {
  enum class Mark { kLine, kDisc, kGrid, kTitle } mark = Mark::kLine;
  Vec3f color = Vec3f::Zero();
  std::string text;
};

void drawLegend(Image& image, const TextPainter& font, const std::vector<LegendEntry>& entries) {
  const int pad = std::max(4, font.lineHeight() / 3);
  const int swatch = 2 * font.lineHeight();
  int text_width = 0;
  for (const LegendEntry& e : entries) text_width = std::max(text_width, font.width(e.text));
  const int line = font.lineHeight();
  const int x0 = pad, y0 = pad;
  const int x1 = x0 + 2 * pad + swatch + pad + text_width + 2 * pad;
  const int y1 = y0 + 2 * pad + line * static_cast<int>(entries.size());
  fillRect(image, x0, y0, x1, y1, kBorderColor, 0.9f);
  fillRect(image, x0 + 1, y0 + 1, x1 - 1, y1 - 1, kBoxColor, 0.92f);
  int baseline = y0 + pad + font.ascent();
  for (const LegendEntry& e : entries) {
    const int mid = baseline - (font.ascent() - font.descent()) / 2 - 1;
    const int sx = x0 + 2 * pad;
    int tx = sx + swatch + pad;
    switch (e.mark) {
      case LegendEntry::Mark::kLine:
        fillRect(image, sx, mid - 2, sx + swatch, mid + 2, e.color);
        break;
      case LegendEntry::Mark::kGrid:
        fillRect(image, sx, mid, sx + swatch, mid + 1, e.color);
        break;
      case LegendEntry::Mark::kDisc:
        fillDisc(image, sx + 0.5 * swatch, mid + 0.5, 0.3 * line + 1.0, kTextColor);
        fillDisc(image, sx + 0.5 * swatch, mid + 0.5, 0.3 * line, e.color);
        break;
      case LegendEntry::Mark::kTitle:
        tx = sx;
        break;
    }
    font.draw(image, tx, baseline, e.text, kTextColor);
    baseline += line;
  }
}

/// The legend, the axis names beside the arrowheads and a panel title (bottom right; the grid
/// spacing goes there instead of into the legend).
void annotate(Image& image, const std::vector<Trace>& traces,
              const std::vector<SphereCurve>& curves, const SphereViewSettings& s,
              const SphereViewReport& report, const std::string& title,
              std::vector<std::string>& warnings) {
  const std::optional<std::string> font_path =
      s.font_path.empty() ? defaultFontPath() : std::optional(s.font_path);
  if (!font_path) {
    warnings.push_back(
        "no font found (install fonts-dejavu-core or set DQPOSE_FONT): the legend has no text");
    return;
  }
  const int size = std::clamp(
      static_cast<int>(std::lround(9.0 + std::min(s.camera.width, s.camera.height) / 80.0)), 9, 64);
  const TextPainter font(*font_path, size);
  // Axis names at the arrowheads, pushed outwards from the sphere's centre in the image.
  const std::optional<Eigen::Vector2d> centre = s.camera.project(Eigen::Vector3d::Zero());
  std::vector<bool> named(3, false);
  for (const Trace& t : traces) {
    if (named[static_cast<std::size_t>(t.axis)]) continue;
    named[static_cast<std::size_t>(t.axis)] = true;
    const std::optional<Eigen::Vector2d> tip = s.camera.project(t.points.back());
    if (!tip || !centre) continue;
    Eigen::Vector2d away = *tip - *centre;
    away = away.norm() > 1e-9 ? Eigen::Vector2d(away.normalized()) : Eigen::Vector2d(1, 0);
    const std::string name = kAxisNames[t.axis];
    const Eigen::Vector2d at = *tip + away * (0.9 * size);
    // Facing away from the camera: on the far half of the sphere, so fainter.
    const Eigen::Vector3d to_eye = s.camera.world_p_camera - t.points.back();
    const float opacity = to_eye.dot(t.points.back()) >= 0 ? 1.0f : 0.5f;
    const Vec3f color = curves.size() == 1 ? sphereCurveColor(0, t.axis, 1) : kTextColor;
    font.draw(image, static_cast<int>(std::lround(at.x() - 0.5 * font.width(name))),
              static_cast<int>(std::lround(at.y() + 0.5 * (font.ascent() - font.descent()))), name,
              color, opacity);
  }
  char grid[48];
  std::snprintf(grid, sizeof(grid), "grid %g\u00b0", report.grid_deg);
  if (!title.empty()) {
    const std::string text = title + ", " + grid;
    const int pad = std::max(4, font.lineHeight() / 3);
    font.draw(image, image.width - 2 * pad - font.width(text), image.height - pad - font.descent(),
              text, kTextColor);
  }
  if (!s.legend) return;
  std::vector<LegendEntry> entries;
  if (curves.size() == 1) {
    if (!curves[0].label.empty())
      entries.push_back({LegendEntry::Mark::kTitle, Vec3f::Zero(), curves[0].label});
    for (int a = 0; a < 3; ++a) {
      if (s.axes[static_cast<std::size_t>(a)]) {
        entries.push_back({LegendEntry::Mark::kLine, sphereCurveColor(0, a, 1),
                           std::string("body ") + kAxisNames[a]});
      }
    }
  } else {
    for (std::size_t c = 0; c < curves.size(); ++c) {
      entries.push_back(
          {LegendEntry::Mark::kLine, sphereCurveColor(c, 0, curves.size()), curves[c].label});
    }
  }
  if (report.keyframes > 0) entries.push_back({LegendEntry::Mark::kDisc, kKeyColor, "keyframes"});
  if (report.dots > 0)
    entries.push_back(
        {LegendEntry::Mark::kDisc, kDotColor, "every " + formatSeconds(report.tick_interval_s)});
  if (title.empty()) entries.push_back({LegendEntry::Mark::kGrid, kGridColor, grid});
  drawLegend(image, font, entries);
}

/// One view of the traces of s.axes (zoomed when s.zoom); report.tick_interval_s is set, the
/// counts add up over panels.
Image renderPanel(const std::vector<SphereCurve>& curves, SphereViewSettings s,
                  SphereViewReport& report, const std::string& title) {
  SphereViewReport part;
  part.tick_interval_s = report.tick_interval_s;
  const std::vector<Trace> traces = sampleTraces(curves, s, part.tick_interval_s, part);
  std::optional<double> cap;
  if (s.zoom) {
    cap = zoomOnTraces(traces, s.camera);
    if (!cap)
      part.warnings.push_back("the traces cover more than a hemisphere: showing the whole sphere");
  }
  part.grid_deg = gridSpacingDeg(cap);
  // The grid near the traces only (a zoomed view may need a fine one); the whole one otherwise.
  const Eigen::Vector3d look = s.camera.world_p_camera.normalized();
  const SphereScene scene(traces, curves.size(), worldRadius(s.camera, s.line_radius_px),
                          part.grid_deg, look, cap ? std::min(kPi, 2.5 * *cap + 0.1) : kPi, s);
  part.keyframes = scene.keysDrawn();
  Image image = scene.trace();
  annotate(image, traces, curves, s, part, title, part.warnings);
  report.curves_drawn = part.curves_drawn;
  report.dots += part.dots;
  report.keyframes += part.keyframes;
  report.grid_deg = part.grid_deg;
  for (const std::string& w : part.warnings) {
    if (std::find(report.warnings.begin(), report.warnings.end(), w) == report.warnings.end())
      report.warnings.push_back(w);
  }
  return image;
}

}  // namespace

PinholeCamera sphereViewCamera(int width, int height, double fov_deg) {
  PinholeCamera camera;
  camera.width = width;
  camera.height = height;
  setVerticalFieldOfView(camera, fov_deg);
  if (width > height) camera.cx = width - 0.5 * height;
  const Eigen::Vector3d eye(3.1, -2.55, 1.95);
  camera.world_p_camera = eye;
  camera.world_R_camera = lookAtRotation(eye, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  return camera;
}

double autoTickInterval(double span_s, int target) {
  if (!(span_s > 0) || !std::isfinite(span_s) || target < 1) return 0.0;
  double step = std::pow(10.0, std::floor(std::log10(span_s / target)));
  for (;;) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (span_s / (m * step) <= target * (1 + 1e-12)) return m * step;
    }
    step *= 10.0;
  }
}

Eigen::Vector3f sphereCurveColor(std::size_t curve, int axis, std::size_t curve_count) {
  if (curve_count <= 1) {
    static const Vec3f axes[3] = {hex(0xd62728), hex(0x2ca02c), hex(0x1f77b4)};
    return axes[std::clamp(axis, 0, 2)];
  }
  static const Vec3f palette[8] = {hex(0xd55e00), hex(0x0072b2), hex(0x009e73), hex(0xe69f00),
                                   hex(0xcc79a7), hex(0x56b4e9), hex(0xf0e442), hex(0x000000)};
  return palette[curve % 8];
}

Image renderSphereView(const std::vector<SphereCurve>& curves, const SphereViewSettings& settings,
                       SphereViewReport* report_out) {
  SphereViewSettings s = settings;
  s.camera.validate();
  if (curves.empty()) throw InputError("sphere view: no rotation curve to draw");
  if (curves.size() > kMaxSphereCurves) {
    throw InputError("sphere view: at most " + std::to_string(kMaxSphereCurves) + " curves (got " +
                     std::to_string(curves.size()) + ")");
  }
  if (!s.axes[0] && !s.axes[1] && !s.axes[2]) throw InputError("sphere view: no body axis chosen");
  if (s.spp < 1 || s.spp > kMaxSpp) throw InputError("spp must be 1.." + std::to_string(kMaxSpp));
  if (s.threads < 0) throw InputError("threads must be >= 0");
  if (!std::isfinite(s.start_s) || !std::isfinite(s.end_s))
    throw InputError("sphere view: start and end must be finite");
  if (s.end_s < s.start_s) throw InputError("sphere view: the end time is before the start time");
  if (!(std::isfinite(s.line_radius_px) && s.line_radius_px >= 0.25f &&
        s.line_radius_px <= 100.0f)) {
    throw InputError("sphere view: line radius must be 0.25..100 pixels");
  }
  for (const SphereCurve& c : curves) {
    if (!c.sampler) throw InputError("sphere view: curve '" + c.label + "' has no sampler");
    if (!std::isfinite(c.start_s) || !std::isfinite(c.end_s) || c.end_s < c.start_s) {
      throw InputError("sphere view: curve '" + c.label + "' has no valid time span");
    }
  }
  SphereViewReport report;
  if (s.tick_interval_s) {
    const double dt = *s.tick_interval_s;
    if (!std::isfinite(dt) || dt < 0) throw InputError("tick interval must be >= 0 and finite");
    if (dt > 0 && (s.end_s - s.start_s) / dt >= static_cast<double>(kMaxSphereTicks)) {
      throw InputError("tick interval " + formatSeconds(dt) + " gives more than " +
                       std::to_string(kMaxSphereTicks) + " dots over the window");
    }
    report.tick_interval_s = dt;
  } else {
    report.tick_interval_s = autoTickInterval(s.end_s - s.start_s);
  }
  std::vector<int> axes;
  for (int a = 0; a < 3; ++a) {
    if (s.axes[static_cast<std::size_t>(a)]) axes.push_back(a);
  }
  Image image;
  if (!s.zoom || axes.size() == 1) {
    image = renderPanel(curves, s, report, "");
  } else {
    // One zoomed panel per axis, side by side, each with the camera of sphereViewCamera for its
    // width and the given vertical field of view; the legend in the first.
    const int n = static_cast<int>(axes.size());
    if (s.camera.width < 16 * n)
      throw InputError("sphere view: the image is too narrow for one panel per axis");
    const double fov_deg = 2.0 * std::atan(0.5 * s.camera.height / s.camera.fy) * 180.0 / kPi;
    image.width = s.camera.width;
    image.height = s.camera.height;
    image.rgba.assign(
        4 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height), 0.0f);
    for (int k = 0; k < n; ++k) {
      const int x0 = s.camera.width * k / n, x1 = s.camera.width * (k + 1) / n;
      SphereViewSettings panel = s;
      panel.axes = {false, false, false};
      panel.axes[static_cast<std::size_t>(axes[static_cast<std::size_t>(k)])] = true;
      panel.camera = sphereViewCamera(x1 - x0, s.camera.height, fov_deg);
      panel.legend = s.legend && k == 0;
      const Image part =
          renderPanel(curves, panel, report,
                      std::string("body ") + kAxisNames[axes[static_cast<std::size_t>(k)]]);
      for (int j = 0; j < image.height; ++j) {
        std::copy_n(
            &part.rgba[4 * static_cast<std::size_t>(j) * static_cast<std::size_t>(part.width)],
            4 * static_cast<std::size_t>(part.width),
            &image.rgba[4 * (static_cast<std::size_t>(j) * static_cast<std::size_t>(image.width) +
                             static_cast<std::size_t>(x0))]);
      }
      if (k > 0) fillRect(image, x0, 0, x0 + 1, image.height, kBorderColor);
    }
  }
  if (report_out) *report_out = std::move(report);
  return image;
}

}  // namespace dqpose::render
