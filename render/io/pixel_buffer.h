// Uninitialised byte storage for encoded frames, reused from frame to frame (huge pages for
// large blocks).
#pragma once

#include <cstddef>
#include <cstdint>

namespace dqpose::render {

/// Uninitialised byte storage for frames waiting to be written, reused from frame to frame.
/// Blocks of 1 MiB and more are mapped directly, with transparent huge pages requested: a
/// sequence can queue dozens of encoded frames while the writer starts, and faulting them in
/// 4 KiB pages after zero-filling them (what std::vector::resize does) cost ~15 % of a
/// 640x480 run's CPU time.
class PixelBuffer {
 public:
  PixelBuffer() = default;
  ~PixelBuffer();
  PixelBuffer(PixelBuffer&& other) noexcept;
  PixelBuffer& operator=(PixelBuffer&& other) noexcept;
  PixelBuffer(const PixelBuffer&) = delete;
  PixelBuffer& operator=(const PixelBuffer&) = delete;

  /// Makes size() == bytes; the contents are unspecified (not kept when the storage grows).
  /// Throws std::bad_alloc.
  void resize(std::size_t bytes);
  std::size_t size() const { return size_; }
  std::uint8_t* data() { return data_; }
  const std::uint8_t* data() const { return data_; }

 private:
  void release();
  std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
  void* mapping_ = nullptr;  // mmap'ed region (large blocks), else data_ is from operator new
  std::size_t mapping_bytes_ = 0;
};

}  // namespace dqpose::render
