// Golden images of a fused trajectory (issue 13): the demo's data (tools/demo.sh) on a short,
// fixed window, so that a regression in `dqpose fuse` shows up in a picture. Deterministic
// inputs, made here from the bundled recording (tests/data/mocap2gt/real, MoCap2GT, Apache-2.0):
//  - raw: every 10th motion-capture row (30 Hz) with 28 s <= t <= 34 s, as the demo thins it;
//  - the real IMU rows of the same window (IMU clock = mocap clock + the authors' offset);
//  - fused: `dqpose fuse` of both with the authors' extrinsic and time offset (as the demo),
//    sampled at the 300 Hz motion-capture times of 29..33 s (a stretch with 2.6 m of motion);
// then `dqpose render --sphere` of raw vs fused over 29..33 s, one zoomed panel per body axis,
// and `dqpose render --strobe 12` of spot along the fused trajectory. Everything runs through
// the command line, as a user would.
// The fitter is still being tuned: when it changes on purpose, regenerate the references with
//   DQPOSE_UPDATE_GOLDEN=1 build/bin/render_tests --gtest_filter='GoldenFused*'
// and look at tests/data/golden/fused_*.png before committing them.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "golden_compare.h"
#include "render_testing.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

// The authors' calibration (tests/data/mocap2gt/real/mocap2gt_calib.yaml), as tools/demo.sh passes
// it.
const char* const kExtrinsic =
    "--extrinsic=-0.007117477,0.044528666,-0.048920956,0.579779597,-0.415983546,0.445214733,-0."
    "540922499";
const char* const kTimeOffset = "1034771.506637179";
constexpr double kTimeOffsetS = 1034771.506637179;

/// The lines of `path` whose first field (a number, times `scale`) lies in [t0, t1]; with
/// `every` > 1 only every every-th of them (the first, then every every-th after it).
std::string sliceLines(const std::string& path, double t0, double t1, double scale, int every) {
  std::ifstream in(path);
  std::string line, out;
  long index = 0;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    double t = 0;
    if (!(fields >> t)) continue;
    t *= scale;
    if (t < t0 || t > t1) continue;
    if (index++ % every == 0) out += line + "\n";
  }
  return out;
}

TEST(GoldenFused, RawVersusFusedSphereViewAndStrobe) {
  const std::string data = test::dataDir() + "/mocap2gt/real";
  const test::ScratchDir dir;
  const std::string raw =
      dir.write("mocap_30hz.tum", sliceLines(data + "/mocap_data.txt", 28, 34, 1.0, 10));
  const std::string at =
      dir.write("times_300hz.tum", sliceLines(data + "/mocap_data.txt", 29, 33, 1.0, 1));
  const std::string imu = dir.write(
      "imu.csv", sliceLines(data + "/imu_data.txt", 28 + kTimeOffsetS, 34 + kTimeOffsetS, 1e-9, 1));
  const std::string fused = dir.file("fused.tum");
  test::RunResult r =
      test::runDqpose({"fuse", "--poses", raw, "--imu", imu, kExtrinsic, "--time-offset",
                       kTimeOffset, "--at", at, "--quiet", "-o", fused});
  ASSERT_EQ(r.exit_code, 0) << r;

  const std::string sphere = dir.file("fused_sphere.png");
  r = test::runDqpose({"render",
                       "--sphere",
                       "--trajectory",
                       raw,
                       "--trajectory",
                       fused,
                       "--label",
                       "motion capture, 30 Hz",
                       "--label",
                       "fused with the IMU",
                       "--start",
                       "29",
                       "--end",
                       "33",
                       "--zoom",
                       "--size",
                       "720x240",
                       "--spp",
                       "8",
                       "--quiet",
                       "-o",
                       sphere});
  ASSERT_EQ(r.exit_code, 0) << r;
  test::expectFileMatchesGolden("fused_sphere", sphere);

  const std::string strobe = dir.file("fused_strobe.png");
  r = test::runDqpose({"render",
                       "--trajectory",
                       fused,
                       "--mesh",
                       test::spotPath(),
                       "--scale",
                       "0.12",
                       "--strobe",
                       "12",
                       "--draw-trajectory",
                       "--path-radius",
                       "0.005",
                       "--start",
                       "29",
                       "--end",
                       "33",
                       "--size",
                       "400x240",
                       "--fov",
                       "32",
                       "--look-at=1.4,0.5,2.3,-0.48,0.35,1.37,0,0,1",
                       "--spp",
                       "4",
                       "--background",
                       "1,1,1",
                       "--quiet",
                       "-o",
                       strobe});
  ASSERT_EQ(r.exit_code, 0) << r;
  test::expectFileMatchesGolden("fused_strobe", strobe);
}

}  // namespace
