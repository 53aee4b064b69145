// Runs a program (by default the dqpose binary under test, test::dqposeBinary()) as a child
// process and captures its exit code, stdout and stderr. Used by every command-line test.
//
//   const test::RunResult r = test::runDqpose({"eval", "--ref", a, "--est", b, "--json"});
//   EXPECT_EQ(r.exit_code, 0) << r.err;
//
// stdin is /dev/null; both pipes are drained together with poll(), so a child writing a lot
// to one stream cannot block; a child running past the timeout is killed (SIGKILL, that pid
// only) and reported with timed_out = true. Also: ScratchDir, a temporary folder removed
// with everything in it when it goes out of scope; runInChild(), a function run in a forked
// child (for resource limits and signals that must not touch the test process); and
// runBinaryWith(), a program run with its stdout closed or sent to a file and a file-size limit.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/test_paths.h"

extern char** environ;

namespace dqpose::test {

struct RunResult {
  int exit_code = -1;  ///< the child's exit status, or -1 if it did not exit normally
  int signal = 0;      ///< the signal that ended it (0 if it exited)
  bool timed_out = false;
  std::string out;  ///< everything written to stdout
  std::string err;  ///< everything written to stderr
};

/// gtest prints a RunResult on failure as its exit code and both streams.
inline std::ostream& operator<<(std::ostream& os, const RunResult& r) {
  return os << "exit " << r.exit_code << (r.timed_out ? " (timed out)" : "") << "\n--- stdout ---\n"
            << r.out << "\n--- stderr ---\n"
            << r.err;
}

namespace detail {

/// Drains the child's stdout (out_fd; -1: not captured) and stderr pipes together until both
/// close, kills it past the timeout, waits for it; closes both descriptors.
inline RunResult collect(pid_t pid, int out_fd, int err_fd, std::chrono::milliseconds timeout) {
  RunResult result;
  pollfd fds[2] = {{out_fd, POLLIN, 0}, {err_fd, POLLIN, 0}};
  std::string* sinks[2] = {&result.out, &result.err};
  int open_count = out_fd >= 0 ? 2 : 1;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  char buf[65536];
  while (open_count > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      result.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    const int ready = ::poll(fds, 2, static_cast<int>(left));
    if (ready < 0) {
      if (errno == EINTR) continue;
      ::kill(pid, SIGKILL);
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || fds[k].revents == 0) continue;
      const ssize_t n = ::read(fds[k].fd, buf, sizeof(buf));
      if (n > 0) {
        sinks[k]->append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open_count;
      }
    }
  }
  for (pollfd& f : fds) {
    if (f.fd >= 0) ::close(f.fd);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  return result;
}

/// argv storage for exec: program, then args.
struct Argv {
  Argv(const std::string& program, const std::vector<std::string>& args) : storage{program} {
    storage.insert(storage.end(), args.begin(), args.end());
    for (std::string& a : storage) pointers.push_back(a.data());
    pointers.push_back(nullptr);
  }
  std::vector<std::string> storage;
  std::vector<char*> pointers;
};

}  // namespace detail

/// Runs `program` with `args` (argv[0] is the program path), waiting at most timeout.
/// Throws std::runtime_error if the process cannot be started.
inline RunResult runBinary(const std::string& program, const std::vector<std::string>& args,
                           std::chrono::milliseconds timeout = std::chrono::seconds(120)) {
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);

  detail::Argv argv(program, args);
  pid_t pid = -1;
  const int spawn_error =
      ::posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.pointers.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (spawn_error != 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    throw std::runtime_error("cannot run " + program + ": " + std::strerror(spawn_error));
  }

  return detail::collect(pid, out_pipe[0], err_pipe[0], timeout);
}

/// How runBinaryWith() starts the child.
struct RunOptions {
  bool close_stdout = false;  ///< the child starts with file descriptor 1 closed
  std::string stdout_path;  ///< else, if not empty: stdout goes to this file (created / truncated)
  long file_size_limit = -1;  ///< RLIMIT_FSIZE in bytes (-1: unchanged); SIGXFSZ keeps its default
};

/// The status of a child from waitpid: the exit code (>= 0) or -SIGNAL.
inline int childStatus(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return -WTERMSIG(status);
  return -1000;
}

/// Runs body() in a forked child and returns its exit code (body's return value, or 99 for an
/// exception escaping it) or -SIGNAL if a signal ended it (-SIGALRM after 60 s). The child leaves
/// with _exit (no gtest output, no destructors of the parent's objects). Only the forking thread
/// exists in the child: a library that keeps a thread pool (OpenEXR) cannot be used there.
inline int runInChild(const std::function<int()>& body) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::alarm(60);  // a child stuck on a lock some other thread of the parent held at fork() ends
    int code = 99;
    try {
      code = body();
    } catch (...) {
    }
    ::_exit(code);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return childStatus(status);
}

/// runBinary with RunOptions: stdout closed or redirected to a file (then RunResult::out is
/// empty), a file-size limit. stderr is captured as in runBinary.
inline RunResult runBinaryWith(const std::string& program, const std::vector<std::string>& args,
                               const RunOptions& options,
                               std::chrono::milliseconds timeout = std::chrono::seconds(120)) {
  int err_pipe[2];
  if (::pipe2(err_pipe, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  detail::Argv argv(program, args);
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {  // only async-signal-safe calls from here to execv
    const int in = ::open("/dev/null", O_RDONLY);
    if (in >= 0) ::dup2(in, 0);
    ::dup2(err_pipe[1], 2);
    if (options.close_stdout) {
      ::close(1);
    } else if (!options.stdout_path.empty()) {
      const int out = ::open(options.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out < 0) ::_exit(126);
      ::dup2(out, 1);
    }
    if (options.file_size_limit >= 0) {
      const rlimit limit{static_cast<rlim_t>(options.file_size_limit),
                         static_cast<rlim_t>(options.file_size_limit)};
      ::setrlimit(RLIMIT_FSIZE, &limit);
    }
    ::execv(program.c_str(), argv.pointers.data());
    ::_exit(127);
  }
  ::close(err_pipe[1]);
  return detail::collect(pid, -1, err_pipe[0], timeout);
}

/// Runs the dqpose binary under test (test::dqposeBinary()).
inline RunResult runDqpose(const std::vector<std::string>& args,
                           std::chrono::milliseconds timeout = std::chrono::seconds(120)) {
  return runBinary(test::dqposeBinary(), args, timeout);
}

/// A fresh temporary folder, removed recursively on destruction.
class ScratchDir {
 public:
  ScratchDir() {
    std::string templ = (std::filesystem::temp_directory_path() / "dqpose-test-XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr)
      throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
    path_ = templ;
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }

  const std::filesystem::path& path() const { return path_; }
  /// path()/name as a string.
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  /// Writes `content` to path()/name (binary, exactly these bytes) and returns its path.
  std::string write(const std::string& name, const std::string& content) const {
    const std::string p = file(name);
    std::ofstream f(p, std::ios::binary);
    f << content;
    if (!f) throw std::runtime_error("cannot write " + p);
    return p;
  }
  /// The names of the entries in path() (sorted).
  std::vector<std::string> list() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path_))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  std::filesystem::path path_;
};

/// The whole file as bytes; "<missing>" when it cannot be opened (so a comparison fails
/// readably instead of throwing).
inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "<missing>";
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace dqpose::test
