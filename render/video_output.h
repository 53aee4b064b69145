// `-o NAME.mp4`: the frames of a sequence piped to ffmpeg (Debian's `ffmpeg`, found on PATH)
// as raw 8-bit RGBA, encoded as H.264 MP4. ffmpeg writes a private temporary file; only when
// it has exited cleanly are the bytes written to NAME through fusion::OutputFile (opened
// before the first frame), so no partial video ever appears under NAME.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fusion/io/output_file.h"
#include "render/image_output.h"
#include "render/renderer.h"

namespace dqpose::render {

/// True for a name ending in ".mp4" (any case).
bool isVideoPath(const std::string& path);

/// The ffmpeg binary on PATH; InputError ("-o NAME.mp4 needs ffmpeg ...") when there is none.
std::string requireFfmpeg();

class VideoEncoder {
 public:
  /// Opens `path` (fusion::OutputFile: RenderError now when unwritable) and starts ffmpeg for
  /// frames of width x height at `fps`. Without a background colour, frames are composited
  /// over black (a video has no alpha).
  VideoEncoder(const std::string& path, int width, int height, double fps, OutputOptions options);
  /// Without finish(): stops ffmpeg, removes its temporary file; nothing under `path`.
  ~VideoEncoder();
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  /// Sends one frame (the size given above). RenderError when ffmpeg has gone.
  void add(const Image& image);
  /// Ends the stream, waits for ffmpeg, checks its exit status and writes the video under
  /// `path`. RenderError on any failure.
  void finish();

 private:
  void stop() noexcept;

  std::string path_;
  int width_ = 0;
  int height_ = 0;
  OutputOptions options_;
  std::unique_ptr<fusion::OutputFile> out_;
  std::string temp_;
  int temp_slot_ = -1;
  int pipe_ = -1;
  pid_t pid_ = -1;
  std::vector<std::uint8_t> rgba_;
};

}  // namespace dqpose::render
