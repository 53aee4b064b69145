// Outputs that never lie (issue 12, defects 1, 2, 7 and the output messages of 8), end to end:
// -o / --report onto FIFOs, symlinks and standard output; full disks (a file-size limit gives
// EFBIG, as ENOSPC would) and closed standard output give exit 1 naming the file and leave
// nothing under the final name; unwritable outputs are reported before any work; reader
// messages (huge values, NUL bytes, KITTI rates, CLI number ranges, EuRoC seconds).
//
// Everything is written inside each test's ScratchDir; nothing under /dev is written.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "support/fifo_reader.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

/// 5 s of a smooth circular motion at 20 Hz, as TUM text.
std::string circleTum() {
  std::string text = "# t tx ty tz qx qy qz qw\n";
  char row[256];
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.05 * k, a = 0.5 * t;
    std::snprintf(row, sizeof(row), "%.2f %.6f %.6f 0.1 0 0 %.9f %.9f\n", t, std::cos(a),
                  std::sin(a), std::sin(a / 2), std::cos(a / 2));
    text += row;
  }
  return text;
}

using test::FifoReader;

std::vector<std::string> interpArgs(const std::string& poses, const std::string& out) {
  return {"interp", poses, "--rate", "100", "--method", "slerp", "-o", out};
}

TEST(CliOutputs, InterpWritesThroughFifosSymlinksAndStandardOutput) {
  test::ScratchDir dir;
  const std::string poses = dir.write("poses.tum", circleTum());
  const test::RunResult to_stdout = test::runDqpose(interpArgs(poses, "-"));
  ASSERT_EQ(to_stdout.exit_code, 0) << to_stdout;
  EXPECT_THAT(to_stdout.out, StartsWith("# timestamp tx ty tz qx qy qz qw\n"));
  EXPECT_EQ(std::count(to_stdout.out.begin(), to_stdout.out.end(), '\n'),
            502);  // header + 501 rows

  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  FifoReader reader(fifo);
  const test::RunResult r = test::runDqpose(interpArgs(poses, fifo));
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(reader.finish(), to_stdout.out);
  struct stat st {};
  ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));  // not replaced by a regular file

  std::filesystem::create_directories(dir.path() / "real");
  const std::string target = dir.write("real/out.tum", "old");
  std::filesystem::create_symlink("real/out.tum", dir.path() / "link.tum");
  const test::RunResult l = test::runDqpose(interpArgs(poses, dir.file("link.tum")));
  EXPECT_EQ(l.exit_code, 0) << l;
  EXPECT_TRUE(std::filesystem::is_symlink(dir.path() / "link.tum"));
  EXPECT_EQ(test::slurp(target), to_stdout.out);
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"link.tum", "pipe", "poses.tum", "real"}));
}

TEST(CliOutputs, FullDiskOrClosedStdoutExitsOneNamingTheFileAndLeavesNothing) {
  test::ScratchDir dir;
  const std::string poses = dir.write("poses.tum", circleTum());
  const std::string out = dir.file("out.tum");
  test::RunOptions limited;
  limited.file_size_limit = 4096;  // the output is ~40 kB: write() fails part way with EFBIG
  const test::RunResult r =
      test::runBinaryWith(test::dqposeBinary(), interpArgs(poses, out), limited);
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, StartsWith("dqpose: error: " + out + ": cannot write: File too large")) << r;
  EXPECT_EQ(dir.list(), std::vector<std::string>{"poses.tum"});  // no out.tum, no temporary file

  limited.stdout_path = dir.file("stdout.txt");
  const test::RunResult s =
      test::runBinaryWith(test::dqposeBinary(), interpArgs(poses, "-"), limited);
  EXPECT_EQ(s.exit_code, 1) << s;
  EXPECT_THAT(s.err, StartsWith("dqpose: error: standard output: cannot write: File too large"))
      << s;

  test::RunOptions closed;
  closed.close_stdout = true;
  for (const std::string& o : {std::string("-"), std::string()}) {
    std::vector<std::string> args = interpArgs(poses, o);
    if (o.empty()) args.resize(args.size() - 2);  // no -o: standard output
    const test::RunResult c = test::runBinaryWith(test::dqposeBinary(), args, closed);
    EXPECT_EQ(c.exit_code, 1) << c;
    EXPECT_THAT(c.err,
                StartsWith("dqpose: error: standard output: cannot write: Bad file descriptor"))
        << c;
  }
  const test::RunResult e =
      test::runBinaryWith(test::dqposeBinary(), {"eval", "--ref", poses, "--est", poses}, closed);
  EXPECT_EQ(e.exit_code, 1) << e;
  EXPECT_THAT(e.err, HasSubstr("standard output: cannot write")) << e;
}

TEST(CliOutputs, UnwritableOutputsAreReportedBeforeAnyWork) {
  // The input is missing too: the error about the output proves it was checked first.
  test::ScratchDir dir;
  const std::string missing_input = dir.file("no_such_input.tum");
  const std::string bad_out = dir.file("no_folder/out.tum");
  const test::RunResult i = test::runDqpose(interpArgs(missing_input, bad_out));
  EXPECT_EQ(i.exit_code, 1) << i;
  EXPECT_THAT(i.err,
              StartsWith("dqpose: error: " + bad_out + ": cannot write: No such file or directory"))
      << i;

  const std::string poses = dir.write("poses.tum", circleTum());
  const test::RunResult f =
      test::runDqpose({"fuse", "--poses", missing_input, "--rate", "10", "-o", bad_out});
  EXPECT_EQ(f.exit_code, 1) << f;
  EXPECT_THAT(f.err, StartsWith("dqpose: error: " + bad_out + ": cannot write")) << f;
  const test::RunResult fr =
      test::runDqpose({"fuse", "--poses", missing_input, "--rate", "10", "-o", dir.file("ok.tum"),
                       "--report", dir.path().string()});
  EXPECT_EQ(fr.exit_code, 1) << fr;
  EXPECT_THAT(fr.err, StartsWith("dqpose: error: " + dir.path().string() +
                                 ": cannot write: is a directory"))
      << fr;

  std::filesystem::create_directories(dir.path() / "frames" /
                                      "frame_0.png");  // a folder where frame 0 goes
  const test::RunResult g = test::runDqpose(
      {"render", "--trajectory", poses, "--mesh", dir.file("no_such_mesh.obj"), "--size", "8x8",
       "--fov", "40", "--camera", "0,0,-3,0,0,0,1", "-o", dir.file("frames/frame_%d.png")});
  EXPECT_EQ(g.exit_code, 1) << g;
  EXPECT_THAT(g.err, HasSubstr("frame_0.png: cannot write: is a directory")) << g;
  EXPECT_THAT(g.err, Not(HasSubstr("no_such_mesh"))) << g;
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"frames", "poses.tum"}));
}

TEST(CliOutputs, FuseWritesStdoutAndLeavesNoReportAfterAFailedWrite) {
  test::ScratchDir dir;
  const std::string poses = dir.write("poses.tum", circleTum());
  const test::RunResult r = test::runDqpose({"fuse", "--poses", poses, "--rate", "10", "-o", "-",
                                             "--quiet", "--report", dir.file("report.json")});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.out, StartsWith("# timestamp tx ty tz qx qy qz qw\n"));
  EXPECT_THAT(test::slurp(dir.file("report.json")), StartsWith("{"));

  test::ScratchDir out_dir;
  test::RunOptions limited;
  limited.file_size_limit =
      2000;  // the TUM (51 rows, ~4.5 kB) fails; the report is never published
  const test::RunResult f =
      test::runBinaryWith(test::dqposeBinary(),
                          {"fuse", "--poses", poses, "--rate", "10", "--quiet", "-o",
                           out_dir.file("out.tum"), "--report", out_dir.file("report.json")},
                          limited);
  EXPECT_EQ(f.exit_code, 1) << f;
  EXPECT_THAT(f.err, HasSubstr(out_dir.file("out.tum") + ": cannot write: File too large")) << f;
  EXPECT_TRUE(out_dir.list().empty());
}

TEST(CliOutputs, RenderWriteFailuresExitOneAndLeaveNoFrame) {
  test::ScratchDir dir;
  const std::string poses = dir.write("poses.tum", circleTum());
  auto args = [&](const std::string& pattern) -> std::vector<std::string> {
    return {"render",
            "--trajectory",
            poses,
            "--mesh",
            test::testDataDir() + "/meshes/spot.obj",
            "--size",
            "48x32",
            "--fov",
            "50",
            "--look-at",
            "0,0,3,0,0,0,0,1,0",
            "--frames",
            "0",
            "--quiet",
            "-o",
            pattern};
  };
  for (const std::string ext : {".png", ".exr"}) {
    SCOPED_TRACE(ext);
    test::RunOptions limited;
    limited.file_size_limit =
        200;  // below any PNG or EXR of the cow: write() stops short, then EFBIG
    const test::RunResult r =
        test::runBinaryWith(test::dqposeBinary(), args(dir.file("out/f_%02d" + ext)), limited);
    EXPECT_EQ(r.exit_code, 1) << r;  // PNG was: exit 0 with truncated files
    EXPECT_THAT(r.err, HasSubstr(dir.file("out/f_00" + ext) + ": cannot write: File too large"))
        << r;
    EXPECT_TRUE(
        std::filesystem::is_empty(dir.path() / "out"));  // no truncated file, no temporary file
  }
}

TEST(CliOutputs, ReaderMessagesNameFileAndLine) {
  test::ScratchDir dir;
  const std::string ok = dir.write("ok.tum", "0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n");
  const std::string huge =
      dir.write("huge.tum", "0 0 0 0 0 0 0 1\n1 1e200 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n");
  const std::string message =
      huge + ":2: column 2 (tx): '1e200' is too large (|value| above 1000000000000 is refused)";
  const test::RunResult e = test::runDqpose({"eval", "--ref", ok, "--est", huge});
  EXPECT_EQ(e.exit_code, 1) << e;  // was: "inf" in the table and exit 0
  EXPECT_EQ(e.err, "dqpose: error: " + message + "\n") << e;
  EXPECT_EQ(e.out, "");
  const test::RunResult i = test::runDqpose({"interp", huge, "--rate", "2", "--method", "squad"});
  EXPECT_EQ(i.exit_code, 1) << i;
  EXPECT_EQ(i.err, "dqpose: error: " + message + "\n") << i;

  // A NUL byte in the file no longer ends the message.
  const std::string nul =
      dir.write("nul.tum", std::string("0 0 0 0 0 0 0 1\n1 x\0y 0 0 0 0 0 1\n", 34));
  const test::RunResult n = test::runDqpose({"interp", nul, "--rate", "2", "--method", "slerp"});
  EXPECT_EQ(n.exit_code, 1) << n;
  EXPECT_EQ(n.err, "dqpose: error: " + nul + ":2: column 2 (tx): not a number: 'x\\x00y'\n") << n;

  // EuRoC CSV with integer seconds: read (as nanoseconds, the format's unit) but warned about.
  const std::string seconds =
      dir.write("seconds.csv",
                "#t,px,py,pz,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,1,0,0,1,0,0,0\n2,2,0,0,1,0,0,0\n");
  const test::RunResult w =
      test::runDqpose({"interp", seconds, "--rate", "1e9", "--method", "slerp"});
  EXPECT_EQ(w.exit_code, 0) << w;
  EXPECT_THAT(
      w.err, StartsWith("dqpose: warning: " + seconds + ":2: timestamps are 1 ns apart on average"))
      << w;
  EXPECT_THAT(w.err, HasSubstr("integer nanoseconds; are they seconds?")) << w;
}

TEST(CliOutputs, NumberOptionsGiveShortMessages) {
  test::ScratchDir dir;
  const std::string kitti =
      dir.write("k.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  const test::RunResult nan =
      test::runDqpose({"interp", kitti, "--poses-rate", "nan", "--rate", "1", "--method", "slerp"});
  EXPECT_EQ(nan.exit_code, 2) << nan;  // was: "has no timestamps"
  EXPECT_THAT(nan.err, HasSubstr("--poses-rate: 'nan' is not a finite number")) << nan;
  const test::RunResult tiny = test::runDqpose(
      {"interp", kitti, "--poses-rate", "1e-300", "--rate", "1", "--method", "slerp"});
  EXPECT_EQ(tiny.exit_code, 1) << tiny;  // was: "too high"
  EXPECT_THAT(tiny.err, HasSubstr(kitti + ": KITTI rate 1e-300 Hz is too low: pose 2 would be at "))
      << tiny;
  EXPECT_THAT(tiny.err, HasSubstr("e+299 s, beyond the int64 nanosecond range (~292 years)"))
      << tiny;
  const test::RunResult neg =
      test::runDqpose({"interp", kitti, "--poses-rate", "10", "--rate", "-1", "--method", "slerp"});
  EXPECT_EQ(neg.exit_code, 2) << neg;
  EXPECT_EQ(neg.err, "dqpose: error: --rate: must be > 0, got '-1'\n")
      << neg;  // no 300-digit DBL_MAX
  for (const test::RunResult& r : {nan, tiny, neg})
    EXPECT_FALSE(std::regex_search(r.err, std::regex("[0-9]{25}"))) << r;
}

}  // namespace
