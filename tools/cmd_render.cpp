// dqpose render --trajectory FILE (--mesh FILE | --points FILE [--point-radius R]) --size WxH
//               (--intrinsics fx,fy,cx,cy | --fov DEG) (--camera px,py,pz,qx,qy,qz,qw |
//               --look-at EYE,TARGET,UP) [--fps F] [--start T] [--end T] [--frames FIRST:LAST]
//               [--spp N] [--motion-blur SHUTTER] [--draw-trajectory] [--ghosts N] [--shadows]
//               [--ao N] [--background R,G,B|transparent] [--scale S] [--method M [--order K]
//               [--coupling split|dq]] [--quiet] -o PATTERN
//
// Frame k shows the body at t_k = start + k / fps for every t_k <= end (DESIGN.md), placed by
// world_T_body(t_k) interpolated from the trajectory with --method (the dispatcher of
// dq/pose_interpolator.h, as `dqpose interp`; --order / --coupling for bspline, as there).
// Everything else lives in render/ (render::renderSequence); this file parses and delegates.
#include <malloc.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "dq/quaternion.h"
#include "fusion/interp.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"
#include "render/camera.h"
#include "render/color.h"
#include "render/errors.h"
#include "render/image_output.h"
#include "render/motion_blur.h"
#include "render/sequence.h"
#include "tools/commands.h"

namespace dqpose::tools {
namespace {

struct RenderArgs {
  std::string trajectory, mesh, points, size, intrinsics, camera, look_at, start, end, frames, output;
  std::string background = "transparent";
  std::string color;
  std::string method = "slerp";
  int order = 4;
  std::string coupling = "split";
  std::string format = "auto";
  double point_radius = 0.0;
  double scale = 1.0;
  double fov_deg = 0.0;
  double fps = 30.0;
  int spp = 1;
  double shutter = 0.0;
  int motion_keys = 0;
  bool draw_trajectory = false;
  double path_radius = 0.0;
  int ghosts = 0;
  double ghost_spacing = 0.0;
  bool shadows = false;
  int ao = 0;
  int threads = 0;
  bool quiet = false;
};

/// Splits "a,b,c" into exactly `count` finite numbers; nullopt if it is not that.
std::optional<std::vector<double>> numberList(const std::string& text, std::size_t count) {
  std::vector<double> out;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = text.find(',', begin);
    const std::string_view field =
        fusion::text::trim(std::string_view(text).substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    double v = 0.0;
    if (fusion::text::parseDouble(field, v) != fusion::text::NumberStatus::kOk) return std::nullopt;
    out.push_back(v);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  if (out.size() != count) return std::nullopt;
  return out;
}

CLI::Validator numbersValidator(std::size_t count, const std::string& shape) {
  return CLI::Validator(
      [count, shape](std::string& value) -> std::string {
        if (!numberList(value, count)) return "expected " + shape + " (" + std::to_string(count) + " numbers), got '" + value + "'";
        return {};
      },
      shape);
}

bool parseSize(const std::string& text, int& w, int& h) {
  const std::size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return false;
  std::int64_t a = 0, b = 0;
  if (fusion::text::parseInt64(text.substr(0, x), a) != fusion::text::NumberStatus::kOk ||
      fusion::text::parseInt64(text.substr(x + 1), b) != fusion::text::NumberStatus::kOk) {
    return false;
  }
  if (a < 1 || b < 1 || a > 16384 || b > 16384) return false;
  w = static_cast<int>(a);
  h = static_cast<int>(b);
  return true;
}

/// "FIRST:LAST", "FIRST:" or "K" (inclusive frame numbers).
bool parseFrames(const std::string& text, std::int64_t& first, std::int64_t& last) {
  const std::size_t colon = text.find(':');
  auto parse = [](const std::string& s, std::int64_t& v) {
    return fusion::text::parseInt64(s, v) == fusion::text::NumberStatus::kOk && v >= 0;
  };
  if (colon == std::string::npos) {
    if (!parse(text, first)) return false;
    last = first;
    return true;
  }
  if (!parse(text.substr(0, colon), first)) return false;
  const std::string rest = text.substr(colon + 1);
  if (rest.empty()) {
    last = -1;
    return true;
  }
  return parse(rest, last) && last >= first;
}

std::optional<Eigen::Vector3f> parseColor(const std::string& text) {
  const auto v = numberList(text, 3);
  if (!v) return std::nullopt;
  for (double c : *v) {
    if (c < 0.0 || c > 1.0) return std::nullopt;
  }
  return Eigen::Vector3f(static_cast<float>((*v)[0]), static_cast<float>((*v)[1]), static_cast<float>((*v)[2]));
}

CLI::Validator secondsValidator() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::int64_t t_ns = 0;
        if (fusion::text::parseSecondsToNs(value, t_ns) != fusion::text::NumberStatus::kOk) {
          return "'" + value + "' is not a time in seconds";
        }
        return {};
      },
      "T");
}

/// world_T_body(t_s) of the trajectory, interpolated by the project's dispatcher
/// (dq::PoseInterpolator through fusion::makeInterpolator: the same curve as `dqpose interp`
/// with the same options); t_s in seconds since the log's first timestamp. Outside the log's
/// span (--start / --end or a motion-blur shutter reaching past it) the end poses are shown.
render::PoseSampler trajectorySampler(const fusion::PoseLog& log, const dq::PoseInterpolatorOptions& options) {
  auto curve = std::make_shared<const dq::PoseInterpolator<double>>(fusion::makeInterpolator(log, options));
  return [curve](double t_s) {
    const dq::InterpolatedPose<double> p = curve->evaluate(t_s);
    render::Pose pose;
    pose.rotation = p.rotation;
    pose.position = p.position;
    return pose;
  };
}

void runRender(const CLI::App& cmd, const RenderArgs& args) {
  const dq::PoseInterpolatorOptions curve = curveOptions(cmd, args.method, args.order, args.coupling);
  fusion::PoseReadOptions read_options;
  read_options.format = fusion::parsePoseFormat(args.format).value_or(fusion::PoseFormat::kAuto);
  const fusion::PoseLog log = fusion::readPoseLog(args.trajectory, read_options);
  printWarnings(log.warnings, args.quiet);

  render::SequenceOptions options;
  options.body.kind = args.points.empty() ? render::BodySource::Kind::kMesh : render::BodySource::Kind::kPoints;
  options.body.path = args.points.empty() ? args.mesh : args.points;
  options.body.point_radius = static_cast<float>(args.point_radius);
  options.body.scale = args.scale;

  render::RenderSettings& s = options.settings;
  parseSize(args.size, s.camera.width, s.camera.height);  // checked by the validator
  if (!args.intrinsics.empty()) {
    const std::vector<double> k = *numberList(args.intrinsics, 4);
    s.camera.fx = k[0];
    s.camera.fy = k[1];
    s.camera.cx = k[2];
    s.camera.cy = k[3];
  } else {
    render::setVerticalFieldOfView(s.camera, args.fov_deg);
  }
  if (!args.camera.empty()) {
    const std::vector<double> c = *numberList(args.camera, 7);
    s.camera.world_p_camera = Eigen::Vector3d(c[0], c[1], c[2]);
    s.camera.world_R_camera = dq::quatFromXyzw(c[3], c[4], c[5], c[6]);
  } else {
    const std::vector<double> v = *numberList(args.look_at, 9);
    const Eigen::Vector3d eye(v[0], v[1], v[2]);
    s.camera.world_p_camera = eye;
    s.camera.world_R_camera = render::lookAtRotation(eye, Eigen::Vector3d(v[3], v[4], v[5]), Eigen::Vector3d(v[6], v[7], v[8]));
  }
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
    for (int i = 0; i < 3; ++i) s.shading.body_color[i] = static_cast<float>(render::srgbToLinear(c[i]));
  }
  for (std::int64_t t_ns : log.t_ns) s.path_knot_times_s.push_back(fusion::secondsSince(t_ns, log.t_ns.front()));

  // --start / --end are in the log's own time unit (seconds in TUM), parsed exactly.
  const std::int64_t origin_ns = log.t_ns.front();
  std::int64_t start_ns = origin_ns;
  std::int64_t end_ns = log.t_ns.back();
  if (!args.start.empty()) fusion::text::parseSecondsToNs(args.start, start_ns);
  if (!args.end.empty()) fusion::text::parseSecondsToNs(args.end, end_ns);
  options.timeline.start_s = fusion::secondsSince(start_ns, origin_ns);
  options.timeline.end_s = fusion::secondsSince(end_ns, origin_ns);
  options.timeline.fps = args.fps;
  if (end_ns < start_ns) throw render::InputError("--end " + args.end + " is before --start " + args.start);

  if (!args.frames.empty()) parseFrames(args.frames, options.first_frame, options.last_frame);
  options.output_pattern = args.output;
  if (args.background != "transparent") options.output.background_srgb = parseColor(args.background);
  options.progress = !args.quiet && ::isatty(STDERR_FILENO) == 1;

  const render::PoseSampler sampler = trajectorySampler(log, curve);
  // Keep freed memory in this process: every PNG file allocates and frees ~0.3 MB of zlib and
  // libpng state, which glibc would otherwise return to the kernel (heap trimming) and fault in
  // again, zero-filled, for the next file (~5 % of a 640x480 sequence's CPU time).
  ::mallopt(M_TRIM_THRESHOLD, 512 << 20);
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  const render::SequenceReport report = render::renderSequence(options, sampler);
  if (!args.quiet && report.frames_written > 0 && report.empty_frames == report.frames_written) {
    std::fprintf(stderr, "dqpose: warning: nothing is visible in any frame (is the body in front of the camera?)\n");
  }
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "render", "render a mesh or point cloud moving along a trajectory to an image sequence (Embree, PNG or EXR)");
  auto args = std::make_shared<RenderArgs>();

  cmd->add_option("--trajectory", args->trajectory, "pose log of world_T_body (TUM, EuRoC CSV)")
      ->required()
      ->type_name("FILE");
  cmd->add_option("--trajectory-format", args->format, "format of --trajectory: auto, tum, euroc")
      ->check(CLI::IsMember({"auto", "tum", "euroc"}))
      ->capture_default_str();
  CLI::Option_group* body = cmd->add_option_group("body", "what moves (exactly one)");
  body->add_option("--mesh", args->mesh, "triangle mesh (OBJ, PLY, STL, glTF2, FBX, Collada ... via assimp)")
      ->type_name("FILE");
  CLI::Option* points =
      body->add_option("--points", args->points, "point cloud: PLY with vertices only, XYZ text, or any model's vertices")
          ->type_name("FILE");
  body->require_option(1);
  cmd->add_option("--point-radius", args->point_radius, "sphere radius of each point (default: half the point spacing)")
      ->check(CLI::PositiveNumber)
      ->needs(points)
      ->type_name("R");

  cmd->add_option("--scale", args->scale, "uniform scale of the model about the body origin (e.g. 0.001 for mm)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--size", args->size, "image size in pixels")
      ->required()
      ->type_name("WxH")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            int w = 0, h = 0;
            return parseSize(v, w, h) ? std::string() : "expected WxH with 1..16384 per side, got '" + v + "'";
          },
          "WxH"));
  CLI::Option_group* intr = cmd->add_option_group("intrinsics", "pinhole intrinsics (exactly one)");
  intr->add_option("--intrinsics", args->intrinsics, "pinhole fx,fy,cx,cy in pixels (OpenCV)")
      ->check(numbersValidator(4, "fx,fy,cx,cy"));
  intr->add_option("--fov", args->fov_deg, "vertical field of view [deg] (fx = fy, principal point at the centre)")
      ->check(CLI::Range(1e-6, 179.999))
      ->type_name("DEG");
  intr->require_option(1);
  CLI::Option_group* pose = cmd->add_option_group("camera", "camera pose (exactly one)");
  pose->add_option("--camera", args->camera, "world_T_camera, OpenCV axes (x right, y down, z forward)")
      ->check(numbersValidator(7, "px,py,pz,qx,qy,qz,qw"));
  pose->add_option("--look-at", args->look_at, "camera at EYE looking at TARGET, UP pointing up in the image")
      ->check(numbersValidator(9, "ex,ey,ez,tx,ty,tz,ux,uy,uz"));
  pose->require_option(1);

  cmd->add_option("--fps", args->fps, "frames per second: t_k = start + k / fps")
      ->check(CLI::Range(1e-6, 1e6))
      ->capture_default_str();
  cmd->add_option("--start", args->start, "time of frame 0, in the log's time unit (default: first pose)")
      ->check(secondsValidator());
  cmd->add_option("--end", args->end, "last time shown, in the log's time unit (default: last pose)")
      ->check(secondsValidator());
  cmd->add_option("--frames", args->frames, "render only frames FIRST..LAST (inclusive; same numbering)")
      ->type_name("FIRST:LAST")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            std::int64_t a = 0, b = 0;
            return parseFrames(v, a, b) ? std::string() : "expected FIRST:LAST, FIRST: or K (frame numbers >= 0), got '" + v + "'";
          },
          "FIRST:LAST"));
  cmd->add_option("--spp", args->spp, "samples per pixel (1: one ray through the pixel centre)")
      ->check(CLI::Range(1, render::kMaxSpp))
      ->capture_default_str();
  cmd->add_option("--motion-blur", args->shutter, "shutter open time as a fraction of the frame interval, centred on t_k")
      ->check(CLI::Range(0.0, 100.0))
      ->type_name("SHUTTER");
  cmd->add_option("--motion-keys", args->motion_keys, "poses sampled inside the shutter (0: automatic, 3..129)")
      ->check(CLI::Range(0, render::kMaxMotionKeys));
  cmd->add_flag("--draw-trajectory", args->draw_trajectory, "draw the path of the body origin (travelled part highlighted)");
  cmd->add_option("--path-radius", args->path_radius, "tube radius of the drawn path (default: 2 % of the body size)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--ghosts", args->ghosts, "earlier poses drawn faded")->check(CLI::Range(0, render::kMaxGhosts));
  cmd->add_option("--ghost-spacing", args->ghost_spacing, "seconds between ghosts (default: 4 frame intervals)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--shadows", args->shadows, "hard shadows of the key light");
  cmd->add_option("--ao", args->ao, "ambient-occlusion rays per sample")->check(CLI::Range(0, render::kMaxAoSamples));
  cmd->add_option("--background", args->background, "colour behind the body (sRGB 0..1) or 'transparent'; alpha stays coverage")
      ->type_name("R,G,B")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            return v == "transparent" || parseColor(v) ? std::string() : "expected R,G,B in 0..1 or 'transparent'";
          },
          "R,G,B"))
      ->capture_default_str();
  cmd->add_option("--color", args->color, "body colour (sRGB 0..1) when the model has no vertex colours")
      ->type_name("R,G,B")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string { return parseColor(v) ? std::string() : "expected R,G,B in 0..1"; }, "R,G,B"));
  cmd->add_option("--threads", args->threads, "render threads (0: all cores); never changes a pixel")
      ->check(CLI::Range(0, 1024));
  const std::vector<std::string> methods = interpolationMethodNames();
  cmd->add_option("--method", args->method,
                  "interpolation between poses: nlerp, slerp, sclerp, dlb, squad, bezier or bspline "
                  "(as `dqpose interp`, see dq/pose_interpolator.h)")
      ->check(CLI::IsMember(methods))
      ->type_name("METHOD")
      ->capture_default_str();
  addBsplineOptions(*cmd, &args->order, &args->coupling);
  cmd->add_option("-o,--output", args->output, "printf-style file pattern, e.g. out/frame_%05d.png (.png or .exr)")
      ->required()
      ->type_name("PATTERN")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            try {
              const render::FramePattern pattern(v);
              render::imageFormatFromPath(pattern.path(0));
            } catch (const render::InputError& e) {
              return e.what();
            }
            return {};
          },
          "PATTERN"));
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or warnings on stderr");
  cmd->callback([cmd, args] { runRender(*cmd, *args); });
}

}  // namespace dqpose::tools
