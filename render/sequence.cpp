#include "render/sequence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include "fusion/io/output_file.h"
#include "render/errors.h"

namespace render {

BodyModel loadBody(const BodySource& source) {
  if (!(std::isfinite(source.scale) && source.scale > 0)) throw InputError("scale must be positive and finite");
  const auto scale = static_cast<float>(source.scale);
  if (source.kind == BodySource::Kind::kMesh) {
    TriangleMesh mesh = loadMesh(source.path);
    if (scale != 1.0f) {
      for (auto& p : mesh.positions) p *= scale;  // normals are unchanged by a uniform scale
    }
    return mesh;
  }
  if (!std::isfinite(source.point_radius) || source.point_radius < 0) {
    throw InputError("point radius must be positive and finite");
  }
  PointBody body;
  body.cloud = loadPointCloud(source.path);
  if (scale != 1.0f) {
    for (auto& p : body.cloud.positions) p *= scale;
  }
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

void writeStill(const std::string& path, const Image& image, const OutputOptions& output) {
  imageFormatFromPath(path);
  createOutputFolder(path);
  writeImage(path, image, output);
}

SequenceReport renderSequence(const SequenceOptions& options, const PoseSampler& sampler) {
  using Clock = std::chrono::steady_clock;
  const auto started = Clock::now();
  SequenceReport report;

  const Timeline& timeline = options.timeline;
  if (!(std::isfinite(timeline.fps) && timeline.fps > 0)) throw InputError("fps must be positive");
  if (!std::isfinite(timeline.start_s) || !std::isfinite(timeline.end_s)) throw InputError("start and end must be finite");
  report.frame_count = timeline.frameCount();
  if (report.frame_count <= 0) throw InputError("no frames to render: the end time is before the start time");
  if (report.frame_count > kMaxFrames) {
    throw InputError("the timeline has more than " + std::to_string(kMaxFrames) + " frames (check --fps, --start, --end)");
  }
  const std::int64_t last_index = report.frame_count - 1;
  if (options.first_frame < 0) throw InputError("--frames: frame numbers start at 0");
  if (options.first_frame > last_index) {
    throw InputError("--frames: first frame " + std::to_string(options.first_frame) + " is after the last frame (" +
                     std::to_string(last_index) + ")");
  }
  report.first_frame = options.first_frame;
  report.last_frame = options.last_frame < 0 ? last_index : std::min(options.last_frame, last_index);
  if (report.last_frame < report.first_frame) throw InputError("--frames: LAST is before FIRST");

  const FramePattern pattern(options.output_pattern);
  if (!pattern.hasFrameNumber() && report.last_frame > report.first_frame) {
    throw InputError("output pattern '" + options.output_pattern + "' has no frame number (%d) but " +
                     std::to_string(report.last_frame - report.first_frame + 1) + " frames are rendered");
  }
  imageFormatFromPath(pattern.path(report.first_frame));

  // An unwritable -o fails now, before any work (loading the body, rendering); the folder is
  // made only once the inputs are known to be good.
  try {
    fusion::probeOutputMakingFolders(pattern.path(report.first_frame));
  } catch (const fusion::OutputError& e) {
    throw RenderError(e.what());
  }

  Renderer renderer(loadBody(options.body), sampler, timeline, options.settings);

  // Everything is checked: make the folder, then write.
  createOutputFolder(pattern.path(report.first_frame));

  // Encoded frames wait for the writer in memory (up to 256 MiB, 2..64 frames): at the start
  // the writer may still be loading OpenImageIO, and rendering should go on meanwhile.
  const bool exr = imageFormatFromPath(pattern.path(report.first_frame)) == ImageFileFormat::kExr;
  const double frame_bytes = (exr ? 16.0 : 4.0) * options.settings.camera.width * options.settings.camera.height;
  const int queue_depth = static_cast<int>(std::clamp(256.0 * 1024 * 1024 / frame_bytes, 2.0, 64.0));
  // One encoding thread while frames render (more would only fight the render threads for the
  // cores: measured slower on 2 cores); finish() lends this thread to the backlog afterwards.
  FrameWriter writer(options.output, std::max(options.writer_threads, 1), queue_depth);
  // The writer thread loads the image writer (OpenImageIO and its ~260 libraries, ~0.3 s of one
  // core) when the first frame reaches it, while the next frames render: all threads exist by
  // then (glibc holds its loader lock during a dlopen, and creating a thread, TBB's lazy
  // dlopen of tbbmalloc or unwinding an exception would wait for it; rendering needs none).
  const std::int64_t total = report.last_frame - report.first_frame + 1;
  double render_seconds = 0;
  Image image;  // one float buffer: submit() encodes it before the next frame renders into it
  for (std::int64_t k = report.first_frame; k <= report.last_frame; ++k) {
    FrameStats stats;
    // While it loads, leave that core to it: both finish sooner than three threads on two cores.
    renderer.reserveCore(k > report.first_frame && !imageWriterReady());
    const auto t0 = Clock::now();
    renderer.renderFrame(k, image, &stats);
    render_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    if (stats.covered_pixels == 0) ++report.empty_frames;
    writer.submit(pattern.path(k), image);
    ++report.frames_written;
    if (options.progress) {
      std::fprintf(stderr, "\rdqpose render: frame %lld (%lld of %lld)", static_cast<long long>(k),
                   static_cast<long long>(k - report.first_frame + 1), static_cast<long long>(total));
      std::fflush(stderr);
    }
  }
  writer.finish();
  if (options.progress) std::fprintf(stderr, "\n");
  report.render_seconds = render_seconds;
  report.total_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return report;
}

}  // namespace render
