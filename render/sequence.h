// A whole `dqpose render` run: load the body, render the frame range, write the files (frames
// are encoded on a writer thread while the next one renders). Every input is checked before the
// first file is written.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "render/image_output.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/timeline.h"

namespace dqpose::render {

struct BodySource {
  enum class Kind { kMesh, kPoints };
  Kind kind = Kind::kMesh;
  std::string path;
  float point_radius = 0.0f;  ///< points only; 0: defaultPointRadius of the (scaled) cloud
  double scale = 1.0;         ///< uniform scale of the model about the body origin (> 0)
  std::string up = "z";  ///< the model's up axis (x, y, z, -x, -y, -z): turned onto the body's +z
  /// body_T_model after the up-axis turn: p_body = offset + scale * rotation * upRotation(up) *
  /// p_file.
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

/// The rotation taking a model's `up` axis ("x", "y", "z", "-x", "-y", "-z"; "+y" too) onto +z:
/// y turns +90 deg about x (y -> z, z -> -y), -y -90 deg about x, x -90 deg about y (x -> z),
/// -x +90 deg about y, -z 180 deg about x. InputError for anything else.
Eigen::Quaterniond upRotation(const std::string& up);

/// Loads the mesh or point cloud a source names, placed by up, rotation, scale and offset
/// (InputError on bad files, radius, scale or transform).
BodyModel loadBody(const BodySource& source);

/// Largest number of frames a timeline may have, and the default limit (SequenceOptions::
/// max_frames, `--max-frames`): a mistyped --fps or --end should not write a million files.
inline constexpr std::int64_t kMaxFrames = 10'000'000;
inline constexpr std::int64_t kDefaultMaxFrames = 100'000;

/// The timeline's frame count; InputError when it has none (end before start) or more than
/// `max_frames` (1..kMaxFrames).
std::int64_t checkedFrameCount(const Timeline& timeline, std::int64_t max_frames);

struct SequenceOptions {
  BodySource body;
  RenderSettings settings;
  Timeline timeline;
  std::int64_t first_frame = 0;
  std::int64_t last_frame =
      -1;  ///< inclusive; -1: the timeline's last frame (larger values are clamped)
  std::string output_pattern;  ///< printf-style, see FramePattern
  OutputOptions output;
  bool progress = false;  ///< "frame k (i of n), M:SS elapsed, ETA M:SS" on stderr
  int writer_threads =
      1;  ///< PNG/EXR encoding threads while rendering (the caller helps at the end)
  std::int64_t max_frames =
      kDefaultMaxFrames;  ///< refuse timelines with more frames (1..kMaxFrames)
};

struct SequenceReport {
  std::int64_t frame_count = 0;  ///< frames in the whole timeline
  std::int64_t first_frame = 0;
  std::int64_t last_frame = -1;
  std::int64_t frames_written = 0;
  std::int64_t empty_frames = 0;  ///< frames where no pixel is covered
  double render_seconds = 0;      ///< time inside Renderer::renderFrame
  double total_seconds = 0;       ///< whole call, loading and writing included
};

/// Creates the folder that `path` lies in, if any (RenderError when it cannot).
void createOutputFolder(const std::string& path);

/// Seconds as "M:SS", or "H:MM:SS" from an hour on (rounded; negative counts as 0).
std::string clockText(double seconds);

/// Checks now that `path` (or the nearest existing folder above it) takes a new file, leaving
/// no trace (fusion::probeOutputMakingFolders); RenderError "PATH: ..." when it does not.
void probeOutputPath(const std::string& path);

/// One still image (a sphere view, a strobe): createOutputFolder, then writeImage.
void writeStill(const std::string& path, const Image& image, const OutputOptions& output);

/// Renders frames first..last of the timeline to output_pattern. Throws InputError on bad
/// input (files, settings, an empty or out-of-range frame range, a pattern without a frame
/// number for several frames) before writing anything, RenderError on failures while writing.
SequenceReport renderSequence(const SequenceOptions& options, const PoseSampler& sampler);

}  // namespace dqpose::render
