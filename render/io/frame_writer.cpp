#include "render/io/frame_writer.h"

#include <algorithm>

#include "render/io/image_file.h"
#include "render/io/writer_plugin.h"

namespace dqpose::render {

FrameWriter::FrameWriter(OutputOptions options, int threads, int queue_depth)
    : options_(std::move(options)),
      queue_depth_(static_cast<std::size_t>(std::max(queue_depth, 1))),
      thread_count_(static_cast<std::size_t>(std::max(threads, 1))) {
  for (std::size_t i = 0; i < thread_count_; ++i) threads_.emplace_back([this] { run(); });
}

FrameWriter::~FrameWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    queue_.clear();
  }
  changed_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void FrameWriter::writeOne(std::unique_lock<std::mutex>& lock) {
  auto job = std::move(queue_.front());
  queue_.pop_front();
  const bool skip = error_ != nullptr;
  ++busy_;
  lock.unlock();
  changed_.notify_all();
  std::exception_ptr failure;
  if (!skip) {
    try {
      writeEncoded(job.first, job.second, options_);
    } catch (...) {
      failure = std::current_exception();
    }
  }
  lock.lock();
  --busy_;
  if (failure && !error_) error_ = failure;
  if (free_.size() < queue_depth_ + thread_count_) free_.push_back(std::move(job.second));
  changed_.notify_all();
}

void FrameWriter::run() {
  // Load the image writer (OpenImageIO's ~260 libraries, ~0.3 s of one core) now, while the
  // caller renders the first frames, not when the first frame arrives.
  preloadImageWriter();
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stop_
    writeOne(lock);
  }
}

void FrameWriter::submit(std::string path, const Image& image) {
  EncodedImage encoded;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (error_) std::rethrow_exception(error_);
    if (!free_.empty()) {
      encoded = std::move(free_.back());
      free_.pop_back();
    }
  }
  encodeImage(path, image, options_, encoded);
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return queue_.size() < queue_depth_ || error_; });
  if (error_) std::rethrow_exception(error_);
  queue_.emplace_back(std::move(path), std::move(encoded));
  lock.unlock();
  changed_.notify_all();
}

void FrameWriter::finish() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!queue_.empty() && !error_) writeOne(lock);  // help with the backlog
  changed_.wait(lock, [this] { return (queue_.empty() && busy_ == 0) || error_; });
  if (error_) {
    queue_.clear();
    changed_.wait(lock, [this] { return busy_ == 0; });
    std::rethrow_exception(error_);
  }
}

}  // namespace dqpose::render
