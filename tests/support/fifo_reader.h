// FifoReader: reads a FIFO to its end on a thread, so that a writer's open() (which waits for a
// reader) and its writes can run in the test's own thread or in a child process.
//
//   test::FifoReader reader(fifo_path);
//   ... write to fifo_path ...
//   EXPECT_EQ(reader.finish(), expected_bytes);
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <string>
#include <thread>

namespace dqpose::test {

class FifoReader {
 public:
  explicit FifoReader(std::string path)
      : thread_([this, path = std::move(path)] {
          const int fd = ::open(path.c_str(), O_RDONLY);
          if (fd < 0) return;
          char buf[4096];
          ssize_t n;
          while ((n = ::read(fd, buf, sizeof(buf))) > 0)
            text_.append(buf, static_cast<std::size_t>(n));
          ::close(fd);
        }) {}
  FifoReader(const FifoReader&) = delete;
  FifoReader& operator=(const FifoReader&) = delete;
  ~FifoReader() {
    if (thread_.joinable()) thread_.join();
  }

  /// Waits until the writer has closed its end; everything that was read.
  std::string finish() {
    thread_.join();
    return text_;
  }

 private:
  std::string text_;
  std::thread thread_;  // last: starts once text_ exists
};

}  // namespace dqpose::test
