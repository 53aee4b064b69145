// OutputFile (fusion/io/output_file.h): what each kind of name is written as (new name, regular
// file, hard link, FIFO, character device, symlink chains, directory, socket), that a failed or
// abandoned write leaves nothing under the final name and no temporary file, fail-early opening,
// temporary names within NAME_MAX, and removal of temporary files on SIGINT.
//
// Every file is made in the test's own ScratchDir. The only look at /dev is a stat() of
// /dev/null for the character-device decision: nothing under /dev is opened or written.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <limits.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "support/fifo_reader.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

using fusion::OutputError;
using fusion::OutputFile;
using fusion::OutputMode;
using ::testing::HasSubstr;

struct stat statOf(const std::string& path) {
  struct stat st {};
  EXPECT_EQ(::stat(path.c_str(), &st), 0) << path << ": " << std::strerror(errno);
  return st;
}

using test::FifoReader;

TEST(OutputMode, FollowsWhatTheNameIs) {
  test::ScratchDir dir;
  EXPECT_EQ(fusion::outputMode(nullptr, "new"), OutputMode::kReplace);

  const std::string file = dir.write("file", "x");
  struct stat st = statOf(file);
  EXPECT_EQ(fusion::outputMode(&st, file), OutputMode::kReplace);
  ASSERT_EQ(::link(file.c_str(), dir.file("other_link").c_str()), 0);
  st = statOf(file);
  EXPECT_EQ(fusion::outputMode(&st, file), OutputMode::kInPlace);

  const std::string fifo = dir.file("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  st = statOf(fifo);
  EXPECT_EQ(fusion::outputMode(&st, fifo), OutputMode::kStreamThrough);

  // A character device: decided from a stat of /dev/null; nothing is opened or written there.
  st = statOf("/dev/null");
  ASSERT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_EQ(fusion::outputMode(&st, "/dev/null"), OutputMode::kStreamThrough);

  st = statOf(dir.path().string());
  EXPECT_THAT([&] { fusion::outputMode(&st, "d"); },
              ::testing::ThrowsMessage<OutputError>(HasSubstr("d: cannot write: is a directory")));

  const std::string socket_path = dir.file("sock");
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(s, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  ASSERT_LT(socket_path.size(), sizeof(address.sun_path));
  std::strcpy(address.sun_path, socket_path.c_str());
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  st = statOf(socket_path);
  EXPECT_THAT([&] { fusion::outputMode(&st, "sock"); },
              ::testing::ThrowsMessage<OutputError>(HasSubstr("is a socket")));
  ::close(s);
}

TEST(OutputFile, NewNameAppearsOnlyOnCommit) {
  test::ScratchDir dir;
  const std::string path = dir.file("out.txt");
  {
    OutputFile out(path);
    EXPECT_EQ(out.mode(), OutputMode::kReplace);
    out.write("hello ");
    out.write("world\n");
    EXPECT_FALSE(std::filesystem::exists(path));  // only the hidden temporary so far
    ASSERT_EQ(dir.list().size(), 1u);
    EXPECT_EQ(dir.list()[0].front(), '.');
    out.commit();
  }
  EXPECT_EQ(test::slurp(path), "hello world\n");
  EXPECT_EQ(dir.list(), std::vector<std::string>{"out.txt"});
}

TEST(OutputFile, AbandonedOrFailedWritesLeaveTheOldFile) {
  test::ScratchDir dir;
  const std::string path = dir.write("out.txt", "old");
  {
    OutputFile out(path);
    out.write("new content");
  }  // destroyed without commit
  EXPECT_EQ(test::slurp(path), "old");
  EXPECT_EQ(dir.list(), std::vector<std::string>{"out.txt"});
}

TEST(OutputFile, ReplacingKeepsPermissionBits) {
  test::ScratchDir dir;
  const std::string path = dir.write("out.txt", "old");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  const ino_t before = statOf(path).st_ino;
  fusion::writeOutputFile(path, "new");
  EXPECT_EQ(test::slurp(path), "new");
  EXPECT_EQ(statOf(path).st_mode & 07777, 0640u);
  EXPECT_NE(statOf(path).st_ino, before);  // a new file renamed over the old one
}

TEST(OutputFile, FifoIsWrittenThroughAndStaysAFifo) {
  test::ScratchDir dir;
  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  FifoReader reader(fifo);
  {
    OutputFile out(fifo);  // blocks until the reader has opened its end, like a shell redirection
    EXPECT_EQ(out.mode(), OutputMode::kStreamThrough);
    out.write("row 1\n");
    out.write("row 2\n");
    out.commit();
  }
  EXPECT_EQ(reader.finish(), "row 1\nrow 2\n");
  EXPECT_TRUE(S_ISFIFO(statOf(fifo).st_mode));
  EXPECT_EQ(dir.list(), std::vector<std::string>{"pipe"});
}

TEST(OutputFile, SymlinkChainsWriteTheirFinalTargetInItsFolder) {
  test::ScratchDir dir;
  std::filesystem::create_directories(dir.path() / "data");
  std::filesystem::create_directories(dir.path() / "links");
  const std::string target = dir.write("data/real.txt", "old");
  // links/b -> ../data/real.txt (relative, resolved against the link's folder), links/a -> b
  std::filesystem::create_symlink("../data/real.txt", dir.path() / "links" / "b");
  std::filesystem::create_symlink("b", dir.path() / "links" / "a");
  const std::string link = dir.file("links/a");
  EXPECT_EQ(fusion::resolveSymlinks(link), dir.file("links/../data/real.txt"));
  {
    OutputFile out(link);
    out.write("new");
    // The temporary file lives next to the target (same file system: the rename is atomic).
    std::size_t hidden_in_data = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path() / "data")) {
      hidden_in_data += e.path().filename().string().front() == '.';
    }
    EXPECT_EQ(hidden_in_data, 1u);
    out.commit();
  }
  EXPECT_TRUE(std::filesystem::is_symlink(dir.path() / "links" / "a"));
  EXPECT_TRUE(std::filesystem::is_symlink(dir.path() / "links" / "b"));
  EXPECT_EQ(test::slurp(target), "new");
  EXPECT_EQ(test::slurp(link), "new");
  std::vector<std::string> data_files;
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "data"))
    data_files.push_back(e.path().filename());
  EXPECT_EQ(data_files, std::vector<std::string>{"real.txt"});
}

TEST(OutputFile, DanglingSymlinkCreatesItsTargetAndLoopsAreRefused) {
  test::ScratchDir dir;
  std::filesystem::create_symlink("made.txt", dir.path() / "link");
  fusion::writeOutputFile(dir.file("link"), "content");
  EXPECT_TRUE(std::filesystem::is_symlink(dir.path() / "link"));
  EXPECT_EQ(test::slurp(dir.file("made.txt")), "content");

  std::filesystem::create_symlink("loop2", dir.path() / "loop1");
  std::filesystem::create_symlink("loop1", dir.path() / "loop2");
  EXPECT_THAT([&] { OutputFile out(dir.file("loop1")); },
              ::testing::ThrowsMessage<OutputError>(
                  HasSubstr("loop1: cannot write: Too many levels of symbolic links")));
}

TEST(OutputFile, HardLinkedFileIsRewrittenInPlaceSoEveryLinkSeesIt) {
  test::ScratchDir dir;
  const std::string a = dir.write("a.txt", "old content that is longer");
  const std::string b = dir.file("b.txt");
  ASSERT_EQ(::link(a.c_str(), b.c_str()), 0);
  const ino_t inode = statOf(a).st_ino;
  {
    OutputFile out(a);
    EXPECT_EQ(out.mode(), OutputMode::kInPlace);
    out.write("new");
    EXPECT_EQ(test::slurp(b), "old content that is longer");  // nothing changes before commit
    out.commit();
  }
  EXPECT_EQ(test::slurp(a), "new");
  EXPECT_EQ(test::slurp(b), "new");
  EXPECT_EQ(statOf(a).st_ino, inode);
  EXPECT_EQ(statOf(a).st_nlink, 2u);
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"a.txt", "b.txt"}));
}

TEST(OutputFile, UnwritableNamesFailWhenOpened) {
  test::ScratchDir dir;
  EXPECT_THAT([&] { OutputFile out(dir.file("missing/out.txt")); },
              ::testing::ThrowsMessage<OutputError>(
                  HasSubstr("missing/out.txt: cannot write: No such file or directory")));
  EXPECT_THAT([&] { OutputFile out(dir.path().string()); },
              ::testing::ThrowsMessage<OutputError>(HasSubstr("is a directory")));
  EXPECT_THAT([&] { OutputFile out(dir.file("sub/")); },
              ::testing::ThrowsMessage<OutputError>(HasSubstr("Is a directory")));
  EXPECT_THAT([&] { fusion::probeOutput(dir.file("missing/out.txt")); },
              ::testing::ThrowsMessage<OutputError>(HasSubstr("missing/out.txt: cannot write")));
  EXPECT_TRUE(dir.list().empty());
}

TEST(OutputFile, ProbeMakingFoldersChecksTheNearestExistingFolder) {
  test::ScratchDir dir;
  fusion::probeOutputMakingFolders(dir.file("a/b/c/frame.png"));  // folders to be made later
  fusion::probeOutputMakingFolders(dir.file("frame.png"));
  EXPECT_TRUE(dir.list().empty());  // nothing made, nothing left
  dir.write("file", "x");
  EXPECT_THAT([&] { fusion::probeOutputMakingFolders(dir.file("file/sub/frame.png")); },
              ::testing::ThrowsMessage<OutputError>(
                  HasSubstr("file/sub/frame.png: cannot write: Not a directory")));
  std::filesystem::create_directories(dir.path() / "d" / "frame.png");
  EXPECT_THAT([&] { fusion::probeOutputMakingFolders(dir.file("d/frame.png")); },
              ::testing::ThrowsMessage<OutputError>(
                  HasSubstr("d/frame.png: cannot write: is a directory")));
}

TEST(OutputFile, ProbeLeavesNoTraceAndDoesNotOpenFifos) {
  test::ScratchDir dir;
  fusion::probeOutput(dir.file("new.txt"));
  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fusion::probeOutput(fifo);  // would block forever if it opened the FIFO (no reader)
  EXPECT_EQ(dir.list(), std::vector<std::string>{"pipe"});
}

TEST(OutputFile, DashIsStandardOutputOnlyWhereAllowed) {
  test::ScratchDir dir;
  const std::string captured = dir.file("stdout.txt");
  const int code = test::runInChild([&] {
    const int fd = ::open(captured.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || ::dup2(fd, 1) < 0) return 2;
    OutputFile out("-", /*allow_stdout=*/true);
    if (out.mode() != OutputMode::kStandardOutput) return 3;
    out.write("to stdout\n");
    out.commit();
    return 0;
  });
  EXPECT_EQ(code, 0);
  EXPECT_EQ(test::slurp(captured), "to stdout\n");

  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir.path());
  fusion::writeOutputFile("-", "a file named -");  // not allowed: an ordinary name
  std::filesystem::current_path(cwd);
  EXPECT_EQ(test::slurp(dir.file("-")), "a file named -");
}

TEST(OutputFile, ClosedStandardOutputFailsWhenOpened) {
  const int code = test::runInChild([] {
    ::close(1);
    try {
      OutputFile out("-", true);
    } catch (const OutputError& e) {
      return std::string(e.what()).find("standard output: cannot write: Bad file descriptor") == 0
                 ? 0
                 : 2;
    }
    return 1;
  });
  EXPECT_EQ(code, 0);
}

/// In a child with RLIMIT_FSIZE = limit: writes `bytes` bytes to `path`; returns 0 if the
/// OutputError names the path and says "File too large" (EFBIG), 1 if nothing failed.
int writeOverLimit(const std::string& path, std::size_t bytes, long limit) {
  return test::runInChild([&] {
    const rlimit r{static_cast<rlim_t>(limit), static_cast<rlim_t>(limit)};
    if (::setrlimit(RLIMIT_FSIZE, &r) != 0) return 3;
    try {
      OutputFile out(path, true);  // ignores SIGXFSZ, so the limit gives EFBIG instead of a kill
      out.write(std::string(bytes, 'x'));
      out.commit();
    } catch (const OutputError& e) {
      const std::string m = e.what();
      return m.find(path == "-" ? "standard output" : path) == 0 &&
                     m.find("File too large") != std::string::npos
                 ? 0
                 : 2;
    }
    return 1;
  });
}

TEST(OutputFile, FullDiskLeavesNothingUnderTheName) {
  // A full disk without root-only mounts: a file-size limit makes write() fail with EFBIG
  // exactly as ENOSPC would, part way through the file.
  test::ScratchDir dir;
  EXPECT_EQ(writeOverLimit(dir.file("new.txt"), 100000, 4096), 0);
  EXPECT_TRUE(dir.list().empty());

  const std::string old = dir.write("old.txt", "old");
  EXPECT_EQ(writeOverLimit(old, 100000, 4096), 0);
  EXPECT_EQ(test::slurp(old), "old");
  EXPECT_EQ(dir.list(), std::vector<std::string>{"old.txt"});

  // Hard-linked, in place: the staged copy fails first; the file and its links are unchanged.
  ASSERT_EQ(::link(old.c_str(), dir.file("link.txt").c_str()), 0);
  EXPECT_EQ(writeOverLimit(old, 100000, 4096), 0);
  EXPECT_EQ(test::slurp(dir.file("link.txt")), "old");
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"link.txt", "old.txt"}));
}

TEST(OutputFile, FullStandardOutputIsAnError) {
  test::ScratchDir dir;
  const std::string captured = dir.file("stdout.txt");
  const int code = test::runInChild([&] {
    const int fd = ::open(captured.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || ::dup2(fd, 1) < 0) return 4;
    return writeOverLimit("-", 100000, 4096);
  });
  EXPECT_EQ(code, 0);
}

TEST(OutputFile, TemporaryNamesFitNameMax) {
  const std::string long_name(250, 'n');
  const std::string temp = fusion::temporaryName("/some/folder/" + long_name, 4294967295u);
  EXPECT_LE(temp.size(), static_cast<std::size_t>(NAME_MAX));
  EXPECT_EQ(temp.front(), '.');
  EXPECT_EQ(temp.find('/'), std::string::npos);
  // Cut at a character boundary: 2-byte UTF-8 characters are never split.
  std::string utf8;
  while (utf8.size() < 250) utf8 += "\xC3\xA9";  // e-acute
  const std::string cut = fusion::temporaryName(utf8, 7);
  EXPECT_LE(cut.size(), static_cast<std::size_t>(NAME_MAX));
  EXPECT_EQ((cut.find(".tmp-") - 1) % 2, 0u) << cut;

  test::ScratchDir dir;  // and a legal 250-byte name is written (its temporary name is legal too)
  fusion::writeOutputFile(dir.file(long_name), "x");
  EXPECT_EQ(dir.list(), std::vector<std::string>{long_name});
}

TEST(OutputFile, TemporaryFilesAreRemovedOnSigint) {
  test::ScratchDir dir;
  const std::string path = dir.file("out.txt");
  const int code = test::runInChild([&] {
    OutputFile out(path);
    out.write("partial");
    if (dir.list().size() != 1) return 2;  // the temporary file exists
    ::raise(SIGINT);                       // the handler removes it, then SIGINT ends the child
    return 3;
  });
  EXPECT_EQ(code, -SIGINT);
  EXPECT_TRUE(dir.list().empty());
}

TEST(WriteTum, WritesThroughSymlinksAndFifos) {
  fusion::PoseLog log;
  log.t_ns = {0, 1000000000};
  log.rotation = {Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()};
  log.position = {Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 2, 3)};
  const std::string expected = fusion::formatTum(log);

  test::ScratchDir dir;
  const std::string target = dir.write("target.tum", "old");
  std::filesystem::create_symlink("target.tum", dir.path() / "link.tum");
  fusion::writeTum(dir.file("link.tum"), log);
  EXPECT_TRUE(std::filesystem::is_symlink(dir.path() / "link.tum"));
  EXPECT_EQ(test::slurp(target), expected);

  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  FifoReader reader(fifo);
  fusion::writeTum(fifo, log);
  EXPECT_EQ(reader.finish(), expected);
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"link.tum", "pipe", "target.tum"}));
}

}  // namespace
