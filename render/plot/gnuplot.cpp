// gnuplot as a subprocess (render/plot/gnuplot.h).
#include "render/plot/gnuplot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <vector>

extern char** environ;

namespace dqpose::render::plot {
namespace {

bool isExecutableFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

/// `name` itself if it holds a '/', else the first executable PATH entry of that name.
std::optional<std::string> lookUp(const std::string& name) {
  if (name.find('/') != std::string::npos)
    return isExecutableFile(name) ? std::optional<std::string>(name) : std::nullopt;
  const char* path = std::getenv("PATH");
  std::string_view rest = path ? path : "/usr/local/bin:/usr/bin:/bin";
  while (true) {
    const std::size_t colon = rest.find(':');
    const std::string_view dir = rest.substr(0, colon);
    std::string candidate(dir.empty() ? std::string_view(".") : dir);  // an empty PATH entry is "."
    candidate += '/';
    candidate += name;
    if (isExecutableFile(candidate)) return candidate;
    if (colon == std::string_view::npos) return std::nullopt;
    rest.remove_prefix(colon + 1);
  }
}

/// An anonymous in-memory file; closed on destruction.
class MemoryFile {
 public:
  explicit MemoryFile(const char* name) : fd_(::memfd_create(name, MFD_CLOEXEC)) {
    if (fd_ < 0)
      throw PlotError(std::string("cannot run gnuplot: memfd_create: ") + std::strerror(errno));
  }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;
  ~MemoryFile() { ::close(fd_); }
  int fd() const { return fd_; }

  void write(std::string_view bytes) {
    while (!bytes.empty()) {
      const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
      if (n < 0 && errno == EINTR) continue;
      if (n < 0)
        throw PlotError(std::string("cannot run gnuplot: writing its script: ") +
                        std::strerror(errno));
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    ::lseek(fd_, 0, SEEK_SET);
  }
  std::string read() const {
    std::string out;
    char buf[4096];
    ::lseek(fd_, 0, SEEK_SET);
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof(buf));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }

 private:
  int fd_;
};

}  // namespace

std::optional<std::string> findGnuplot() {
  const char* env = std::getenv("DQPOSE_GNUPLOT");
  return lookUp(env && *env ? env : "gnuplot");
}

std::string requireGnuplot() {
  if (std::optional<std::string> program = findGnuplot()) return *program;
  const char* env = std::getenv("DQPOSE_GNUPLOT");
  if (env && *env)
    throw PlotError(std::string("gnuplot not found: DQPOSE_GNUPLOT=") + env +
                    " is not an executable program");
  throw PlotError(
      "gnuplot not found on PATH: install Debian's gnuplot-nox (apt-get install gnuplot-nox), or "
      "set DQPOSE_GNUPLOT "
      "to the program");
}

void runGnuplot(const std::string& program, const std::string& script) {
  MemoryFile input("dqpose-gnuplot-script");
  MemoryFile errors("dqpose-gnuplot-stderr");
  input.write(script);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, input.fd(), 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, errors.fd(), 2);
  std::vector<std::string> storage = {program, "-"};
  std::vector<char*> argv = {storage[0].data(), storage[1].data(), nullptr};
  pid_t pid = -1;
  const int spawn_error =
      ::posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawn_error != 0)
    throw PlotError("cannot run " + program + ": " + std::strerror(spawn_error));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw PlotError("cannot wait for " + program + ": " + std::strerror(errno));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  std::string message = errors.read();
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  const std::string how =
      WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                        : "signal " + std::to_string(WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  throw PlotError(program + " failed (" + how + ")" +
                  (message.empty() ? std::string() : ":\n" + message));
}

}  // namespace dqpose::render::plot
