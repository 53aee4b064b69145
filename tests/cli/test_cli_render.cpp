// dqpose render: the command-line contract of DESIGN.md (frame count and numbering, PNG RGBA,
// --frames splits, exit codes and messages, no partial output), --strobe and --sphere.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

const std::string kMesh = test::testDataDir() + "/meshes/spot.obj";

std::string readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

/// The contract_check.py trajectory: 4 poses 0.5 s apart, rotating about y, moving along x;
/// every other quaternion with its sign flipped (unless `flips` is false).
std::string contractTrajectory(double t0 = 0.0, bool flips = true) {
  std::string out = "# t tx ty tz qx qy qz qw\n";
  for (int k = 0; k < 4; ++k) {
    const double a = 0.3 * k, s = flips && k % 2 ? -1.0 : 1.0;
    char line[160];
    std::snprintf(line, sizeof(line), "%.6f %.3f 0 0 0 %.9f 0 %.9f\n", t0 + k * 0.5, 0.1 * k,
                  s * std::sin(a / 2), s * std::cos(a / 2));
    out += line;
  }
  return out;
}

/// A bent, unevenly turning trajectory for the --method tests: 5 keys 0.5 s apart on a zigzag in
/// x-y, turning about changing axes (so every curve of DESIGN.md differs between the keys).
std::string bentTrajectory() {
  std::string out = "# t tx ty tz qx qy qz qw\n";
  const double xs[5] = {-0.6, -0.3, 0.0, 0.3, 0.6};
  const double ys[5] = {0.0, 0.35, -0.1, 0.3, 0.0};
  const double angles[5] = {0.0, 0.5, 0.6, 1.3, 1.5};
  for (int k = 0; k < 5; ++k) {
    // Axis tilting from y towards x as k grows.
    const double c = std::cos(0.3 * k), s = std::sin(0.3 * k), h = angles[k] / 2;
    char line[200];
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f 0 %.12f %.12f 0 %.12f\n", k * 0.5, xs[k],
                  ys[k], s * std::sin(h), c * std::sin(h), std::cos(h));
    out += line;
  }
  return out;
}

std::vector<std::string> baseArgs(const std::string& traj, const std::string& pattern) {
  return {
      "render",       "--trajectory", traj,       "--mesh",         kMesh,   "--size", "96x64",
      "--intrinsics", "80,80,48,32",  "--camera", "0,0,-4,0,0,0,1", "--fps", "4",      "--quiet",
      "-o",           pattern};
}

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::vector<std::string> sphereArgs(const std::vector<std::string>& trajectories,
                                    const std::string& out);

/// `args` with the value after every `flag` replaced by `value`.
std::vector<std::string> withValue(std::vector<std::string> args, const std::string& flag,
                                   const std::string& value) {
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == flag) args[i + 1] = value;
  }
  return args;
}

struct PngHeader {
  unsigned width = 0, height = 0;
  int depth = 0, colour_type = 0;
};

bool pngHeader(const std::string& path, PngHeader& h) {
  const std::string b = readBytes(path);
  if (b.size() < 33 || b.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return false;
  auto be32 = [&](std::size_t i) {
    return (static_cast<unsigned>(static_cast<unsigned char>(b[i])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(b[i + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(b[i + 2])) << 8) |
           static_cast<unsigned char>(b[i + 3]);
  };
  h.width = be32(16);
  h.height = be32(20);
  h.depth = static_cast<unsigned char>(b[24]);
  h.colour_type = static_cast<unsigned char>(b[25]);
  return true;
}

TEST(CliRender, HelpListsTheContractOptions) {
  const test::RunResult r = test::runDqpose({"render", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r;
  for (const char* opt : {"--trajectory",
                          "--mesh",
                          "--points",
                          "--point-radius",
                          "--size",
                          "--intrinsics",
                          "--camera",
                          "--fps",
                          "--start",
                          "--end",
                          "--frames",
                          "--spp",
                          "--motion-blur",
                          "--draw-trajectory",
                          "--method",
                          "--order",
                          "--coupling",
                          "--look-at",
                          "--fov",
                          "--shadows",
                          "--ao",
                          "--ghosts",
                          "--quiet",
                          "--strobe",
                          "--sphere",
                          "--axes",
                          "--tick-interval",
                          "--sphere-style",
                          "--label",
                          "--no-legend",
                          "--zoom",
                          "--ground",
                          "--up",
                          "--mesh-transform",
                          "--follow",
                          "--path-width",
                          "--max-frames",
                          "--motion-keys"}) {
    EXPECT_THAT(r.out, HasSubstr(opt));
  }
}

TEST(CliRender, ContractSevenFramesOfRgbaPng) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const test::RunResult r = test::runDqpose(baseArgs(traj, dir.file("frames/f_%03d.png")));
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("frames")))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  ASSERT_EQ(names, (std::vector<std::string>{"f_000.png", "f_001.png", "f_002.png", "f_003.png",
                                             "f_004.png", "f_005.png", "f_006.png"}));
  for (const std::string& n : names) {
    PngHeader h;
    ASSERT_TRUE(pngHeader(dir.file("frames/" + n), h)) << n;
    EXPECT_EQ(h.width, 96u);
    EXPECT_EQ(h.height, 64u);
    EXPECT_EQ(h.depth, 8);
    EXPECT_EQ(h.colour_type, 6);
  }
  // The body moves and turns: frames differ.
  EXPECT_NE(readBytes(dir.file("frames/f_000.png")), readBytes(dir.file("frames/f_006.png")));
}

TEST(CliRender, SplitFrameRangesGiveByteIdenticalFiles) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::vector<std::string> extra = {
      "--spp", "4", "--motion-blur", "0.5", "--draw-trajectory", "--ghosts", "2"};
  ASSERT_EQ(test::runDqpose(plus(baseArgs(traj, dir.file("full/f_%03d.png")), extra)).exit_code, 0);
  ASSERT_EQ(test::runDqpose(plus(baseArgs(traj, dir.file("split/f_%03d.png")),
                                 plus(extra, {"--frames", "0:3"})))
                .exit_code,
            0);
  ASSERT_EQ(test::runDqpose(
                plus(baseArgs(traj, dir.file("split/f_%03d.png")), plus(extra, {"--frames", "4:"})))
                .exit_code,
            0);
  ASSERT_EQ(test::runDqpose(
                plus(baseArgs(traj, dir.file("one/f_%03d.png")), plus(extra, {"--frames", "5"})))
                .exit_code,
            0);
  for (int k = 0; k < 7; ++k) {
    char name[16];
    std::snprintf(name, sizeof(name), "f_%03d.png", k);
    EXPECT_EQ(readBytes(dir.file(std::string("full/") + name)),
              readBytes(dir.file(std::string("split/") + name)))
        << name;
  }
  EXPECT_EQ(readBytes(dir.file("full/f_005.png")), readBytes(dir.file("one/f_005.png")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("one/f_004.png")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("one/f_006.png")));
}

TEST(CliRender, QuaternionSignFlipsDoNotChangeTheImages) {
  // q and -q are the same rotation: the interpolated motion (and every pixel) must not change.
  test::ScratchDir dir;
  const std::string flipped = dir.write("flipped.tum", contractTrajectory(0.0, true));
  const std::string plain = dir.write("plain.tum", contractTrajectory(0.0, false));
  ASSERT_NE(readBytes(flipped), readBytes(plain));
  ASSERT_EQ(test::runDqpose(baseArgs(flipped, dir.file("a/f_%d.png"))).exit_code, 0);
  ASSERT_EQ(test::runDqpose(baseArgs(plain, dir.file("b/f_%d.png"))).exit_code, 0);
  for (int k = 0; k < 7; ++k) {
    const std::string name = "f_" + std::to_string(k) + ".png";
    EXPECT_EQ(readBytes(dir.file("a/" + name)), readBytes(dir.file("b/" + name))) << name;
  }
}

TEST(CliRender, StartEndInTheLogsOwnTimeUnit) {
  // Epoch timestamps: --start / --end are absolute seconds as in the file.
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory(1403636580.5));
  const test::RunResult r =
      test::runDqpose(plus(baseArgs(traj, dir.file("f_%02d.exr")),
                           {"--start", "1403636580.75", "--end", "1403636581.75"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  // t_k = 0.25 + k / 4 <= 1.25 (relative): 5 frames.
  const std::vector<std::string> listed = dir.list();
  EXPECT_EQ(listed, (std::vector<std::string>{"f_00.exr", "f_01.exr", "f_02.exr", "f_03.exr",
                                              "f_04.exr", "traj.tum"}));
  const std::string exr = readBytes(dir.file("f_00.exr"));
  ASSERT_GT(exr.size(), 4u);
  EXPECT_EQ(exr.substr(0, 4), std::string("\x76\x2f\x31\x01", 4));
}

TEST(CliRender, LookAtFovAndPointClouds) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  std::string xyz;
  for (int i = 0; i < 200; ++i)
    xyz += std::to_string(0.3 * std::cos(i * 0.1)) + " " + std::to_string(0.3 * std::sin(i * 0.1)) +
           " " + std::to_string(i * 0.002) + "\n";
  const std::string cloud = dir.write("c.xyz", xyz);
  const test::RunResult r =
      test::runDqpose({"render", "--trajectory", traj, "--points", cloud, "--point-radius", "0.02",
                       "--size", "64x48", "--fov", "40", "--look-at", "0,1,-3,0,0,0,0,1,0",
                       "--frames", "0:1", "--quiet", "-o", dir.file("p_%d.png")});
  ASSERT_EQ(r.exit_code, 0) << r;
  PngHeader h;
  ASSERT_TRUE(pngHeader(dir.file("p_1.png"), h));
  EXPECT_EQ(h.width, 64u);
  EXPECT_EQ(h.colour_type, 6);
}

TEST(CliRender, InputErrorsExitOneWithFileAndLeaveNoOutput) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::string bad_traj = dir.write("bad.tum", "0 0 0 0 0 0 0 1\n0.5 0 nan 0 0 0 0 1\n");
  const std::string missing = dir.file("missing.obj");
  const std::string corrupt =
      dir.write("corrupt.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 5\n");
  const std::string nan_mesh = dir.write("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::string out = dir.file("out/f_%03d.png");
  auto withMesh = [&](const std::string& mesh) {
    std::vector<std::string> a = baseArgs(traj, out);
    a[4] = mesh;
    return a;
  };
  const std::vector<Case> cases = {
      {baseArgs(bad_traj, out), bad_traj + ":2"},
      {baseArgs(dir.file("nope.tum"), out), "nope.tum"},
      {withMesh(missing), missing + ": no such file"},
      {withMesh(corrupt), corrupt + ": "},
      {withMesh(nan_mesh), nan_mesh + ": mesh 0 vertex 2 is not finite"},
      {plus(baseArgs(traj, out), {"--frames", "7:9"}), "--frames"},
      {plus(baseArgs(traj, out), {"--start", "2", "--end", "1"}), "--end"},
  };
  for (const Case& c : cases) {
    const test::RunResult r = test::runDqpose(c.args);
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << r;
    EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << r;
  }
}

TEST(CliRender, UsageErrorsExitTwo) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::string out = dir.file("out/f_%03d.png");
  auto without = [&](const std::string& flag) {
    std::vector<std::string> a = baseArgs(traj, out);
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (a[i] == flag) {
        a.erase(a.begin() + static_cast<std::ptrdiff_t>(i),
                a.begin() + static_cast<std::ptrdiff_t>(i) + 2);
        break;
      }
    }
    return a;
  };
  auto replaced = [&](const std::string& flag, const std::string& value) {
    return withValue(baseArgs(traj, out), flag, value);
  };
  const std::vector<std::vector<std::string>> cases = {
      without("--size"),
      without("--mesh"),
      replaced("--size", "96by64"),
      replaced("--intrinsics", "80,80,48"),
      replaced("-o", dir.file("f_%s.png")),
      replaced("-o", dir.file("f_%03d.jpg")),
      plus(baseArgs(traj, out), {"--points", kMesh}),
      plus(baseArgs(traj, out), {"--spp", "0"}),
      plus(baseArgs(traj, out), {"--frames", "3:1"}),
      plus(baseArgs(traj, out), {"--method", "cubic"}),
      plus(baseArgs(traj, out), {"--order", "5"}),                           // bspline only
      plus(baseArgs(traj, out), {"--method", "squad", "--coupling", "dq"}),  // bspline only
      plus(baseArgs(traj, out), {"--method", "bspline", "--order", "9"}),
      plus(baseArgs(traj, out), {"--method", "bspline", "--coupling", "screw"}),
  };
  for (const auto& args : cases) {
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << r;
  }
  // Several frames need a frame number in the pattern (exit 1: it depends on the log).
  const test::RunResult r = test::runDqpose(replaced("-o", dir.file("out/still.png")));
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr("no frame number"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("out")));
}

TEST(CliRender, ExtremeCamerasAreInputErrorsNotEmbreeAborts) {
  // Issue 12 defect 4: finite values that made Embree abort on `ray.valid()` (SIGABRT).
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::string out = dir.file("out/f_%03d.png");
  auto replaced = [&](const std::string& flag, const std::string& value) {
    return withValue(baseArgs(traj, out), flag, value);
  };
  std::vector<std::string> look_at = baseArgs(traj, out);
  look_at.erase(std::find(look_at.begin(), look_at.end(), "--camera"),
                std::find(look_at.begin(), look_at.end(), "--camera") + 2);
  look_at.insert(look_at.end(), {"--look-at", "1e100,0,0,0,0,0,0,0,1"});
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {replaced("--camera", "2e18,0,0,0,0,0,1"), "camera: position 2e+18 m"},
      {replaced("--intrinsics", "1e-100,1e-100,16,12"),
       "intrinsics: fx,fy,cx,cy give rays more than 89.99 deg"},
      {replaced("--intrinsics", "30,30,1e100,12"), "intrinsics: fx,fy,cx,cy give rays"},
      {look_at, "camera: position 1e+100 m"},
  };
  for (const auto& [args, message] : cases) {
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_THAT(r.err, HasSubstr(message)) << r;
    EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << r;
  }
  // Just inside the limits still renders: a 179.9 deg wide view, a camera 1e11 m out.
  EXPECT_EQ(test::runDqpose(plus(replaced("--intrinsics", "0.05,0.05,48,32"), {"--frames", "0"}))
                .exit_code,
            0);
  EXPECT_EQ(
      test::runDqpose(plus(replaced("--camera", "1e11,0,0,0,0,0,1"), {"--frames", "0"})).exit_code,
      0);
}

TEST(CliRender, MotionKeysHelpAndErrorAgree) {
  const test::RunResult help = test::runDqpose({"render", "--help"});
  EXPECT_THAT(help.out, HasSubstr("(0: automatic, else 2..129)"));
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::vector<std::string> blur = {"--motion-blur", "0.5", "--frames", "0", "--motion-keys"};
  for (const char* bad : {"1", "130", "-1", "x"}) {
    const test::RunResult r =
        test::runDqpose(plus(plus(baseArgs(traj, dir.file("f_%d.png")), blur), {bad}));
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(r.err, HasSubstr("expected 0 (automatic) or 2..129")) << r;
  }
  for (const char* good : {"0", "2", "129"}) {
    EXPECT_EQ(
        test::runDqpose(plus(plus(baseArgs(traj, dir.file("f_%d.png")), blur), {good})).exit_code,
        0)
        << good;
  }
}

TEST(CliRender, FrameCountLimitOverridableAndCountFramesRefusesToo) {
  // Issue 12 defect 6: --fps 1e6 on a 1.5 s log is 1.5 million frames.
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::string out = dir.file("out/f_%07d.png");
  // baseArgs with --fps replaced.
  auto at = [&](const std::string& fps) { return withValue(baseArgs(traj, out), "--fps", fps); };
  for (const auto& args :
       {at("1e6"), plus(at("1e6"), {"--count-frames"}), plus(at("10"), {"--end", "1e6"})}) {
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_THAT(r.err, HasSubstr("more than the limit of 100000 (check --fps, --start and --end, "
                                 "or raise --max-frames)"))
        << r;
    EXPECT_EQ(r.out, "");
    EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << r;
  }
  test::RunResult r =
      test::runDqpose(plus(at("1e6"), {"--count-frames", "--max-frames", "2000000"}));
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.out, "1500001\n");
  r = test::runDqpose(plus(baseArgs(traj, out), {"--max-frames", "6"}));  // the contract's 7 frames
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr("the timeline has 7 frames, more than the limit of 6"));
  EXPECT_EQ(test::runDqpose(plus(baseArgs(traj, out), {"--max-frames", "0"})).exit_code, 2);
}

TEST(CliRender, AWindowMissingTheTrajectoryIsAnErrorAndPlusSIsRelative) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory(1403636580.5));  // spans 1.5 s
  const std::string out = dir.file("out/f_%03d.png");
  for (const auto& window :
       {std::vector<std::string>{"--start", "100", "--end", "200"},
        std::vector<std::string>{"--start", "+1.6"},
        std::vector<std::string>{"--start", "1403636500", "--end", "1403636580.4"}}) {
    const test::RunResult r = test::runDqpose(plus(baseArgs(traj, out), window));
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_THAT(
        r.err,
        HasSubstr(
            "misses the trajectory, which spans [1403636580.500000000, 1403636582.000000000] s"))
        << r;
    EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << r;
  }
  // --start 100 alone (meant: +100?) reaches the log from 1970 on: the frame limit refuses it.
  const test::RunResult early = test::runDqpose(plus(baseArgs(traj, out), {"--start", "100"}));
  EXPECT_EQ(early.exit_code, 1) << early;
  EXPECT_THAT(early.err, HasSubstr("or raise --max-frames")) << early;
  // +S counts from the first pose: the same frames as the absolute times.
  ASSERT_EQ(test::runDqpose(
                plus(baseArgs(traj, dir.file("rel/f_%d.png")), {"--start", "+0.25", "--end", "+1"}))
                .exit_code,
            0);
  ASSERT_EQ(test::runDqpose(plus(baseArgs(traj, dir.file("abs/f_%d.png")),
                                 {"--start", "1403636580.75", "--end", "1403636581.5"}))
                .exit_code,
            0);
  std::vector<std::string> listed;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("rel")))
    listed.push_back(e.path().filename().string());
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(listed, (std::vector<std::string>{"f_0.png", "f_1.png", "f_2.png", "f_3.png"}));
  for (const std::string& name : listed)
    EXPECT_EQ(readBytes(dir.file("rel/" + name)), readBytes(dir.file("abs/" + name))) << name;
  // A window partly outside is fine (the end poses are held).
  EXPECT_EQ(test::runDqpose(
                plus(baseArgs(traj, out), {"--start", "+1.25", "--end", "+2", "--frames", "0"}))
                .exit_code,
            0);
}

TEST(CliRender, SphereAndStrobeRefuseAnUnwritableOutputBeforeTheWork) {
  // The output is probed before the trajectory (sphere) or the model (strobe) is read: a bad
  // input behind an unwritable -o reports the -o.
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::string file = dir.write("plain_file", "x");
  const std::string out = file + "/s.png";  // a folder under a regular file
  test::RunResult r = test::runDqpose(sphereArgs({dir.file("missing.tum")}, out));
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr(file)) << r;
  EXPECT_THAT(r.err, Not(HasSubstr("missing.tum"))) << r;
  std::vector<std::string> strobe = plus(baseArgs(traj, out), {"--strobe", "3"});
  strobe[4] = dir.file("missing.obj");
  r = test::runDqpose(strobe);
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr(file)) << r;
  EXPECT_THAT(r.err, Not(HasSubstr("missing.obj"))) << r;
}

TEST(CliRender, Mp4PipesTheFramesToFfmpegAndLeavesNothingElse) {
  if (::access("/usr/bin/ffmpeg", X_OK) != 0)
    GTEST_SKIP() << "ffmpeg is not installed (Debian package ffmpeg)";
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  test::RunResult r =
      test::runDqpose(plus(baseArgs(traj, dir.file("out/anim.mp4")), {"--background", "1,1,1"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  std::vector<std::string> listed;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("out")))
    listed.push_back(e.path().filename().string());
  EXPECT_EQ(listed, (std::vector<std::string>{"anim.mp4"}));  // no temporary file
  const std::string mp4 = readBytes(dir.file("out/anim.mp4"));
  ASSERT_GT(mp4.size(), 1000u);
  EXPECT_EQ(mp4.substr(4, 4), "ftyp");
  // ffmpeg missing from PATH: a clear error before any work, no file.
  r = test::runBinary("/usr/bin/env", plus({"PATH=/nonexistent", test::dqposeBinary()},
                                           baseArgs(traj, dir.file("none/anim.mp4"))));
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err,
              HasSubstr("-o NAME.mp4 needs ffmpeg (Debian package 'ffmpeg'), which is not on PATH"))
      << r;
  EXPECT_FALSE(std::filesystem::exists(dir.file("none")));
  // One file: no frame number in a video's name.
  r = test::runDqpose(baseArgs(traj, dir.file("none/anim_%03d.mp4")));
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr("a video is one file")) << r;
}

TEST(CliRender, CameraAutoFollowGroundUpAndPathWidthRender) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", bentTrajectory());
  const std::vector<std::string> common = {"render", "--trajectory", traj,    "--mesh",
                                           kMesh,    "--size",       "64x48", "--frames",
                                           "0:1",    "--quiet"};
  auto run = [&](const std::string& name, const std::vector<std::string>& extra) {
    const test::RunResult r =
        test::runDqpose(plus(plus(common, extra), {"-o", dir.file(name + "_%d.png")}));
    EXPECT_EQ(r.exit_code, 0) << name << r;
    EXPECT_EQ(r.err, "") << name;  // something is visible: no "nothing is visible" warning
    return readBytes(dir.file(name + "_1.png"));
  };
  const std::string autocam = run("auto", {"--camera", "auto"});
  const std::string up = run("up", {"--camera", "auto", "--up", "y"});
  const std::string turned = run("turned", {"--camera", "auto", "--mesh-transform",
                                            "0,0,0,0.7071067811865476,0,0,0.7071067811865476,1"});
  const std::string ground = run("ground", {"--camera", "auto", "--ground"});
  const std::string follow = run("follow", {"--follow", "3"});
  const std::string wide =
      run("wide", {"--camera", "auto", "--draw-trajectory", "--path-width", "6"});
  EXPECT_NE(autocam, up);
  EXPECT_NE(autocam, ground);
  EXPECT_NE(autocam, follow);
  EXPECT_NE(autocam, wide);
  EXPECT_NE(up, run("up_again", {"--camera", "auto", "--up", "-y"}));
  EXPECT_NE(autocam, turned);
  // --path-width and --path-radius exclude each other; --sphere takes none of these.
  EXPECT_EQ(test::runDqpose(plus(common, {"--camera", "auto", "--draw-trajectory", "--path-width",
                                          "3", "--path-radius", "0.1", "-o", dir.file("x_%d.png")}))
                .exit_code,
            2);
  EXPECT_EQ(test::runDqpose(plus(sphereArgs({traj}, dir.file("s.png")), {"--ground"})).exit_code,
            2);
  EXPECT_EQ(
      test::runDqpose(plus(sphereArgs({traj}, dir.file("s.png")), {"--camera", "auto"})).exit_code,
      2);
}

/// The 17 frames (fps 8 over the 2 s of bentTrajectory) rendered with `method_args`, as bytes.
std::vector<std::string> renderBent(const test::ScratchDir& dir, const std::string& traj,
                                    const std::string& name,
                                    const std::vector<std::string>& method_args) {
  std::vector<std::string> args = baseArgs(traj, dir.file(name + "/f_%02d.png"));
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--fps") args[i + 1] = "8";
    if (args[i] == "--camera") args[i + 1] = "0,0,-5,0,0,0,1";
  }
  const test::RunResult r = test::runDqpose(plus(args, method_args));
  EXPECT_EQ(r.exit_code, 0) << r;
  std::vector<std::string> frames;
  for (int k = 0; k < 17; ++k) {
    char file[32];
    std::snprintf(file, sizeof(file), "/f_%02d.png", k);
    frames.push_back(readBytes(dir.file(name + file)));
    EXPECT_FALSE(frames.back().empty()) << name << file;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file(name + "/f_17.png"))) << name;
  return frames;
}

TEST(CliRender, EveryMethodPassesThroughTheKeysAndTheCurvesDifferBetweenThem) {
  // Keys every 0.5 s, frames every 0.125 s: frames 0, 4, 8, 12, 16 are at key times, where every
  // method returns the key itself (dq/pose_interpolator.h), so those files are byte-identical
  // to slerp's; between the keys the curved methods move the body elsewhere.
  test::ScratchDir dir;
  const std::string traj = dir.write("bent.tum", bentTrajectory());
  const std::vector<std::string> slerp = renderBent(dir, traj, "slerp", {"--method", "slerp"});
  ASSERT_EQ(slerp, renderBent(dir, traj, "default", {})) << "slerp is the default";
  struct Case {
    std::vector<std::string> args;
    bool curved;  // differs from slerp between the keys
  };
  const std::vector<Case> cases = {
      {{"--method", "nlerp"}, false},  // same path, other timing: too close to slerp to assert on
      {{"--method", "sclerp"}, true},  // screw: translation coupled to the rotation
      {{"--method", "dlb"}, true},
      {{"--method", "squad"}, true},
      {{"--method", "bezier"}, true},
      {{"--method", "bspline"}, true},
      {{"--method", "bspline", "--order", "6"}, true},
      {{"--method", "bspline", "--coupling", "dq"}, true},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    std::string label;
    for (const std::string& a : cases[c].args) label += a + " ";
    const std::vector<std::string> frames =
        renderBent(dir, traj, "m" + std::to_string(c), cases[c].args);
    ASSERT_EQ(frames.size(), slerp.size());
    for (std::size_t k = 0; k < frames.size(); ++k) {
      if (k % 4 == 0) {
        EXPECT_EQ(frames[k], slerp[k]) << label << "frame " << k << " is at a key time";
      } else if (cases[c].curved) {
        EXPECT_NE(frames[k], slerp[k]) << label << "frame " << k << " lies between keys";
      }
    }
  }
}

TEST(CliRender, BsplineFramesShowThePosesOfDqposeInterp) {
  // The renderer evaluates the same curve as `dqpose interp` (one dispatcher): the bspline
  // resampled at the frame times by `dqpose interp`, rendered with slerp (every frame then sits
  // on a key), gives the same files as rendering the bspline directly.
  test::ScratchDir dir;
  const std::string traj = dir.write("bent.tum", bentTrajectory());
  const std::string resampled = dir.file("resampled.tum");
  const std::vector<std::string> curve = {"--method", "bspline",    "--order",
                                          "5",        "--coupling", "dq"};
  const test::RunResult r =
      test::runDqpose(plus({"interp", traj, "--rate", "8", "--quiet", "-o", resampled}, curve));
  ASSERT_EQ(r.exit_code, 0) << r;
  const std::vector<std::string> direct = renderBent(dir, traj, "direct", curve);
  const std::vector<std::string> via_interp =
      renderBent(dir, resampled, "via_interp", {"--method", "slerp"});
  for (std::size_t k = 0; k < direct.size(); ++k)
    EXPECT_EQ(direct[k], via_interp[k]) << "frame " << k;
}

TEST(CliRender, CameraBehindEverythingWritesEmptyFramesAndWarns) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  std::vector<std::string> args = baseArgs(traj, dir.file("f_%d.png"));
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--camera") args[i + 1] = "0,0,4,0,0,0,1";  // body at z = 0 is behind it
  }
  args.erase(std::find(args.begin(), args.end(), "--quiet"));
  const test::RunResult r = test::runDqpose(args);
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.err, HasSubstr("warning: nothing is visible")) << r;
  EXPECT_TRUE(std::filesystem::exists(dir.file("f_6.png")));
  // Not a terminal: no progress output beyond that warning.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r;
}

/// `args` with the value after "-o" replaced by `out`.
std::vector<std::string> withOutput(std::vector<std::string> args, const std::string& out) {
  *(std::find(args.begin(), args.end(), "-o") + 1) = out;
  return args;
}

/// Arguments of a small sphere view of `trajectories` to `out`.
std::vector<std::string> sphereArgs(const std::vector<std::string>& trajectories,
                                    const std::string& out) {
  std::vector<std::string> a = {"render", "--sphere"};
  for (const std::string& t : trajectories) a.insert(a.end(), {"--trajectory", t});
  a.insert(a.end(), {"--size", "120x90", "--spp", "2", "--quiet", "-o", out});
  return a;
}

TEST(CliRenderSphere, DefaultsGiveOneRgbaPngOfTheDefaultSize) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", bentTrajectory());
  const test::RunResult r =
      test::runDqpose({"render", "--sphere", "--trajectory", traj, "-o", dir.file("out/s.png")});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.err, "");
  PngHeader h;
  ASSERT_TRUE(pngHeader(dir.file("out/s.png"), h));
  EXPECT_EQ(h.width, 560u);
  EXPECT_EQ(h.height, 440u);
  EXPECT_EQ(h.colour_type, 6);
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"out", "traj.tum"}));
}

TEST(CliRenderSphere, SignFlipsInTheInputDoNotChangeThePicture) {
  test::ScratchDir dir;
  const std::string flipped = dir.write("flipped.tum", contractTrajectory(0.0, true));
  const std::string plain = dir.write("plain.tum", contractTrajectory(0.0, false));
  for (const char* method : {"nlerp", "squad", "bspline"}) {
    std::vector<std::string> a = sphereArgs({flipped}, dir.file("a.png")),
                             b = sphereArgs({plain}, dir.file("b.png"));
    a.insert(a.end(), {"--method", method});
    b.insert(b.end(), {"--method", method});
    ASSERT_EQ(test::runDqpose(a).exit_code, 0) << method;
    ASSERT_EQ(test::runDqpose(b).exit_code, 0) << method;
    EXPECT_EQ(readBytes(dir.file("a.png")), readBytes(dir.file("b.png"))) << method;
  }
}

TEST(CliRenderSphere, SeveralTrajectoriesAndMethodsInOnePicture) {
  test::ScratchDir dir;
  const std::string a = dir.write("a.tum", bentTrajectory());
  const std::string b = dir.write("b.tum", contractTrajectory(0.25));
  std::vector<std::string> args = sphereArgs({a, b}, dir.file("two.png"));
  args.insert(args.end(), {"--method", "slerp,bspline", "--order", "5", "--axes", "x,z",
                           "--tick-interval", "0.25", "--label", "a slerp", "--label", "a bspline",
                           "--label", "b slerp", "--label", "b bspline"});
  test::RunResult r = test::runDqpose(args);
  ASSERT_EQ(r.exit_code, 0) << r;
  // Labels must match the curves: 2 trajectories x 2 methods.
  args.resize(args.size() - 2);
  r = test::runDqpose(args);
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr("--label given 3 times for 4 curves"));
  // Different pictures for different choices; the same for the same.
  std::vector<std::string> one = sphereArgs({a}, dir.file("one.png"));
  ASSERT_EQ(test::runDqpose(one).exit_code, 0);
  ASSERT_EQ(test::runDqpose(sphereArgs({a}, dir.file("again.png"))).exit_code, 0);
  EXPECT_EQ(readBytes(dir.file("one.png")), readBytes(dir.file("again.png")));
  EXPECT_NE(readBytes(dir.file("one.png")), readBytes(dir.file("two.png")));
  one = plus(withOutput(one, dir.file("zoom.png")),
             {"--zoom", "--sphere-style", "wireframe", "--no-legend"});
  ASSERT_EQ(test::runDqpose(one).exit_code, 0);
  EXPECT_NE(readBytes(dir.file("one.png")), readBytes(dir.file("zoom.png")));
}

TEST(CliRenderSphere, ATrajectoryOutsideTheWindowIsSkippedWithAWarning) {
  test::ScratchDir dir;
  const std::string a = dir.write("a.tum", contractTrajectory(0.0));
  const std::string late = dir.write("late.tum", contractTrajectory(100.0));
  std::vector<std::string> args = sphereArgs({a, late}, dir.file("s.png"));
  args.erase(std::find(args.begin(), args.end(), "--quiet"));
  args.insert(args.end(), {"--end", "1.5"});
  const test::RunResult r = test::runDqpose(args);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.err, HasSubstr("warning: curve 'late.tum' lies outside the time window")) << r;
}

TEST(CliRenderSphere, UsageErrorsExitTwoAndWriteNothing) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", contractTrajectory());
  const std::string out = dir.file("out/s.png");
  const std::vector<std::vector<std::string>> cases = {
      plus(sphereArgs({traj}, out), {"--mesh", kMesh}),
      plus(sphereArgs({traj}, out), {"--strobe", "4"}),
      plus(sphereArgs({traj}, out), {"--ghosts", "2"}),
      plus(sphereArgs({traj}, out), {"--frames", "0:1"}),
      plus(sphereArgs({traj}, out), {"--axes", "w"}),
      plus(sphereArgs({traj}, out), {"--sphere-style", "glass"}),
      plus(sphereArgs({traj}, out), {"--tick-interval", "-1"}),
      plus(sphereArgs({traj}, out), {"--method", "slerp,cubic"}),
      plus(sphereArgs({traj}, out), {"--method", "slerp,squad", "--order", "5"}),
      {"render", "--trajectory", traj, "--axes", "x", "-o", out},
      {"render", "--trajectory", traj, "--zoom", "-o", out},
      plus(baseArgs(traj, out), {"--method", "slerp,nlerp"}),
      plus(baseArgs(traj, out), {"--trajectory", traj}),
      plus(baseArgs(traj, out), {"--strobe", "3", "--motion-blur", "0.5"}),
      plus(baseArgs(traj, out), {"--strobe", "0"}),
  };
  for (const auto& args : cases) {
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << r;
  }
}

TEST(CliRenderSphere, InputErrorsExitOneWithFileAndLine) {
  test::ScratchDir dir;
  const std::string good = dir.write("good.tum", contractTrajectory());
  const std::string bad = dir.write("bad.tum", "0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 nan\n");
  const std::string out = dir.file("out/s.png");
  for (const auto& args : {sphereArgs({good, bad}, out),
                           plus(sphereArgs({good}, out), {"--start", "2", "--end", "1"})}) {
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << r;
  }
  EXPECT_THAT(test::runDqpose(sphereArgs({good, bad}, out)).err, HasSubstr(bad + ":2"));
}

TEST(CliRenderStrobe, OneImageOfTheBodyAtNPoses) {
  test::ScratchDir dir;
  const std::string traj = dir.write("traj.tum", bentTrajectory());
  std::vector<std::string> args = baseArgs(traj, dir.file("out/strobe.png"));
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--camera") args[i + 1] = "0,0,-5,0,0,0,1";
  }
  args.insert(args.end(), {"--strobe", "6", "--draw-trajectory", "--scale", "0.4"});
  test::RunResult r = test::runDqpose(args);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"out", "traj.tum"}));
  PngHeader h;
  ASSERT_TRUE(pngHeader(dir.file("out/strobe.png"), h));
  EXPECT_EQ(h.width, 96u);
  // With a frame number in the pattern: frame 0 only, the same picture.
  r = test::runDqpose(withOutput(args, dir.file("numbered/f_%03d.png")));
  ASSERT_EQ(r.exit_code, 0) << r;
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("numbered")))
    names.push_back(e.path().filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{"f_000.png"}));
  EXPECT_EQ(readBytes(dir.file("numbered/f_000.png")), readBytes(dir.file("out/strobe.png")));
  // Another method moves the in-between copies.
  ASSERT_EQ(test::runDqpose(plus(withOutput(args, dir.file("squad.png")), {"--method", "squad"}))
                .exit_code,
            0);
  EXPECT_NE(readBytes(dir.file("squad.png")), readBytes(dir.file("out/strobe.png")));
}

}  // namespace
