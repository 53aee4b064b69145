// dqpose render --trajectory FILE (--mesh FILE | --points FILE [--point-radius R]) --size WxH
//               (--intrinsics fx,fy,cx,cy | --fov DEG) (--camera px,py,pz,qx,qy,qz,qw |
//               --look-at EYE,TARGET,UP) [--fps F] [--start T] [--end T] [--frames FIRST:LAST]
//               [--spp N] [--motion-blur SHUTTER] [--draw-trajectory] [--ghosts N] [--shadows]
//               [--ao N] [--background R,G,B|transparent] [--scale S] [--method M [--order K]
//               [--coupling split|dq]] [--strobe N] [--quiet] [--count-frames] -o PATTERN
// dqpose render --sphere --trajectory FILE [--trajectory FILE ...] [--method M[,M...]]
//               [--axes x,y,z] [--tick-interval S] [--sphere-style translucent|wireframe]
//               [--label TEXT ...] [--no-legend] [--size WxH] [--intrinsics ... | --fov DEG]
//               [--camera ... | --look-at ...] [--start T] [--end T] [--spp N] [--background ...]
//               -o OUT.png
//
// Frame k shows the body at t_k = start + k / fps for every t_k <= end (DESIGN.md), placed by
// world_T_body(t_k) interpolated from the trajectory with --method (the dispatcher of
// dq/pose_interpolator.h, as `dqpose interp`; --order / --coupling for bspline, as there).
// --strobe N: one image, the body at N in-between times start + (j + 1/2) (end - start) / N.
// --sphere: one image of the rotation curves on the unit sphere (render/sphere_view.h), one curve
// per trajectory and method (trajectory-major), all on the first trajectory's clock.
// Everything else lives in render/ (render::renderSequence, render::renderSphereView); this file
// parses and delegates.
#include <malloc.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "dq/pose_interpolator.h"
#include "dq/quaternion.h"
#include "fusion/interp/interp.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"
#include "render/camera.h"
#include "render/color.h"
#include "render/errors.h"
#include "render/image_output.h"
#include "render/motion_blur.h"
#include "render/sequence.h"
#include "render/sphere_view.h"
#include "render/video_output.h"
#include "tools/cli_parse.h"
#include "tools/commands.h"

namespace dqpose::tools {
namespace {

struct RenderArgs {
  std::vector<std::string> trajectories;
  std::string mesh, points, size, intrinsics, camera, look_at, start, end, frames, output;
  std::string background = "transparent";
  std::string color;
  std::vector<std::string> methods{"slerp"};
  int order = 4;
  std::string coupling = "split";
  std::string format = "auto";
  double point_radius = 0.0;
  double scale = 1.0;
  std::string up = "z";
  std::string mesh_transform;
  double fov_deg = 0.0;
  double fps = 30.0;
  int spp = 1;
  double shutter = 0.0;
  int motion_keys = 0;
  bool draw_trajectory = false;
  double path_radius = 0.0;
  double path_width = 0.0;
  double follow = 0.0;
  bool ground = false;
  int ghosts = 0;
  double ghost_spacing = 0.0;
  bool shadows = false;
  int ao = 0;
  int threads = 0;
  int strobe = 0;
  bool sphere = false;
  std::vector<std::string> axes{"x", "y", "z"};
  double tick_interval = -1.0;  // < 0: automatic
  std::string sphere_style = "translucent";
  std::vector<std::string> labels;
  bool no_legend = false;
  bool zoom = false;
  bool quiet = false;
  bool count_frames = false;
  std::int64_t max_frames = render::kDefaultMaxFrames;
};

// --sphere defaults: render::sphereViewCamera of this size.
constexpr const char* kSphereSize = "560x440";
// --camera auto and --follow without --intrinsics / --fov: this vertical field of view [deg].
constexpr double kPlacedCameraFov = 45.0;

std::optional<Eigen::Vector3f> parseColor(const std::string& text) {
  const auto v = parseNumberList(text, 3);
  if (!v) return std::nullopt;
  for (double c : *v) {
    if (c < 0.0 || c > 1.0) return std::nullopt;
  }
  return Eigen::Vector3f(static_cast<float>((*v)[0]), static_cast<float>((*v)[1]),
                         static_cast<float>((*v)[2]));
}

/// world_T_body(t_s) of the trajectory, interpolated by the project's dispatcher
/// (dq::PoseInterpolator through fusion::makeInterpolator: the same curve as `dqpose interp`
/// with the same options); t_s in seconds since the log's first timestamp. Outside the log's
/// span (--start / --end or a motion-blur shutter reaching past it) the end poses are shown.
render::PoseSampler trajectorySampler(const fusion::PoseLog& log,
                                      const dq::PoseInterpolatorOptions& options) {
  auto curve =
      std::make_shared<const dq::PoseInterpolator<double>>(fusion::makeInterpolator(log, options));
  return [curve](double t_s) {
    const dq::InterpolatedPose<double> p = curve->evaluate(t_s);
    render::Pose pose;
    pose.rotation = p.rotation;
    pose.position = p.position;
    return pose;
  };
}

/// The camera of --size, --intrinsics / --fov and --camera / --look-at (values checked by the
/// validators); for what is not given, render::sphereViewCamera's (--sphere's defaults).
render::PinholeCamera cameraOf(const RenderArgs& args) {
  const ImageSize size =
      *parseImageSize(args.size.empty() ? kSphereSize : args.size);  // checked by the validator
  render::PinholeCamera camera = render::sphereViewCamera(size.width, size.height);
  if (!args.intrinsics.empty()) {
    const std::vector<double> k = *parseNumberList(args.intrinsics, 4);
    camera.fx = k[0];
    camera.fy = k[1];
    camera.cx = k[2];
    camera.cy = k[3];
  } else if (args.fov_deg > 0) {
    render::setVerticalFieldOfView(camera, args.fov_deg);
  }
  if (!args.camera.empty() && args.camera != "auto") {
    const std::vector<double> c = *parseNumberList(args.camera, 7);
    camera.world_p_camera = Eigen::Vector3d(c[0], c[1], c[2]);
    camera.world_R_camera = dq::quatFromXyzw(c[3], c[4], c[5], c[6]);
  } else if (!args.look_at.empty()) {
    const std::vector<double> v = *parseNumberList(args.look_at, 9);
    const Eigen::Vector3d eye(v[0], v[1], v[2]);
    camera.world_p_camera = eye;
    camera.world_R_camera = render::lookAtRotation(eye, Eigen::Vector3d(v[3], v[4], v[5]),
                                                   Eigen::Vector3d(v[6], v[7], v[8]));
  }
  return camera;
}

/// The curves of --method (a list), each checked as `dqpose interp` checks its one method.
std::vector<dq::PoseInterpolatorOptions> methodCurves(const CLI::App& cmd, const RenderArgs& args) {
  bool any_bspline = false;
  for (const std::string& m : args.methods) any_bspline = any_bspline || m == "bspline";
  std::vector<dq::PoseInterpolatorOptions> curves;
  for (const std::string& m : args.methods) {
    // --order / --coupling belong to the bspline entries of a list.
    if (m == "bspline" || !any_bspline) {
      curves.push_back(curveOptions(cmd, m, args.order, args.coupling));
    } else {
      dq::PoseInterpolatorOptions o;
      o.method = interpolationMethodNamed(m);  // checked by IsMember
      curves.push_back(o);
    }
  }
  return curves;
}

/// "slerp", or "bspline k=4 split" (order and coupling).
std::string methodLabel(const dq::PoseInterpolatorOptions& curve) {
  std::string label = interpolationMethodName(curve.method);
  if (curve.method == dq::InterpolationMethod::kBSpline) {
    label += " k=" + std::to_string(curve.order) + " " + poseCouplingName(curve.coupling);
  }
  return label;
}

/// A --start / --end value in ns on the logs' clock: absolute seconds in the logs' unit (parsed
/// exactly), or "+S", S seconds after the first pose (origin_ns).
std::int64_t timeOption(const std::string& text, std::int64_t origin_ns) {
  const std::int64_t t_ns = secondsToNs(text);  // checked by secondsValidator
  if (text.front() != '+') return t_ns;
  if (t_ns > std::numeric_limits<std::int64_t>::max() - origin_ns)
    throw render::InputError("time " + text + " is too late");
  return origin_ns + t_ns;
}

/// The time window of --start / --end as seconds since origin_ns; defaults [first_ns, last_ns].
/// A window that does not overlap [first_ns, last_ns] (it would show a clamped end pose only)
/// is an InputError.
std::pair<double, double> timeWindow(const RenderArgs& args, std::int64_t origin_ns,
                                     std::int64_t first_ns, std::int64_t last_ns) {
  const std::int64_t start_ns = args.start.empty() ? first_ns : timeOption(args.start, origin_ns);
  const std::int64_t end_ns = args.end.empty() ? last_ns : timeOption(args.end, origin_ns);
  if (start_ns > last_ns || end_ns < first_ns) {
    const auto seconds = fusion::formatTimestamp;
    throw render::InputError(
        "the time window [" + seconds(start_ns) + ", " + seconds(end_ns) +
        "] s misses the trajectory, which spans [" + seconds(first_ns) + ", " + seconds(last_ns) +
        "] s (--start / --end are on the log's clock; '+S' is S seconds after the first pose)");
  }
  if (end_ns < start_ns)
    throw render::InputError("--end " + args.end + " is before --start " + args.start);
  return {fusion::secondsSince(start_ns, origin_ns), fusion::secondsSince(end_ns, origin_ns)};
}

/// --background (checked by its validator); `fallback` instead of the default 'transparent'
/// when not null (--sphere draws on white).
std::optional<Eigen::Vector3f> backgroundOf(const CLI::App& cmd, const RenderArgs& args,
                                            const char* fallback) {
  const std::string text =
      cmd.count("--background") == 0 && fallback ? std::string(fallback) : args.background;
  if (text == "transparent") return std::nullopt;
  return parseColor(text);
}

/// The options of a moving body, which a sphere view has none of.
constexpr const char* kBodyOnlyOptions[] = {"--mesh",
                                            "--points",
                                            "--point-radius",
                                            "--scale",
                                            "--fps",
                                            "--frames",
                                            "--motion-blur",
                                            "--motion-keys",
                                            "--strobe",
                                            "--draw-trajectory",
                                            "--path-radius",
                                            "--ghosts",
                                            "--ghost-spacing",
                                            "--shadows",
                                            "--ao",
                                            "--color",
                                            "--max-frames",
                                            "--up",
                                            "--mesh-transform",
                                            "--path-width",
                                            "--follow",
                                            "--ground"};

void runSphere(const CLI::App& cmd, const RenderArgs& args) {
  for (const char* option : kBodyOnlyOptions) {
    if (cmd.count(option) > 0)
      throw CLI::ValidationError(std::string(option) + " does not apply to --sphere");
  }
  if (args.camera == "auto")
    throw CLI::ValidationError("--camera auto does not apply to --sphere (see --zoom)");
  const std::vector<dq::PoseInterpolatorOptions> methods = methodCurves(cmd, args);
  const std::string output_path = render::FramePattern(args.output).path(0);
  render::imageFormatFromPath(output_path);  // one picture: .png or .exr
  render::probeOutputPath(output_path);  // an unwritable -o fails now, before reading and rendering
  fusion::PoseReadOptions read_options;
  read_options.format = fusion::parsePoseFormat(args.format).value_or(fusion::PoseFormat::kAuto);
  std::vector<fusion::PoseLog> logs;
  for (const std::string& path : args.trajectories) {
    logs.push_back(fusion::readPoseLog(path, read_options));
    printWarnings(logs.back().warnings, args.quiet);
  }
  const std::size_t count = logs.size() * methods.size();
  if (!args.labels.empty() && args.labels.size() != count) {
    throw CLI::ValidationError("--label given " + std::to_string(args.labels.size()) +
                               " times for " + std::to_string(count) +
                               " curves (one per trajectory and method, trajectory first)");
  }
  if (count > render::kMaxSphereCurves) {
    throw CLI::ValidationError("--sphere draws at most " +
                               std::to_string(render::kMaxSphereCurves) + " curves (" +
                               std::to_string(logs.size()) + " trajectories x " +
                               std::to_string(methods.size()) + " methods)");
  }
  // One clock: the first trajectory's first timestamp is time 0 for every curve.
  const std::int64_t origin_ns = logs.front().t_ns.front();
  std::int64_t first_ns = origin_ns, last_ns = logs.front().t_ns.back();
  for (const fusion::PoseLog& log : logs) {
    first_ns = std::min(first_ns, log.t_ns.front());
    last_ns = std::max(last_ns, log.t_ns.back());
  }
  std::vector<render::SphereCurve> curves;
  for (const fusion::PoseLog& log : logs) {
    const double offset_s = fusion::secondsSince(log.t_ns.front(), origin_ns);
    std::vector<double> keys;
    for (std::int64_t t_ns : log.t_ns) keys.push_back(fusion::secondsSince(t_ns, origin_ns));
    for (const dq::PoseInterpolatorOptions& method : methods) {
      render::SphereCurve curve;
      const render::PoseSampler own = trajectorySampler(log, method);
      curve.sampler = [own, offset_s](double t_s) { return own(t_s - offset_s); };
      curve.start_s = keys.front();
      curve.end_s = keys.back();
      curve.key_times_s = keys;
      const std::string stem = std::filesystem::path(log.path).filename().string();
      curve.label = logs.size() == 1      ? methodLabel(method)
                    : methods.size() == 1 ? stem
                                          : stem + ": " + methodLabel(method);
      if (!args.labels.empty()) curve.label = args.labels[curves.size()];
      curves.push_back(std::move(curve));
    }
  }

  render::SphereViewSettings s;
  s.camera = cameraOf(args);
  s.spp = cmd.count("--spp") > 0 ? args.spp : 16;
  std::tie(s.start_s, s.end_s) = timeWindow(args, origin_ns, first_ns, last_ns);
  s.axes = {false, false, false};
  for (const std::string& a : args.axes) s.axes[static_cast<std::size_t>(a[0] - 'x')] = true;
  if (args.tick_interval >= 0) s.tick_interval_s = args.tick_interval;
  s.style = args.sphere_style == "wireframe" ? render::SphereStyle::kWireframe
                                             : render::SphereStyle::kTranslucent;
  s.legend = !args.no_legend;
  s.zoom = args.zoom;
  s.threads = args.threads;

  render::OutputOptions output;
  output.background_srgb = backgroundOf(cmd, args, "1,1,1");
  output.png_compression = 9;  // one picture: the smallest file, encoding time does not matter
  render::SphereViewReport report;
  const render::Image image = render::renderSphereView(curves, s, &report);
  render::writeStill(output_path, image, output);
  if (!args.quiet) {
    for (const std::string& w : report.warnings)
      std::fprintf(stderr, "dqpose: warning: %s\n", w.c_str());
  }
}

void runRender(const CLI::App& cmd, const RenderArgs& args) {
  if (args.sphere) return runSphere(cmd, args);
  // Without --sphere: one trajectory, one method, a body, a size, intrinsics and a camera.
  if (args.trajectories.size() != 1)
    throw CLI::ValidationError("--trajectory: several trajectories need --sphere");
  if (args.methods.size() != 1)
    throw CLI::ValidationError("--method: a list of methods needs --sphere");
  if (args.mesh.empty() && args.points.empty()) throw CLI::RequiredError("--mesh or --points");
  if (args.size.empty()) throw CLI::RequiredError("--size");
  const bool placed_camera = args.camera == "auto" || args.follow > 0;
  if (args.intrinsics.empty() && !(args.fov_deg > 0) && !placed_camera) {
    throw CLI::RequiredError("--intrinsics or --fov");
  }
  if (args.camera.empty() && args.look_at.empty() && !placed_camera)
    throw CLI::RequiredError("--camera or --look-at");
  const dq::PoseInterpolatorOptions curve = methodCurves(cmd, args).front();
  fusion::PoseReadOptions read_options;
  read_options.format = fusion::parsePoseFormat(args.format).value_or(fusion::PoseFormat::kAuto);
  const fusion::PoseLog log = fusion::readPoseLog(args.trajectories.front(), read_options);
  printWarnings(log.warnings, args.quiet);

  render::SequenceOptions options;
  options.body.kind =
      args.points.empty() ? render::BodySource::Kind::kMesh : render::BodySource::Kind::kPoints;
  options.body.path = args.points.empty() ? args.mesh : args.points;
  options.body.point_radius = static_cast<float>(args.point_radius);
  options.body.scale = args.scale;
  options.body.up = args.up;
  if (!args.mesh_transform.empty()) {
    const std::vector<double> m =
        *parseNumberList(args.mesh_transform, 8);  // checked by the validator
    options.body.offset = Eigen::Vector3d(m[0], m[1], m[2]);
    options.body.rotation = dq::quatFromXyzw(m[3], m[4], m[5], m[6]);
    options.body.scale *= m[7];
  }

  render::RenderSettings& s = options.settings;
  s.camera = cameraOf(args);
  if (placed_camera && args.intrinsics.empty() && !(args.fov_deg > 0))
    render::setVerticalFieldOfView(s.camera, kPlacedCameraFov);
  // --camera auto, or --follow without a camera orientation: the automatic view.
  s.auto_camera =
      args.camera == "auto" || (args.follow > 0 && args.camera.empty() && args.look_at.empty());
  s.follow_distance = args.follow;
  s.path_width_px = static_cast<float>(args.path_width);
  s.ground = args.ground;
  s.spp = args.spp;
  s.shutter = args.shutter;
  s.motion_keys = args.motion_keys;
  s.draw_trajectory = args.draw_trajectory;
  s.path_radius = static_cast<float>(args.path_radius);
  s.ghosts = args.ghosts;
  s.ghost_spacing_s = args.ghost_spacing;
  s.shading.shadows = args.shadows;
  s.shading.ao_samples = args.ao;
  s.threads = args.threads;
  if (!args.color.empty()) {
    const Eigen::Vector3f c = *parseColor(args.color);
    for (int i = 0; i < 3; ++i)
      s.shading.body_color[i] = static_cast<float>(render::srgbToLinear(c[i]));
  }
  for (std::int64_t t_ns : log.t_ns)
    s.path_knot_times_s.push_back(fusion::secondsSince(t_ns, log.t_ns.front()));

  // --start / --end are in the log's own time unit (seconds in TUM), parsed exactly.
  const std::int64_t origin_ns = log.t_ns.front();
  std::tie(options.timeline.start_s, options.timeline.end_s) =
      timeWindow(args, origin_ns, origin_ns, log.t_ns.back());
  options.timeline.fps = args.fps;
  if (args.strobe > 0) {
    // One image: the body at the midpoints of N equal parts of the window.
    const double t0 = options.timeline.start_s, span = options.timeline.end_s - t0;
    for (int j = 0; j < args.strobe; ++j)
      s.strobe_times_s.push_back(t0 + (j + 0.5) * span / args.strobe);
    s.mark_path_knots = true;
    options.first_frame = options.last_frame = 0;
    options.output.png_compression = 9;       // one picture: the smallest file
    options.max_frames = render::kMaxFrames;  // one picture, whatever --fps says
  }
  if (args.strobe == 0) options.max_frames = args.max_frames;
  if (args.count_frames) {  // for scripts that split the sequence with --frames (docs/farm.md)
    const std::int64_t count = render::checkedFrameCount(options.timeline, options.max_frames);
    render::loadBody(options.body);  // a bad mesh is refused here, before N processes start
    std::printf("%lld\n", static_cast<long long>(count));
    return;
  }

  if (!args.frames.empty()) {
    const FrameRange range = *parseFrameRange(args.frames);  // checked by the validator
    options.first_frame = range.first;
    options.last_frame = range.last;
  }
  options.output_pattern = args.output;
  options.output.background_srgb = backgroundOf(cmd, args, nullptr);
  options.progress = !args.quiet && ::isatty(STDERR_FILENO) == 1 && args.strobe == 0;

  const render::PoseSampler sampler = trajectorySampler(log, curve);
  // Keep freed memory in this process: every PNG file allocates and frees ~0.3 MB of zlib and
  // libpng state, which glibc would otherwise return to the kernel (heap trimming) and fault in
  // again, zero-filled, for the next file (~5 % of a 640x480 sequence's CPU time).
  ::mallopt(M_TRIM_THRESHOLD, 512 << 20);
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  const render::SequenceReport report = render::renderSequence(options, sampler);
  if (!args.quiet && report.frames_written > 0 && report.empty_frames == report.frames_written) {
    std::fprintf(
        stderr,
        "dqpose: warning: nothing is visible in any frame (is the body in front of the camera?)\n");
  }
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("render",
                                     "render a mesh or point cloud moving along a trajectory to an "
                                     "image sequence (Embree, PNG or EXR); "
                                     "--strobe: one image of the body at N poses; --sphere: one "
                                     "image of the rotation curves on the unit sphere");
  auto args = std::make_shared<RenderArgs>();

  cmd->add_option("--trajectory", args->trajectories,
                  "pose log of world_T_body (TUM, EuRoC CSV); with --sphere give it once per "
                  "trajectory to compare")
      ->required()
      ->type_name("FILE");
  cmd->add_option("--trajectory-format", args->format, "format of --trajectory: auto, tum, euroc")
      ->check(CLI::IsMember({"auto", "tum", "euroc"}))
      ->type_name("FORMAT")
      ->capture_default_str();
  CLI::Option_group* body =
      cmd->add_option_group("body", "what moves (exactly one; not with --sphere)");
  body->add_option("--mesh", args->mesh,
                   "triangle mesh (OBJ, PLY, STL, glTF2, FBX, Collada ... via assimp)")
      ->type_name("FILE");
  CLI::Option* points =
      body->add_option("--points", args->points,
                       "point cloud: PLY with vertices only, XYZ text, or any model's vertices")
          ->type_name("FILE");
  body->require_option(0, 1);
  addNumberOption(
      *cmd, "--point-radius", &args->point_radius,
      "sphere radius of each point [m, after --scale] (default: half the point spacing)",
      NumberRule::kPositive)
      ->needs(points)
      ->type_name("R");

  addNumberOption(
      *cmd, "--scale", &args->scale,
      "uniform scale of the model about the body origin: metres per model unit (e.g. 0.001 for mm)",
      NumberRule::kPositive)
      ->type_name("S")
      ->default_str(fusion::text::messageNumber(args->scale));
  cmd->add_option("--up", args->up,
                  "the model's up axis, turned onto the body's +z (Y-up models such as glTF and "
                  "most OBJ: y; "
                  "upside down: -z): y turns 90 deg about x, x -90 deg about y, -z 180 deg about x")
      ->check(CLI::IsMember({"x", "y", "z", "-x", "-y", "-z"}))
      ->type_name("AXIS")
      ->capture_default_str();
  cmd->add_option("--mesh-transform", args->mesh_transform,
                  "body_T_model after --up: p_body = p + scale * R(q) p_model; position [m], "
                  "quaternion x,y,z,w, "
                  "scale (times --scale)")
      ->type_name("px,py,pz,qx,qy,qz,qw,scale")
      ->check(numberListValidator(8, "px,py,pz,qx,qy,qz,qw,scale") &
              CLI::Validator(
                  [](std::string& v) -> std::string {
                    const auto m = parseNumberList(v, 8);
                    return m && (*m)[7] > 0 ? std::string()
                                            : "the scale (8th number) must be positive";
                  },
                  ""));
  cmd->add_option(
         "--size", args->size,
         std::string("image size in pixels (required; --sphere: default ") + kSphereSize + ")")
      ->type_name("WxH")
      ->check(imageSizeValidator());
  CLI::Option_group* intr =
      cmd->add_option_group("intrinsics",
                            "pinhole intrinsics (exactly one; --sphere: default --fov 31, the "
                            "sphere in the right-hand square)");
  intr->add_option("--intrinsics", args->intrinsics, "pinhole fx,fy,cx,cy [px] (OpenCV)")
      ->type_name("fx,fy,cx,cy")
      ->check(numberListValidator(4, "fx,fy,cx,cy"));
  intr->add_option("--fov", args->fov_deg,
                   "vertical field of view [deg] (fx = fy, principal point at the centre)")
      ->check(CLI::Range(1e-6, 179.999))
      ->type_name("DEG");
  intr->require_option(0, 1);
  CLI::Option_group* pose = cmd->add_option_group(
      "camera",
      "camera pose (exactly one; --sphere: default --look-at 3.1,-2.55,1.95,0,0,0,0,0,1)");
  pose->add_option("--camera", args->camera,
                   "world_T_camera: position [m], quaternion x,y,z,w; OpenCV axes (x right, y "
                   "down, z forward); "
                   "or 'auto': a view of the whole trajectory and body from 30 deg above (world z "
                   "up; default --fov 45)")
      ->type_name("px,py,pz,qx,qy,qz,qw|auto")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            return v == "auto" || parseNumberList(v, 7)
                       ? std::string()
                       : "expected px,py,pz,qx,qy,qz,qw (7 numbers) or 'auto', got '" + v + "'";
          },
          ""));
  pose->add_option("--look-at", args->look_at,
                   "camera at EYE [m] looking at TARGET [m], UP pointing up in the image")
      ->type_name("ex,ey,ez,tx,ty,tz,ux,uy,uz")
      ->check(numberListValidator(9, "ex,ey,ez,tx,ty,tz,ux,uy,uz"));
  pose->require_option(0, 1);

  cmd->add_option("--fps", args->fps, "frames per second [Hz]: t_k = start + k / fps")
      ->check(CLI::Range(1e-6, 1e6))
      ->type_name("HZ")
      ->capture_default_str();
  cmd->add_option("--start", args->start,
                  "time of frame 0 [s] on the trajectory's clock (EuRoC ns timestamps count as t / "
                  "1e9 s), or +S: "
                  "S seconds after the first pose (default: first pose)")
      ->type_name("SECONDS")
      ->check(secondsValidator(SecondsRange::kAny));
  cmd->add_option("--end", args->end,
                  "last time shown [s] on the trajectory's clock, or +S: S seconds after the first "
                  "pose (default: last pose)")
      ->type_name("SECONDS")
      ->check(secondsValidator(SecondsRange::kAny));
  CLI::Option* frames =
      cmd->add_option("--frames", args->frames,
                      "render only frames FIRST..LAST (inclusive; same numbering)")
          ->type_name("FIRST:LAST")
          ->check(frameRangeValidator());
  cmd->add_option("--spp", args->spp,
                  "samples per pixel (1: one ray through the pixel centre; --sphere: default 16)")
      ->check(CLI::Range(1, render::kMaxSpp))
      ->type_name("N")
      ->capture_default_str();
  CLI::Option* blur = cmd->add_option("--motion-blur", args->shutter,
                                      "shutter open time as a fraction of the frame interval 1/fps "
                                      "(no unit), centred on t_k")
                          ->check(CLI::Range(0.0, 100.0))
                          ->type_name("SHUTTER");
  cmd->add_option("--motion-keys", args->motion_keys,
                  "poses sampled inside the shutter (0: automatic, else 2.." +
                      std::to_string(render::kMaxMotionKeys) + ")")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            std::int64_t n = 0;
            const bool ok = fusion::text::parseInt64(v, n) == fusion::text::NumberStatus::kOk &&
                            (n == 0 || (n >= 2 && n <= render::kMaxMotionKeys));
            return ok ? std::string()
                      : "expected 0 (automatic) or 2.." + std::to_string(render::kMaxMotionKeys) +
                            ", got '" + v + "'";
          },
          ""))
      ->type_name("N");
  cmd->add_flag("--draw-trajectory", args->draw_trajectory,
                "draw the path of the body origin (travelled part highlighted)");
  CLI::Option* path_radius =
      addNumberOption(*cmd, "--path-radius", &args->path_radius,
                      "tube radius of the drawn path [m] (default: 2 % of the body size)",
                      NumberRule::kNonNegative)
          ->type_name("M");
  cmd->add_option("--path-width", args->path_width,
                  "width of the drawn path [px] at the distance of the trajectory's centre (of the "
                  "body with --follow); "
                  "instead of --path-radius")
      ->check(CLI::Range(0.0, 1000.0))
      ->excludes(path_radius)
      ->type_name("PX");
  cmd->add_option("--follow", args->follow,
                  "chase camera: every frame the camera is this far [m] behind the body origin "
                  "along its viewing axis "
                  "(orientation from --camera / --look-at, else the --camera auto view)")
      ->check(CLI::Range(1e-9, 1e12))
      ->type_name("M");
  cmd->add_flag(
      "--ground", args->ground,
      "a grid plane (world z up) under the trajectory and body, receiving the key light's shadows "
      "(turns --shadows on)");
  CLI::Option* ghosts = cmd->add_option("--ghosts", args->ghosts, "earlier poses drawn faded")
                            ->check(CLI::Range(0, render::kMaxGhosts))
                            ->type_name("N");
  addNumberOption(*cmd, "--ghost-spacing", &args->ghost_spacing,
                  "time between ghosts [s] (default: 4 frame intervals)", NumberRule::kNonNegative)
      ->type_name("SECONDS");
  cmd->add_option(
         "--strobe", args->strobe,
         "one image (-o FILE) of the body drawn at N poses, the midpoints of N equal parts of "
         "[start, end], coloured from blue (first) to amber (last); with --draw-trajectory the "
         "whole path, "
         "its keyframes marked")
      ->check(CLI::Range(1, render::kMaxStrobes))
      ->type_name("N")
      ->excludes(blur)
      ->excludes(ghosts)
      ->excludes(frames);
  cmd->add_flag("--shadows", args->shadows, "hard shadows of the key light");
  cmd->add_option("--ao", args->ao, "ambient-occlusion rays per sample")
      ->check(CLI::Range(0, render::kMaxAoSamples))
      ->type_name("N");
  cmd->add_option("--background", args->background,
                  "colour behind the body (sRGB 0..1) or 'transparent'; alpha stays coverage "
                  "(--sphere: default 1,1,1)")
      ->type_name("R,G,B")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            return v == "transparent" || parseColor(v) ? std::string()
                                                       : "expected R,G,B in 0..1 or 'transparent'";
          },
          ""))
      ->capture_default_str();
  cmd->add_option("--color", args->color,
                  "body colour (sRGB 0..1) when the model has no vertex colours")
      ->type_name("R,G,B")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            return parseColor(v) ? std::string() : "expected R,G,B in 0..1";
          },
          ""));
  cmd->add_option("--threads", args->threads,
                  "render threads (0: all cores); never changes a pixel")
      ->check(CLI::Range(0, 1024))
      ->type_name("N");
  const std::vector<std::string> methods = interpolationMethodNames();
  cmd->add_option(
         "--method", args->methods,
         "interpolation between poses: nlerp, slerp, sclerp, dlb, squad, bezier or bspline "
         "(as `dqpose interp`, see dq/pose_interpolator.h); --sphere: a comma-separated list to "
         "compare")
      ->check(CLI::IsMember(methods))
      ->delimiter(',')
      ->type_name("METHOD")
      ->capture_default_str();
  addBsplineOptions(*cmd, &args->order, &args->coupling);

  CLI::Option* sphere = cmd->add_flag("--sphere", args->sphere,
                                      "one image (-o FILE) of the rotation curves on the unit "
                                      "sphere: the trace R(t) e of each chosen body axis e of "
                                      "every trajectory and method, keyframes as dark points, "
                                      "white dots at equal time steps (speed shows as their "
                                      "spacing), an arrowhead at the end, a colour legend");
  cmd->add_option("--axes", args->axes,
                  "--sphere: body axes traced, a comma-separated subset of x,y,z")
      ->check(CLI::IsMember({"x", "y", "z"}))
      ->delimiter(',')
      ->type_name("LIST")
      ->needs(sphere)
      ->capture_default_str();
  addNumberOption(*cmd, "--tick-interval", &args->tick_interval,
                  "--sphere: seconds between the equal-time dots (0: none; default: a round step "
                  "giving <= 40 dots)",
                  NumberRule::kNonNegative)
      ->type_name("S")
      ->needs(sphere);
  cmd->add_option(
         "--sphere-style", args->sphere_style,
         "--sphere: translucent (far side seen through the sphere) or wireframe (far side dimmed)")
      ->check(CLI::IsMember({"translucent", "wireframe"}))
      ->type_name("STYLE")
      ->needs(sphere)
      ->capture_default_str();
  cmd->add_option("--label", args->labels,
                  "--sphere: legend text per curve, in order (trajectory first, then method); "
                  "default: the method, the file name, or both")
      ->type_name("TEXT")
      ->needs(sphere);
  cmd->add_flag("--no-legend", args->no_legend, "--sphere: no colour legend")->needs(sphere);
  cmd->add_flag(
         "--zoom", args->zoom,
         "--sphere: aim the camera at the traces and come close enough for them to fill the image "
         "(finer grid); replaces --camera / --look-at")
      ->needs(sphere);

  cmd->add_option("-o,--output", args->output,
                  "printf-style file pattern, e.g. out/frame_%05d.png (.png or .exr); NAME.mp4: "
                  "one H.264 video through "
                  "ffmpeg (opaque, over --background or black); --sphere, --strobe: one file")
      ->required()
      ->type_name("PATTERN")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            try {
              const render::FramePattern pattern(v);
              if (!render::isVideoPath(v)) render::imageFormatFromPath(pattern.path(0));
            } catch (const render::InputError& e) {
              return e.what();
            }
            return {};
          },
          ""));
  cmd->add_option("--max-frames", args->max_frames,
                  "refuse a timeline of more frames than this (a guard against a mistyped --fps or "
                  "--end; also "
                  "for --count-frames)")
      ->check(CLI::Range(std::int64_t{1}, render::kMaxFrames))
      ->type_name("N")
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or warnings on stderr");
  cmd->add_flag("--count-frames", args->count_frames,
                "print the number of frames of the timeline (without --frames) and exit, after "
                "reading the trajectory and the model; "
                "renders and writes nothing");
  cmd->callback([cmd, args] { runRender(*cmd, *args); });
}

}  // namespace dqpose::tools
