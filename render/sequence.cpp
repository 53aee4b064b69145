#include "render/sequence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include "fusion/io/output_file.h"
#include "fusion/io/text_scan.h"
#include "render/errors.h"
#include "render/video_output.h"

namespace dqpose::render {

Eigen::Quaterniond upRotation(const std::string& up) {
  constexpr double kHalfPi = 1.57079632679489661923;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY();
  if (up == "z" || up == "+z") return Eigen::Quaterniond::Identity();
  if (up == "-z") return Eigen::Quaterniond(Eigen::AngleAxisd(2 * kHalfPi, x));
  if (up == "y" || up == "+y") return Eigen::Quaterniond(Eigen::AngleAxisd(kHalfPi, x));
  if (up == "-y") return Eigen::Quaterniond(Eigen::AngleAxisd(-kHalfPi, x));
  if (up == "x" || up == "+x") return Eigen::Quaterniond(Eigen::AngleAxisd(-kHalfPi, y));
  if (up == "-x") return Eigen::Quaterniond(Eigen::AngleAxisd(kHalfPi, y));
  throw InputError("up axis must be x, y, z, -x, -y or -z, got '" + up + "'");
}

namespace {

/// p -> offset + scale * rotation * p on every position, rotation on every normal.
void placeModel(std::vector<Eigen::Vector3f>& positions, std::vector<Eigen::Vector3f>* normals,
                const Eigen::Quaterniond& rotation, double scale, const Eigen::Vector3d& offset) {
  const Eigen::Vector3f t = offset.cast<float>();
  if (rotation.coeffs() == Eigen::Quaterniond::Identity().coeffs()) {
    const auto s = static_cast<float>(scale);
    if (s != 1.0f) {
      for (auto& p : positions) p *= s;
    }
    if (!offset.isZero(0)) {
      for (auto& p : positions) p += t;
    }
    return;
  }
  const Eigen::Matrix3f linear = (scale * rotation.toRotationMatrix()).cast<float>();
  for (auto& p : positions) p = linear * p + t;
  if (normals) {
    const Eigen::Matrix3f r = rotation.toRotationMatrix().cast<float>();
    for (auto& n : *normals) n = r * n;  // a uniform scale leaves normals as they are
  }
}

}  // namespace

BodyModel loadBody(const BodySource& source) {
  if (!(std::isfinite(source.scale) && source.scale > 0))
    throw InputError("scale must be positive and finite");
  const double norm = source.rotation.norm();
  if (!(std::isfinite(norm) && norm > 0.9 && norm < 1.1)) {
    throw InputError("mesh transform: quaternion norm " + fusion::text::messageNumber(norm) +
                     " is not close to 1");
  }
  if (!source.offset.allFinite() || source.offset.cwiseAbs().maxCoeff() > kMaxCoordinate) {
    throw InputError("mesh transform: offset must be finite and within 1e12 m");
  }
  const Eigen::Quaterniond rotation = source.rotation.normalized() * upRotation(source.up);
  if (source.kind == BodySource::Kind::kMesh) {
    TriangleMesh mesh = loadMesh(source.path);
    placeModel(mesh.positions, &mesh.normals, rotation, source.scale, source.offset);
    return mesh;
  }
  if (!std::isfinite(source.point_radius) || source.point_radius < 0) {
    throw InputError("point radius must be positive and finite");
  }
  PointBody body;
  body.cloud = loadPointCloud(source.path);
  placeModel(body.cloud.positions, nullptr, rotation, source.scale, source.offset);
  body.radius = source.point_radius > 0 ? source.point_radius : defaultPointRadius(body.cloud);
  return body;
}

void createOutputFolder(const std::string& path) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (folder.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw RenderError(folder.string() + ": cannot create the output folder: " + ec.message());
}

std::string clockText(double seconds) {
  const auto s = static_cast<long long>(std::max(0.0, seconds) + 0.5);
  char text[32];
  if (s >= 3600) {
    std::snprintf(text, sizeof(text), "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  } else {
    std::snprintf(text, sizeof(text), "%lld:%02lld", s / 60, s % 60);
  }
  return text;
}

namespace {

/// "frame k (done of total), M:SS elapsed, ETA M:SS" over the previous progress line.
void printProgress(std::int64_t k, std::int64_t done, std::int64_t total,
                   std::chrono::steady_clock::time_point started) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::fprintf(
      stderr, "\rdqpose render: frame %lld (%lld of %lld), %s elapsed, ETA %s   ",
      static_cast<long long>(k), static_cast<long long>(done), static_cast<long long>(total),
      clockText(elapsed).c_str(),
      clockText(elapsed / static_cast<double>(done) * static_cast<double>(total - done)).c_str());
  std::fflush(stderr);
}

}  // namespace

void probeOutputPath(const std::string& path) {
  try {
    fusion::probeOutputMakingFolders(path);
  } catch (const fusion::OutputError& e) {
    throw RenderError(e.what());
  }
}

std::int64_t checkedFrameCount(const Timeline& timeline, std::int64_t max_frames) {
  if (!(std::isfinite(timeline.fps) && timeline.fps > 0)) throw InputError("fps must be positive");
  if (!std::isfinite(timeline.start_s) || !std::isfinite(timeline.end_s))
    throw InputError("start and end must be finite");
  if (max_frames < 1 || max_frames > kMaxFrames) {
    throw InputError("the frame limit must be 1.." + std::to_string(kMaxFrames));
  }
  const std::int64_t count = timeline.frameCount();
  if (count <= 0) throw InputError("no frames to render: the end time is before the start time");
  if (count > max_frames) {
    const std::string n =
        count >= kMaxFrames ? "more than " + std::to_string(kMaxFrames) : std::to_string(count);
    throw InputError("the timeline has " + n + " frames, more than the limit of " +
                     std::to_string(max_frames) +
                     " (check --fps, --start and --end, or raise --max-frames)");
  }
  return count;
}

void writeStill(const std::string& path, const Image& image, const OutputOptions& output) {
  imageFormatFromPath(path);
  createOutputFolder(path);
  writeImage(path, image, output);
}

namespace {

/// The frames of `report`'s range piped to ffmpeg (video_output.h) into one file.
SequenceReport renderVideo(const SequenceOptions& options, Renderer& renderer,
                           SequenceReport report, std::chrono::steady_clock::time_point started) {
  using Clock = std::chrono::steady_clock;
  const PinholeCamera& cam = options.settings.camera;
  VideoEncoder encoder(options.output_pattern, cam.width, cam.height, options.timeline.fps,
                       options.output);
  Image image;
  const std::int64_t total = report.last_frame - report.first_frame + 1;
  for (std::int64_t k = report.first_frame; k <= report.last_frame; ++k) {
    FrameStats stats;
    const auto t0 = Clock::now();
    renderer.renderFrame(k, image, &stats);
    report.render_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    if (stats.covered_pixels == 0) ++report.empty_frames;
    encoder.add(image);
    ++report.frames_written;
    if (options.progress) printProgress(k, k - report.first_frame + 1, total, started);
  }
  encoder.finish();
  if (options.progress) std::fprintf(stderr, "\n");
  report.total_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return report;
}

}  // namespace

SequenceReport renderSequence(const SequenceOptions& options, const PoseSampler& sampler) {
  using Clock = std::chrono::steady_clock;
  const auto started = Clock::now();
  SequenceReport report;

  const Timeline& timeline = options.timeline;
  report.frame_count = checkedFrameCount(timeline, options.max_frames);
  const std::int64_t last_index = report.frame_count - 1;
  if (options.first_frame < 0) throw InputError("--frames: frame numbers start at 0");
  if (options.first_frame > last_index) {
    throw InputError("--frames: first frame " + std::to_string(options.first_frame) +
                     " is after the last frame (" + std::to_string(last_index) + ")");
  }
  report.first_frame = options.first_frame;
  report.last_frame =
      options.last_frame < 0 ? last_index : std::min(options.last_frame, last_index);
  if (report.last_frame < report.first_frame) throw InputError("--frames: LAST is before FIRST");

  const FramePattern pattern(options.output_pattern);
  const bool video = isVideoPath(options.output_pattern);  // one file of every frame
  if (video && pattern.hasFrameNumber()) {
    throw InputError("output '" + options.output_pattern +
                     "': a video is one file, without a frame number");
  }
  if (video) requireFfmpeg();
  if (!video && !pattern.hasFrameNumber() && report.last_frame > report.first_frame) {
    throw InputError(
        "output pattern '" + options.output_pattern + "' has no frame number (%d) but " +
        std::to_string(report.last_frame - report.first_frame + 1) + " frames are rendered");
  }
  if (!video) imageFormatFromPath(pattern.path(report.first_frame));

  // An unwritable -o fails now, before any work (loading the body, rendering); the folder is
  // made only once the inputs are known to be good.
  probeOutputPath(pattern.path(report.first_frame));

  Renderer renderer(loadBody(options.body), sampler, timeline, options.settings);

  // Everything is checked: make the folder, then write.
  createOutputFolder(pattern.path(report.first_frame));
  if (video) return renderVideo(options, renderer, report, started);

  // Encoded frames wait for the writer in memory (up to 256 MiB, 2..64 frames): rendering goes
  // on while the writer is still loading OpenImageIO, or while zlib falls behind.
  const bool exr = imageFormatFromPath(pattern.path(report.first_frame)) == ImageFileFormat::kExr;
  const double frame_bytes =
      (exr ? 16.0 : 4.0) * options.settings.camera.width * options.settings.camera.height;
  const int queue_depth =
      static_cast<int>(std::clamp(256.0 * 1024 * 1024 / frame_bytes, 2.0, 64.0));
  // One encoding thread while frames render (more only fight the render threads for the cores:
  // measured no faster on 2 cores, docs/benchmarks.md); finish() lends this thread to the
  // backlog afterwards.
  FrameWriter writer(options.output, std::max(options.writer_threads, 1), queue_depth);
  // The writer thread loads the image writer (OpenImageIO and its ~260 libraries, ~0.3 s of one
  // core) as soon as it starts, while the first frames render: all threads exist by then
  // (glibc holds its loader lock during a dlopen, and creating a thread, TBB's lazy dlopen of
  // tbbmalloc or unwinding an exception would wait for it; rendering needs none).
  const std::int64_t total = report.last_frame - report.first_frame + 1;
  double render_seconds = 0;
  Image image;  // one float buffer: submit() encodes it before the next frame renders into it
  for (std::int64_t k = report.first_frame; k <= report.last_frame; ++k) {
    FrameStats stats;
    // While it loads, leave that core to it: both finish sooner than three threads on two cores.
    renderer.reserveCore(!imageWriterReady());
    const auto t0 = Clock::now();
    renderer.renderFrame(k, image, &stats);
    render_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    if (stats.covered_pixels == 0) ++report.empty_frames;
    writer.submit(pattern.path(k), image);
    ++report.frames_written;
    if (options.progress) printProgress(k, k - report.first_frame + 1, total, started);
  }
  writer.finish();
  if (options.progress) std::fprintf(stderr, "\n");
  report.render_seconds = render_seconds;
  report.total_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return report;
}

}  // namespace dqpose::render
