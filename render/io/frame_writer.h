// The writer queue of a frame sequence: frames encoded on the caller's thread, written on
// background threads while the next ones render.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "render/io/image_encoding.h"
#include "render/renderer.h"

namespace dqpose::render {

/// Writes frames on background threads while the caller renders the next ones. The threads
/// load the image writer plugin (preloadImageWriter) as soon as they start. submit()
/// converts the frame to the file's pixel format on the calling thread (cheap, and the caller
/// keeps its float image) and queues it; it blocks while `queue_depth` frames are waiting.
/// The first write error is rethrown by the next submit() or by finish(); after an error,
/// queued frames are dropped, not written. Destroying the writer without finish() drops the
/// frames not yet started.
class FrameWriter {
 public:
  explicit FrameWriter(OutputOptions options, int threads = 1, int queue_depth = 2);
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  void submit(std::string path, const Image& image);
  /// Writes what is still queued on the calling thread too, waits until everything submitted
  /// is written; rethrows the first error.
  void finish();

 private:
  void run();
  /// Pops and writes one queued frame (lock held on entry and exit, released while writing).
  void writeOne(std::unique_lock<std::mutex>& lock);

  OutputOptions options_;
  std::size_t queue_depth_;
  std::size_t thread_count_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::pair<std::string, EncodedImage>> queue_;
  std::vector<EncodedImage> free_;  // buffers of written frames, for the next ones
  std::exception_ptr error_;
  int busy_ = 0;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace dqpose::render
