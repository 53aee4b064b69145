#include "fusion/io/text_scan.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <new>

#include "fusion/io/input_error.h"

namespace dqpose::fusion::text {
namespace {

// Closes a file descriptor on every path out of readFile.
struct FdCloser {
  int fd;
  ~FdCloser() {
    if (fd >= 0) ::close(fd);
  }
};

[[noreturn]] void fail(const std::string& path, const char* what, int err) {
  throw InputError(path + ": " + what + ": " + std::strerror(err));
}

constexpr std::size_t kMapThreshold = std::size_t{4} << 20;  // below: plain new[]
constexpr std::size_t kHugePage = std::size_t{2} << 20;

}  // namespace

FileBuffer::FileBuffer(std::size_t capacity) {
  if (capacity >= kMapThreshold) {
    const std::size_t rounded = (capacity + kHugePage - 1) / kHugePage * kHugePage;
    void* p = ::mmap(nullptr, rounded, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p != MAP_FAILED) {
      ::madvise(p, rounded, MADV_HUGEPAGE);  // a hint; ignored where THP is off
      data_ = static_cast<char*>(p);
      capacity_ = rounded;
      mapped_ = true;
      return;
    }
  }
  data_ = new char[capacity > 0 ? capacity : 1];
  capacity_ = capacity;
}

FileBuffer::~FileBuffer() {
  if (mapped_) {
    ::munmap(data_, capacity_);
  } else {
    delete[] data_;
  }
}

void adviseHugePages(const void* data, std::size_t bytes) {
  if (bytes < kMapThreshold) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + kHugePage - 1) / kHugePage * kHugePage;
  const std::uintptr_t last = (begin + bytes) / kHugePage * kHugePage;
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

namespace {

FileBuffer readWholeFile(const std::string& path) {
  const std::string shown = path.empty() ? std::string("(empty path)") : path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(shown, "cannot open", errno);
  const FdCloser closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail(shown, "cannot read", errno);
  if (S_ISDIR(st.st_mode)) throw InputError(shown + ": is a directory, not a file");

  // Regular files: one allocation of the stat size (+1 to see EOF without regrowing);
  // pipes and devices report 0 and grow geometrically.
  FileBuffer buffer(S_ISREG(st.st_mode) ? static_cast<std::size_t>(st.st_size) + 1
                                        : std::size_t{1} << 16);
  while (true) {
    if (buffer.size() == buffer.capacity()) {
      FileBuffer bigger(buffer.capacity() * 2);
      std::memcpy(bigger.data(), buffer.data(), buffer.size());
      bigger.setSize(buffer.size());
      buffer = std::move(bigger);
    }
    const ssize_t got =
        ::read(fd, buffer.data() + buffer.size(), buffer.capacity() - buffer.size());
    if (got < 0) {
      if (errno == EINTR) continue;
      fail(shown, "cannot read", errno);
    }
    if (got == 0) break;
    buffer.setSize(buffer.size() + static_cast<std::size_t>(got));
  }
  return buffer;
}

}  // namespace

FileBuffer readFile(const std::string& path) {
  try {
    return readWholeFile(path);
  } catch (const std::bad_alloc&) {
    throw InputError(path.empty() ? std::string("(empty path)") : path,
                     "out of memory while reading it");
  }
}

const char* describe(NumberStatus status) {
  switch (status) {
    case NumberStatus::kOk:
      return "ok";
    case NumberStatus::kNotNumber:
      return "not a number";
    case NumberStatus::kNotFinite:
      return "not finite";
    case NumberStatus::kOutOfRange:
      return "out of range";
    case NumberStatus::kNotInteger:
      return "not an integer";
  }
  return "invalid";
}

std::string messageNumber(double value) {
  char buf[64];
  const double a = std::fabs(value);
  const bool plain = a == 0.0 || (a >= 1e-4 && a < 1e15);
  const std::to_chars_result r =
      plain ? std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed)
            : std::to_chars(buf, buf + sizeof(buf), value);
  return std::string(buf, r.ptr);
}

std::string quoted(std::string_view token) {
  constexpr std::size_t kMax = 40;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c < 0x20 ||
        c == 0x7f) {  // NUL would end the C string of the message; others garble a terminal
      out += "\\x";
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  if (token.size() > kMax) out.append("...");
  out.push_back('\'');
  return out;
}

}  // namespace dqpose::fusion::text
