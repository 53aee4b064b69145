// The sphere view of rotation curves (`dqpose render --sphere`), the picture the original study
// drew to judge an interpolation: for each rotation curve world_R_body(t) and each chosen body
// axis e_a (a = x, y, z), the trace R(t) e_a on the unit sphere.
//
// What is drawn (one still image, traced with Embree):
//  - each trace as a tube (RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE) through samples at 240 Hz (at
//    least 2000 over the window, at most 20000) and at every keyframe time (so the kinks of the
//    per-segment methods are exact), with a cone arrowhead near its end (the direction of time);
//  - the keyframes R(t_i) e_a as dark points a little wider than the tube (not when they lie
//    closer than about four tube widths apart: a densely sampled log is a curve, not keyframes);
//  - white dots at equal time steps t_j = start + j * tick_interval: speed shows as the spacing
//    of the dots (NLERP, SLERP and ScLERP trace the same arc at different speeds);
//  - the unit sphere: translucent (opacity rising towards the silhouette, so traces on the far
//    side show through, fainter), or a wireframe whose far half is dimmed; both with a
//    latitude/longitude grid about world z, every 30 degrees (finer in a zoomed view; meridians
//    thinned towards the poles);
//  - a colour legend (top left), the axis name beside each arrowhead (image_annotation.h).
// Sizes are in pixels where the sphere is nearest the camera (line_radius_px), so a zoomed view
// keeps thin lines. Colours: with one curve its axes x, y, z are red, green, blue; with several,
// each curve has its own colour (Okabe-Ito palette, colour-blind safe) for all its axes. Curve
// c > 0 is drawn thinner and moved towards the camera (along the ray, so it projects where it
// is) until it just shows as a ridge on curve c - 1: curves that share an arc show as a stripe
// on a tube instead of hiding each other, on the near and the far side of the sphere alike.
// The camera is render's PinholeCamera (OpenCV axes) in the frame of world_R_body; pixels are
// linear RGB premultiplied by coverage, as Renderer's (write them with writeImage).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/embree_device.h"
#include "render/renderer.h"
#include "render/shading.h"
#include "render/timeline.h"

namespace dqpose::render {

inline constexpr std::size_t kMaxSphereCurves = 16;
/// Largest number of equal-time dots per trace.
inline constexpr std::size_t kMaxSphereTicks = 100000;

enum class SphereStyle { kTranslucent, kWireframe };

/// One rotation curve.
struct SphereCurve {
  PoseSampler sampler;   ///< its rotation is world_R_body(t) (the position is not used)
  double start_s = 0.0;  ///< the curve's own span; drawn where it meets the view's window
  double end_s = 0.0;
  std::vector<double> key_times_s;  ///< keyframes: the trace passes through them; drawn as points
  std::string label;                ///< legend entry (e.g. the method or the file)
};

struct SphereViewSettings {
  PinholeCamera camera;
  int spp = 16;          ///< samples per pixel, 1..kMaxSpp
  double start_s = 0.0;  ///< the time window shown
  double end_s = 0.0;
  std::array<bool, 3> axes{true, true, true};  ///< body x, y, z traced (at least one)
  std::optional<double> tick_interval_s;       ///< nullopt: autoTickInterval(window); 0: no dots
  SphereStyle style = SphereStyle::kTranslucent;
  bool legend = true;
  /// Point the camera (pose only) at the traces and move it so they fill the image: on their mean
  /// direction, looking at the centre, world z up (y when that is along z); a finer grid. With
  /// several axes, one such panel per axis side by side (sphereViewCamera of its width, the
  /// camera's vertical field of view), the legend in the first. Off: the camera as given.
  bool zoom = false;
  /// Tube radius of the first curve in pixels, where the sphere is nearest the camera (0.25..100).
  float line_radius_px = 2.4f;
  ShadingOptions shading;  ///< headlight, key light and ambient (the body colours are not used)
  int threads = 0;         ///< 0: all cores; never changes a pixel
  std::string device_config = kDefaultDeviceConfig;
  std::string font_path;  ///< legend font; empty: defaultFontPath() (no font: no text, a warning)
};

struct SphereViewReport {
  std::size_t curves_drawn = 0;  ///< curves that meet the window
  std::size_t dots = 0;          ///< equal-time dots, over all traces
  std::size_t keyframes = 0;  ///< keyframe points drawn, over all traces (dense keys are not drawn)
  double tick_interval_s = 0.0;  ///< the interval used (0: none)
  double grid_deg = 30.0;        ///< grid spacing (finer when zoomed; of the last panel)
  std::vector<std::string> warnings;
};

/// The sphere view's default camera: at (3.1, -2.55, 1.95) (4.46 from the centre) looking at the
/// sphere's centre, world z up in the image, vertical field of view `fov_deg`; the sphere is
/// centred in the right-hand height x height square of a landscape image (the legend goes to
/// its left), else in the middle.
PinholeCamera sphereViewCamera(int width, int height, double fov_deg = 31.0);

/// A round dot interval for a window of span_s seconds: the smallest of 1, 2, 5 x 10^k that
/// gives at most `target` steps (span_s > 0, finite; target >= 1).
double autoTickInterval(double span_s, int target = 40);

/// Linear RGB of curve `curve` (of `curve_count`), body axis `axis` (0, 1, 2), by the rule of
/// the file comment.
Eigen::Vector3f sphereCurveColor(std::size_t curve, int axis, std::size_t curve_count);

/// Renders the sphere view. Throws InputError on bad settings (no curve, more than
/// kMaxSphereCurves, no axis, a window that is not finite or ends before it starts, a curve
/// span that is not finite, a negative or too small tick interval, a non-finite rotation),
/// RenderError on Embree failures. Curves that miss the window are skipped with a warning.
Image renderSphereView(const std::vector<SphereCurve>& curves, const SphereViewSettings& settings,
                       SphereViewReport* report = nullptr);

}  // namespace dqpose::render
