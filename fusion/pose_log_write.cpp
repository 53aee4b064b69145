// TUM writer: exact timestamps, round-trip doubles, atomic replace via a temporary file.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "fusion/pose_log.h"
#include "fusion/text_scan.h"

namespace fusion {
namespace {

constexpr const char* kTumHeader = "# timestamp tx ty tz qx qy qz qw\n";
constexpr std::size_t kFlushBytes = std::size_t{1} << 20;

void checkWritable(const PoseLog& log) {
  if (log.rotation.size() != log.t_ns.size() || log.position.size() != log.t_ns.size()) {
    throw std::invalid_argument("writeTum: " + log.path + ": t_ns, rotation and position have different sizes (" +
                                std::to_string(log.t_ns.size()) + ", " + std::to_string(log.rotation.size()) +
                                ", " + std::to_string(log.position.size()) + ")");
  }
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (!log.rotation[i].coeffs().allFinite() || !log.position[i].allFinite()) {
      throw std::runtime_error("pose " + std::to_string(i) + " (t = " + formatTimestamp(log.t_ns[i]) +
                               " s) has a NaN or Inf value; nothing written");
    }
  }
}

void appendRow(std::string& out, std::int64_t t_ns, const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  text::appendSeconds(out, t_ns);
  for (int k = 0; k < 3; ++k) {
    out.push_back(' ');
    text::appendShortest(out, p[k]);
  }
  const double xyzw[4] = {q.x(), q.y(), q.z(), q.w()};
  for (double v : xyzw) {
    out.push_back(' ');
    text::appendShortest(out, v);
  }
  out.push_back('\n');
}

/// A file created under a fresh temporary name; removed on destruction unless committed.
class TempFile {
 public:
  explicit TempFile(const std::string& target) : target_(target) {
    const std::size_t slash = target.find_last_of('/');
    const std::string dir = slash == std::string::npos ? std::string() : target.substr(0, slash + 1);
    std::string base = slash == std::string::npos ? target : target.substr(slash + 1);
    if (base.empty()) fail("cannot write", EISDIR);
    if (base.size() > 200) base.resize(200);  // keep the temporary name below NAME_MAX
    static std::atomic<unsigned> counter{0};
    for (int attempt = 0; attempt < 100; ++attempt) {
      path_ = dir + "." + base + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
      fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd_ >= 0) return;
      if (errno != EEXIST) fail("cannot write", errno);
    }
    fail("cannot write", EEXIST);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (fd_ >= 0) ::close(fd_);
    if (!committed_ && !path_.empty()) ::unlink(path_.c_str());
  }

  void write(std::string_view bytes) {
    while (!bytes.empty()) {
      const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
      if (n < 0) {
        if (errno == EINTR) continue;
        fail("cannot write", errno);
      }
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
  }

  /// Closes the file and renames it onto the target.
  void commit() {
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail("cannot write", errno);
    if (::rename(path_.c_str(), target_.c_str()) != 0) fail("cannot write", errno);
    committed_ = true;
  }

 private:
  [[noreturn]] void fail(const char* what, int err) const {
    throw InputError(target_ + ": " + what + ": " + std::strerror(err));
  }

  std::string target_;
  std::string path_;
  int fd_ = -1;
  bool committed_ = false;
};

}  // namespace

std::string formatTimestamp(std::int64_t t_ns) {
  std::string s;
  text::appendSeconds(s, t_ns);
  return s;
}

std::string formatTum(const PoseLog& log) {
  checkWritable(log);
  std::string out = kTumHeader;
  out.reserve(out.size() + log.size() * 128);
  for (std::size_t i = 0; i < log.size(); ++i) appendRow(out, log.t_ns[i], log.rotation[i], log.position[i]);
  return out;
}

void writeFileAtomically(const std::string& path, std::string_view bytes) {
  TempFile file(path);
  file.write(bytes);
  file.commit();
}

void writeTum(const std::string& path, const PoseLog& log) {
  checkWritable(log);  // before any file is made
  TempFile file(path);
  std::string chunk = kTumHeader;
  chunk.reserve(kFlushBytes + 256);
  for (std::size_t i = 0; i < log.size(); ++i) {
    appendRow(chunk, log.t_ns[i], log.rotation[i], log.position[i]);
    if (chunk.size() >= kFlushBytes) {
      file.write(chunk);
      chunk.clear();
    }
  }
  file.write(chunk);
  file.commit();
}

}  // namespace fusion
