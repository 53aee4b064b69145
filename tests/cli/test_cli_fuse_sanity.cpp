// `dqpose fuse` refuses a fit that contradicts its inputs (fusion/fit/fit_sanity.h; issue 12,
// defect 3): a wrong extrinsic given by --calibration, and an IMU log of another recording, both
// past every input check, each exit 1 with one line naming the contradiction and no -o or
// --report left; the same rig with the right inputs fuses (exit 0).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/fit_synthetic.h"
#include "fusion/io/calibration_file.h"
#include "fusion/io/pose_log.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

/// 6 s of 50 Hz poses and a 200 Hz IMU 40 deg / 7 cm off the marker, in a scratch folder.
struct SanityRig {
  test::ScratchDir dir;
  test::fit::Recording rec;
  std::string poses, imu;
  SanityRig() {
    test::fit::RecordingSpec spec;
    spec.duration_s = 6.0;
    spec.pose_hz = 50.0;
    rec = test::fit::makeRecording(spec);
    poses = dir.file("poses.tum");
    fusion::writeTum(poses, rec.poses);
    imu = dir.write("imu.csv", test::fit::formatImuCsv(rec.imu));
  }
  /// A --calibration file with the recording's extrinsic, its rotation turned by `turn` [rad] about
  /// z.
  std::string calibration(const std::string& name, double turn) const {
    fusion::calib::Calibration c;
    c.marker_R_imu = rec.truth.marker_R_imu * dq::quatExp(Eigen::Vector3d(0.0, 0.0, turn));
    c.marker_p_imu = rec.truth.marker_p_imu;
    const std::string path = dir.file(name);
    fusion::writeCalibrationFile(path, c);
    return path;
  }
  test::RunResult fuse(const std::string& imu_file, const std::string& cal) const {
    return test::runDqpose({"fuse", "--poses", poses, "--imu", imu_file, "--calibration", cal,
                            "--rate", "20", "-o", dir.file("fused.tum"), "--report",
                            dir.file("report.json"), "--quiet"});
  }
  void expectNoOutput() const {
    for (const char* f : {"fused.tum", "report.json"})
      EXPECT_FALSE(std::filesystem::exists(dir.file(f))) << f;
  }
};

}  // namespace

TEST(CliFuseSanity, RightInputsFuseAndContradictingOnesAreRefused) {
  const SanityRig rig;
  const test::RunResult good = rig.fuse(rig.imu, rig.calibration("right.yaml", 0.0));
  ASSERT_EQ(good.exit_code, 0) << good;
  std::filesystem::remove(rig.dir.file("fused.tum"));
  std::filesystem::remove(rig.dir.file("report.json"));

  const test::RunResult wrong = rig.fuse(rig.imu, rig.calibration("wrong.yaml", M_PI / 2));
  EXPECT_EQ(wrong.exit_code, 1) << wrong;
  EXPECT_THAT(wrong.err, StartsWith("dqpose: error: the fit contradicts its inputs")) << wrong;
  EXPECT_THAT(wrong.err, HasSubstr(rig.imu)) << wrong;
  EXPECT_EQ(std::count(wrong.err.begin(), wrong.err.end(), '\n'), 1) << wrong;
  rig.expectNoOutput();

  test::fit::RecordingSpec other;
  other.duration_s = 6.0;
  other.seed = 99;
  const std::string other_imu =
      rig.dir.write("other.csv", test::fit::formatImuCsv(test::fit::makeRecording(other).imu));
  const test::RunResult mixed = rig.fuse(other_imu, rig.calibration("right2.yaml", 0.0));
  EXPECT_EQ(mixed.exit_code, 1) << mixed;
  EXPECT_THAT(mixed.err, HasSubstr("other.csv")) << mixed;
  rig.expectNoOutput();
}
