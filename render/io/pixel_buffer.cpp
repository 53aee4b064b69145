#include "render/io/pixel_buffer.h"

#include <sys/mman.h>

#include <new>
#include <utility>

namespace dqpose::render {

PixelBuffer::~PixelBuffer() { release(); }

PixelBuffer::PixelBuffer(PixelBuffer&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)),
      size_(std::exchange(other.size_, 0)),
      capacity_(std::exchange(other.capacity_, 0)),
      mapping_(std::exchange(other.mapping_, nullptr)),
      mapping_bytes_(std::exchange(other.mapping_bytes_, 0)) {}

PixelBuffer& PixelBuffer::operator=(PixelBuffer&& other) noexcept {
  if (this != &other) {
    release();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
    capacity_ = std::exchange(other.capacity_, 0);
    mapping_ = std::exchange(other.mapping_, nullptr);
    mapping_bytes_ = std::exchange(other.mapping_bytes_, 0);
  }
  return *this;
}

void PixelBuffer::release() {
  if (mapping_) {
    ::munmap(mapping_, mapping_bytes_);
  } else {
    ::operator delete(data_);
  }
  data_ = nullptr;
  mapping_ = nullptr;
  size_ = capacity_ = mapping_bytes_ = 0;
}

void PixelBuffer::resize(std::size_t bytes) {
  if (bytes <= capacity_) {
    size_ = bytes;
    return;
  }
  release();
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  if (bytes >= (std::size_t{1} << 20)) {
    // Whole huge pages, on a huge-page boundary inside a slightly larger mapping.
    const std::size_t capacity = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    const std::size_t length = capacity + kHugePage;
    void* map = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (map == MAP_FAILED) throw std::bad_alloc();
    const auto base = reinterpret_cast<std::uintptr_t>(map);
    const std::uintptr_t aligned = (base + kHugePage - 1) / kHugePage * kHugePage;
#ifdef MADV_HUGEPAGE
    ::madvise(reinterpret_cast<void*>(aligned), capacity,
              MADV_HUGEPAGE);  // a hint: fine if refused
#endif
    mapping_ = map;
    mapping_bytes_ = length;
    data_ = reinterpret_cast<std::uint8_t*>(aligned);
    capacity_ = capacity;
  } else {
    data_ = static_cast<std::uint8_t*>(::operator new(bytes));
    capacity_ = bytes;
  }
  size_ = bytes;
}

}  // namespace dqpose::render
