#include "render/video_output.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "fusion/io/temp_files.h"
#include "render/errors.h"

extern char** environ;

namespace dqpose::render {

bool isVideoPath(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".mp4";
}

std::string requireFfmpeg() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/ffmpeg";
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  throw InputError(
      "-o NAME.mp4 needs ffmpeg (Debian package 'ffmpeg'), which is not on PATH; install it, or "
      "write "
      "frames (-o out/frame_%05d.png) and encode them yourself");
}

VideoEncoder::VideoEncoder(const std::string& path, int width, int height, double fps,
                           OutputOptions options)
    : path_(path), width_(width), height_(height), options_(std::move(options)) {
  if (!options_.background_srgb) options_.background_srgb = Eigen::Vector3f::Zero();
  const std::string ffmpeg = requireFfmpeg();
  try {
    out_ = std::make_unique<fusion::OutputFile>(path);
  } catch (const fusion::OutputError& e) {
    throw RenderError(e.what());
  }
  std::string templ =
      (std::string(std::getenv("TMPDIR") && *std::getenv("TMPDIR") ? std::getenv("TMPDIR")
                                                                   : "/tmp")) +
      "/dqpose-video-XXXXXX.mp4";
  const int fd = ::mkstemps(templ.data(), 4);
  if (fd < 0)
    throw RenderError(path + ": cannot create ffmpeg's temporary file: " + std::strerror(errno));
  ::close(fd);
  temp_ = templ;
  temp_slot_ = fusion::registerTempFile(temp_);

  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw RenderError(path + ": pipe: " + std::strerror(errno));
  char size[32], rate[32];
  std::snprintf(size, sizeof(size), "%dx%d", width, height);
  std::snprintf(rate, sizeof(rate), "%.17g", fps);
  // Even sizes for yuv420p (H.264), padded by one black row / column when odd.
  const std::vector<std::string> args = {"ffmpeg",
                                         "-nostdin",
                                         "-hide_banner",
                                         "-loglevel",
                                         "error",
                                         "-f",
                                         "rawvideo",
                                         "-pix_fmt",
                                         "rgba",
                                         "-s",
                                         size,
                                         "-framerate",
                                         rate,
                                         "-i",
                                         "pipe:0",
                                         "-vf",
                                         "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                         "-c:v",
                                         "libx264",
                                         "-preset",
                                         "veryfast",
                                         "-crf",
                                         "18",
                                         "-pix_fmt",
                                         "yuv420p",
                                         "-movflags",
                                         "+faststart",
                                         "-f",
                                         "mp4",
                                         "-y",
                                         temp_};
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
  const int err = ::posix_spawn(&pid_, ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[0]);
  if (err != 0) {
    ::close(fds[1]);
    pid_ = -1;
    throw RenderError(path + ": cannot start " + ffmpeg + ": " + std::strerror(err));
  }
  pipe_ = fds[1];
  ::signal(SIGPIPE, SIG_IGN);  // a dead ffmpeg is an EPIPE from write(), reported below
}

VideoEncoder::~VideoEncoder() { stop(); }

void VideoEncoder::stop() noexcept {
  if (pipe_ >= 0) ::close(pipe_);
  pipe_ = -1;
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
  if (temp_slot_ >= 0) fusion::unregisterTempFile(temp_slot_);
  temp_slot_ = -1;
}

void VideoEncoder::add(const Image& image) {
  if (image.width != width_ || image.height != height_)
    throw RenderError(path_ + ": frame size changed");
  encodeRgba8(image, options_, rgba_);
  const std::uint8_t* p = rgba_.data();
  std::size_t left = rgba_.size();
  while (left > 0) {
    const ssize_t n = ::write(pipe_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = errno;
      stop();
      throw RenderError(path_ + ": cannot write: ffmpeg stopped taking frames (" +
                        std::strerror(e) + ")");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void VideoEncoder::finish() {
  ::close(pipe_);
  pipe_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    stop();
    throw RenderError(
        path_ + ": cannot write: ffmpeg failed (exit status " +
        std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status)) + ")");
  }
  std::ifstream in(temp_, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    stop();
    throw RenderError(path_ + ": cannot read ffmpeg's output " + temp_);
  }
  try {
    out_->write(bytes);
    out_->commit();
  } catch (const fusion::OutputError& e) {
    stop();
    throw RenderError(e.what());
  }
  stop();
}

}  // namespace dqpose::render
