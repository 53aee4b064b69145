#include "fusion/io/output_file.h"

#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include "fusion/io/temp_files.h"

namespace dqpose::fusion {
namespace {

constexpr int kMaxSymlinks = 40;  // as the kernel's own limit (ELOOP)
constexpr const char* kStdoutName = "standard output";

std::string folderOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string baseOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string shownName(const std::string& path) {
  return path.empty() ? std::string("(empty path)") : path;
}

[[noreturn]] void failWith(const std::string& path, const char* what, int err) {
  throw OutputError(shownName(path) + ": " + what + ": " + std::strerror(err));
}

/// write() until all of bytes is out; returns 0 or the errno of the failure.
int writeAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

/// Creates a fresh temporary file for target; returns its fd and sets temp.
int createTemporary(const std::string& target, std::string& temp, int& err) {
  static std::atomic<unsigned> serial{0};
  for (int attempt = 0; attempt < 100; ++attempt) {
    temp = folderOf(target) + temporaryName(target, serial.fetch_add(1));
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) return fd;
    if (errno != EEXIST) break;
  }
  err = errno;
  temp.clear();
  return -1;
}

/// stat() of the final target (nullopt-like: returns false when it does not exist).
bool statTarget(const std::string& target, struct stat& st, const std::string& shown) {
  if (::stat(target.c_str(), &st) == 0) return true;
  if (errno == ENOENT) return false;
  failWith(shown, "cannot write", errno);
}

}  // namespace

OutputMode outputMode(const struct stat* st, const std::string& shown) {
  if (st == nullptr) return OutputMode::kReplace;
  const mode_t type = st->st_mode & S_IFMT;
  if (type == S_IFREG) return st->st_nlink > 1 ? OutputMode::kInPlace : OutputMode::kReplace;
  if (type == S_IFIFO || type == S_IFCHR) return OutputMode::kStreamThrough;
  const char* what = type == S_IFDIR    ? "is a directory"
                     : type == S_IFSOCK ? "is a socket"
                     : type == S_IFBLK  ? "is a block device (not written to)"
                                        : "is not a regular file, FIFO or character device";
  throw OutputError(shownName(shown) + ": cannot write: " + what);
}

std::string resolveSymlinks(const std::string& path) {
  std::string current = path;
  for (int hop = 0; hop <= kMaxSymlinks; ++hop) {
    struct stat st {};
    if (::lstat(current.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return current;
    char buf[PATH_MAX];
    const ssize_t n = ::readlink(current.c_str(), buf, sizeof(buf));
    if (n < 0) failWith(path, "cannot write", errno);
    if (static_cast<std::size_t>(n) >= sizeof(buf)) failWith(path, "cannot write", ENAMETOOLONG);
    const std::string link(buf, static_cast<std::size_t>(n));
    current = !link.empty() && link.front() == '/' ? link : folderOf(current) + link;
  }
  failWith(path, "cannot write", ELOOP);
}

std::string temporaryName(const std::string& target, unsigned serial) {
  const std::string suffix = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(serial);
  std::string base = baseOf(target);
  const std::size_t room = NAME_MAX - 1 - suffix.size();  // 1: the leading '.'
  if (base.size() > room) {
    std::size_t cut = room;
    while (cut > 0 && (static_cast<unsigned char>(base[cut]) & 0xC0) == 0x80)
      --cut;  // not inside a UTF-8 character
    base.resize(cut);
  }
  return "." + base + suffix;
}

OutputFile::OutputFile(const std::string& path, bool allow_stdout) : path_(path) {
  installTempFileHandlers();  // also makes a file-size limit an EFBIG error here, not a kill
  if (allow_stdout && path == "-") {
    mode_ = OutputMode::kStandardOutput;
    target_ = kStdoutName;
    struct stat st {};
    if (::fstat(STDOUT_FILENO, &st) != 0) failWith(kStdoutName, "cannot write", errno);
    fd_ = STDOUT_FILENO;
    return;
  }
  if (path.empty() || path.back() == '/') failWith(path, "cannot write", EISDIR);
  target_ = resolveSymlinks(path);
  struct stat st {};
  const bool exists = statTarget(target_, st, path_);
  mode_ = outputMode(exists ? &st : nullptr, path_);
  if (mode_ == OutputMode::kStreamThrough) {
    fd_ = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd_ < 0) failWith(path_, "cannot write", errno);
    return;
  }
  int err = 0;
  fd_ = createTemporary(target_, temp_, err);
  if (fd_ < 0) failWith(path_, "cannot write", err);
  temp_slot_ = registerTempFile(temp_);
  if (exists && mode_ == OutputMode::kReplace) {
    keep_mode_ = st.st_mode & 07777;
    keep_mode_set_ = true;
    if (st.st_uid != ::geteuid() || st.st_gid != ::getegid()) {
      // Keep the owner too where allowed (root); elsewhere the new file is the writer's.
      if (::fchown(fd_, st.st_uid, st.st_gid) != 0) {
      }
    }
  }
  // In place: fail now, not after the work, if the file itself cannot be opened for writing.
  if (mode_ == OutputMode::kInPlace && ::access(target_.c_str(), W_OK) != 0) {
    const int e = errno;
    discard();
    failWith(path_, "cannot write", e);
  }
}

OutputFile::OutputFile(OutputFile&& other) noexcept
    : path_(std::move(other.path_)),
      target_(std::move(other.target_)),
      temp_(std::move(other.temp_)),
      mode_(other.mode_),
      fd_(std::exchange(other.fd_, -1)),
      temp_slot_(std::exchange(other.temp_slot_, -1)),
      keep_mode_(other.keep_mode_),
      keep_mode_set_(other.keep_mode_set_),
      closed_(other.closed_),
      committed_(std::exchange(other.committed_, true)) {
  other.temp_.clear();
}

OutputFile::~OutputFile() {
  if (!committed_) discard();
}

void OutputFile::discard() noexcept {
  if (fd_ >= 0 && mode_ != OutputMode::kStandardOutput) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  unregisterTempFile(temp_slot_);
  temp_slot_ = -1;
  temp_.clear();
}

void OutputFile::fail(const char* what, int err) {
  discard();
  committed_ = true;  // nothing more to do on destruction
  failWith(mode_ == OutputMode::kStandardOutput ? std::string(kStdoutName) : path_, what, err);
}

void OutputFile::write(std::string_view bytes) {
  if (closed_ || fd_ < 0) fail("cannot write", EBADF);
  if (const int err = writeAll(fd_, bytes)) fail("cannot write", err);
}

void OutputFile::close() {
  if (closed_) return;
  closed_ = true;
  if (mode_ == OutputMode::kStandardOutput) {
    fd_ = -1;  // standard output stays open; its writes were checked one by one
    return;
  }
  if (keep_mode_set_ && ::fchmod(fd_, keep_mode_) != 0) {
    const int err = errno;
    fail("cannot write", err);
  }
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0 && errno != EINTR) fail("cannot write", errno);
}

void OutputFile::copyInPlace() {
  const int in = ::open(temp_.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) fail("cannot write", errno);
  struct stat st {};
  if (::fstat(in, &st) != 0) {
    const int err = errno;
    ::close(in);
    fail("cannot write", err);
  }
  const int out = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC);
  if (out < 0) {
    const int err = errno;
    ::close(in);
    fail("cannot write", err);
  }
  int err = 0;
  // Reserve the blocks first: a full disk (or a size limit) fails here, before the file changes.
  if (st.st_size > 0) err = ::posix_fallocate(out, 0, st.st_size);
  char buf[1 << 16];
  while (err == 0) {
    const ssize_t n = ::read(in, buf, sizeof(buf));
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      break;
    }
    if (n == 0) break;
    err = writeAll(out, std::string_view(buf, static_cast<std::size_t>(n)));
  }
  if (err == 0 && ::ftruncate(out, st.st_size) != 0) err = errno;
  if (::close(out) != 0 && err == 0 && errno != EINTR) err = errno;
  ::close(in);
  if (err != 0) fail("cannot write", err);
}

void OutputFile::commit() {
  if (committed_) return;
  close();
  switch (mode_) {
    case OutputMode::kReplace:
      if (::rename(temp_.c_str(), target_.c_str()) != 0) fail("cannot write", errno);
      temp_.clear();  // it is the file now
      break;
    case OutputMode::kInPlace:
      copyInPlace();
      break;
    case OutputMode::kStreamThrough:
    case OutputMode::kStandardOutput:
      break;
  }
  discard();  // removes the staged copy of kInPlace; nothing left otherwise
  committed_ = true;
}

void probeOutput(const std::string& path, bool allow_stdout) {
  if (allow_stdout && path == "-") {
    struct stat st {};
    if (::fstat(STDOUT_FILENO, &st) != 0) failWith(kStdoutName, "cannot write", errno);
    return;
  }
  if (path.empty() || path.back() == '/') failWith(path, "cannot write", EISDIR);
  const std::string target = resolveSymlinks(path);
  struct stat st {};
  const bool exists = statTarget(target, st, path);
  const OutputMode mode = outputMode(exists ? &st : nullptr, path);
  if (mode == OutputMode::kStreamThrough) {
    if (::access(target.c_str(), W_OK) != 0) failWith(path, "cannot write", errno);
    return;
  }
  std::string temp;
  int err = 0;
  const int fd = createTemporary(target, temp, err);
  if (fd < 0) failWith(path, "cannot write", err);
  ::close(fd);
  ::unlink(temp.c_str());
  if (mode == OutputMode::kInPlace && ::access(target.c_str(), W_OK) != 0)
    failWith(path, "cannot write", errno);
}

void probeOutputMakingFolders(const std::string& path) {
  // The nearest existing folder: the file's own, or the first one above it that exists.
  std::string folder = folderOf(path);  // "" (the working directory) or ending in '/'
  while (!folder.empty()) {
    const std::string name =
        folder.size() > 1 ? folder.substr(0, folder.size() - 1) : folder;  // "/" stays
    struct stat st {};
    if (::stat(name.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) failWith(path, "cannot write", ENOTDIR);
      break;
    }
    if (errno != ENOENT) failWith(path, "cannot write", errno);
    folder = folderOf(name);
  }
  if (folder == folderOf(path)) return probeOutput(path);
  probeOutput(folder + ".dqpose-write-check");  // a new entry there; removed again at once
}

void writeOutputFile(const std::string& path, std::string_view bytes, bool allow_stdout) {
  OutputFile file(path, allow_stdout);
  file.write(bytes);
  file.commit();
}

}  // namespace dqpose::fusion
