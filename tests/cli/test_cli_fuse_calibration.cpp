// `dqpose fuse` with self-calibration (issue 10, part 2) and the IMU unit checks (issue 12,
// defect 3, input side), through the real binary:
//  - MoCap2GT simulated, from nothing (--estimate time-offset,extrinsic,gravity,biases): the
//    written calibration within the targets of the simulator's truth (0.1 ms, 1 mm,
//    0.05 deg, gravity 0.05 deg); the --report "calibration" object says the same; read back with
//    --calibration and written again it gives the same values (round trip);
//  - MoCap2GT real, from nothing, against the authors' calibration (1 mm, 0.1 deg, 0.5 ms);
//  - a yaw-only motion: rotation, lever arm and gravity unobservable, kept at their priors, a
//    warning on stderr, `observable: false` in the file;
//  - a Kalibr imu.yaml's noise densities become the fit's IMU noise;
//  - faults, each exit 1 with one clear line and no output file: a gyro in deg/s, an
//    accelerometer in g, gyro and accelerometer columns swapped (all without any calibration
//    asked), a 1000 rad/s and a 1e100 gyro sample and a 3000 m/s^2 accelerometer sample
//    (FILE:LINE),
//    --estimate time-drift, --estimate time-offset without an IMU, an unwritable --calibration-out
//    (before the work), and issue 10's failure modes from nothing: logs too short for the offset
//    search, no rotation (degenerate), logs of two different recordings (no offset matches).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/calib_testing.h"
#include "fusion/fit_synthetic.h"
#include "fusion/io/calibration_file.h"
#include "fusion/io/pose_log.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using fusion::calib::Calibration;
using test::calib::angleBetween;
using test::calib::directionAngle;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

constexpr double kDeg = M_PI / 180.0;

std::string mocapDir(const char* which) { return test::testDataDir() + "/mocap2gt/" + which + "/"; }

Calibration readCalibration(const std::string& path, double gravity = 9.81) {
  fusion::CalibrationReadOptions o;
  o.gravity_magnitude = gravity;
  return fusion::readCalibrationFile(path, o).calibration;
}

struct Errors {
  double offset_s, rotation_rad, lever_arm_m, gravity_rad;
};

Errors errorsAgainst(const Calibration& ref, const Calibration& c, const char* what) {
  const Errors e{static_cast<double>(c.time_offset_ns - ref.time_offset_ns) * 1e-9,
                 angleBetween(c.marker_R_imu, ref.marker_R_imu),
                 (c.marker_p_imu - ref.marker_p_imu).norm(),
                 directionAngle(c.gravity_world, ref.gravity_world)};
  std::printf("[%s] offset %+.4f ms, rotation %.4f deg, lever arm %.3f mm, gravity %.4f deg\n",
              what, e.offset_s * 1e3, e.rotation_rad / kDeg, e.lever_arm_m * 1e3,
              e.gravity_rad / kDeg);
  return e;
}

void expectAllObservable(const Calibration& c) {
  EXPECT_TRUE(c.estimated.time_offset && c.estimated.extrinsic_rotation && c.estimated.lever_arm &&
              c.estimated.gravity && c.estimated.gyro_bias && c.estimated.accel_bias);
  EXPECT_TRUE(c.observable.time_offset && c.observable.extrinsic_rotation &&
              c.observable.lever_arm && c.observable.gravity);
  EXPECT_TRUE(c.std_dev.time_offset_s && c.std_dev.rotation_rad && c.std_dev.translation_m &&
              c.std_dev.gravity_direction_rad);
  // fuse holds the initializer's offset and extrinsic and estimates gravity in the fit: the file
  // says whose standard deviations it holds.
  EXPECT_EQ(c.std_source, "initializer; gravity from the fit");
}

const std::vector<std::string> kFromNothing = {"--estimate",
                                               "time-offset,extrinsic,gravity,biases"};

/// `fuse` of a MoCap2GT recording from nothing, the calibration written to `cal`, then `extra`.
std::vector<std::string> fuseFromNothing(const std::string& data, const test::ScratchDir& dir,
                                         const std::string& cal,
                                         const std::vector<std::string>& extra) {
  std::vector<std::string> a = {"fuse",
                                "--poses",
                                data + "mocap_data.txt",
                                "--imu",
                                data + "imu_data.txt",
                                "--rate",
                                "10",
                                "-o",
                                dir.file("fused.tum"),
                                "--calibration-out",
                                cal};
  a.insert(a.end(), kFromNothing.begin(), kFromNothing.end());
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// fuseFromNothing of MoCap2GT `which`, the calibration in `dir`/cal.yaml: exit 0, all observable,
/// its errors against the recording's `reference` file.
Errors calibrateFromNothing(const char* which, const char* reference, const test::ScratchDir& dir,
                            const std::vector<std::string>& extra, Calibration* got,
                            test::RunResult* run) {
  const std::string data = mocapDir(which);
  *run = test::runDqpose(fuseFromNothing(data, dir, dir.file("cal.yaml"), extra));
  EXPECT_EQ(run->exit_code, 0) << *run;
  *got = readCalibration(dir.file("cal.yaml"));
  expectAllObservable(*got);
  return errorsAgainst(readCalibration(data + reference), *got, which);
}

TEST(CliFuseCalibration, SimulatedMocap2gtFromNothingAndRoundTrip) {
  const test::ScratchDir dir;
  const std::string data = mocapDir("simulated");
  const std::string cal = dir.file("cal.yaml"), report = dir.file("report.json");
  Calibration got;
  test::RunResult r;
  const Errors e = calibrateFromNothing("simulated", "simulator_config.yaml", dir,
                                        {"--gravity", "9.81", "--report", report}, &got, &r);
  EXPECT_THAT(r.err, HasSubstr("calibration initializer")) << r;
  EXPECT_THAT(r.err, Not(HasSubstr("warning"))) << r;
  EXPECT_LT(std::abs(e.offset_s), 1e-4);
  EXPECT_LT(e.rotation_rad, 0.05 * kDeg);
  EXPECT_LT(e.lever_arm_m, 1e-3);
  EXPECT_LT(e.gravity_rad, 0.05 * kDeg);
  // The report's "calibration" is the file's content (plus the exact ns).
  const nlohmann::json j = nlohmann::json::parse(test::slurp(report));
  ASSERT_TRUE(j.contains("calibration")) << j.dump(2);
  EXPECT_EQ(j["calibration"], fusion::calibrationJson(got));
  EXPECT_EQ(j["calibration"]["time_offset_ns"].get<std::int64_t>(), got.time_offset_ns);
  EXPECT_EQ(j["calibration"]["observable"]["lever_arm"], true);

  // Round trip: read back as the fixed values (nothing estimated), written again: the same values.
  const std::string cal2 = dir.file("cal2.yaml");
  const test::RunResult r2 = test::runDqpose(
      {"fuse", "--poses", data + "mocap_data.txt", "--imu", data + "imu_data.txt", "--rate", "10",
       "-o", dir.file("fused2.tum"), "--gravity", "9.81", "--knot-dt", "0.05", "--calibration", cal,
       "--estimate", "none", "--calibration-out", cal2});
  ASSERT_EQ(r2.exit_code, 0) << r2;
  // The file's tilted gravity and its biases are held fixed by the fit (no warning about them).
  EXPECT_THAT(r2.err, Not(HasSubstr("warning"))) << r2;
  const Calibration back = readCalibration(cal2);
  test::calib::expectSameValues(back, got);
  EXPECT_FALSE(back.estimated.time_offset || back.estimated.extrinsic_rotation ||
               back.estimated.lever_arm || back.estimated.gravity);
}

TEST(CliFuseCalibration, RealMocap2gtFromNothingAgreesWithTheAuthors) {
  const test::ScratchDir dir;
  Calibration got;
  test::RunResult r;
  const Errors e = calibrateFromNothing("real", "mocap2gt_calib.yaml", dir, {"--quiet"}, &got, &r);
  EXPECT_EQ(r.err, "");
  EXPECT_LT(std::abs(e.offset_s), 5e-4);
  EXPECT_LT(e.rotation_rad, 0.1 * kDeg);
  EXPECT_LT(e.lever_arm_m, 1e-3);
}

/// A 20 s recording (100 Hz poses, 200 Hz IMU) of a motion that turns about the vertical only.
test::calib::Recording yawOnlyRecording() {
  test::calib::RecordingSpec spec = test::calib::noisySpec(20.0);
  spec.offset_ns = 12'345'678;
  const test::fit::Truth truth = test::calib::yawOnlyTruth(spec, 403);
  return test::calib::makeRecording(spec, truth);
}

TEST(CliFuseCalibration, UnexcitedParametersKeepTheirPriorWithAWarning) {
  const test::ScratchDir dir;
  const test::calib::Recording rec = yawOnlyRecording();
  const std::string poses = dir.file("poses.tum"),
                    imu = dir.write("imu.csv", test::fit::formatImuCsv(rec.imu));
  fusion::writeTum(poses, rec.poses);
  const std::string cal = dir.file("cal.yaml");
  std::vector<std::string> args = {"fuse",
                                   "--poses",
                                   poses,
                                   "--imu",
                                   imu,
                                   "--rate",
                                   "10",
                                   "-o",
                                   dir.file("fused.tum"),
                                   "--calibration-out",
                                   cal,
                                   "--knot-dt",
                                   "0.05"};
  args.insert(args.end(), kFromNothing.begin(), kFromNothing.end());
  const test::RunResult r = test::runDqpose(args);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(
      r.err,
      HasSubstr("dqpose: warning: calibration: the extrinsic rotation, the lever arm, gravity"))
      << r;
  EXPECT_THAT(r.err, HasSubstr("not observable from this motion: kept at the prior")) << r;
  EXPECT_THAT(r.err, HasSubstr("turn about at least two axes")) << r;
  const Calibration c = readCalibration(cal);
  EXPECT_TRUE(c.observable.time_offset);
  EXPECT_NEAR(static_cast<double>(c.time_offset_ns - rec.offset_ns) * 1e-9, 0.0, 2e-4);
  EXPECT_TRUE(c.estimated.extrinsic_rotation && c.estimated.lever_arm && c.estimated.gravity);
  EXPECT_FALSE(c.observable.extrinsic_rotation || c.observable.lever_arm || c.observable.gravity);
  // The priors, exactly (the defaults: identity, zero, z up).
  EXPECT_EQ(c.marker_R_imu.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_EQ(c.marker_p_imu, Eigen::Vector3d::Zero());
  EXPECT_EQ(c.gravity_world, Eigen::Vector3d(0.0, 0.0, -9.81));
}

/// The fuse CLI test's 4 s synthetic rig (100 Hz poses, 200 Hz IMU), files in a scratch folder.
struct Rig {
  test::ScratchDir dir;
  test::fit::Truth truth = test::fit::makeTruth(4, 0.05, 4.0, 51);
  fusion::ImuLog imu_log;
  std::string poses;
  Rig() {
    poses = dir.file("poses.tum");
    fusion::writeTum(
        poses, test::fit::samplePoses(truth, test::fit::grid(10'000'000, 4'000'000'000), 0.3 * kDeg,
                                      1e-3, 52));
    imu_log =
        test::fit::sampleImu(truth, test::fit::grid(5'000'000, 4'000'000'000), 2e-3, 2e-2, 53);
  }
  std::string writeImu(const std::string& name, const fusion::ImuLog& log) const {
    return dir.write(name, test::fit::formatImuCsv(log));
  }
};

TEST(CliFuseCalibration, KalibrImuYamlNoiseBecomesTheFitsNoise) {
  const Rig rig;
  const std::string imu = rig.writeImu("imu.csv", rig.imu_log);
  const std::string yaml =
      rig.dir.write("imu.yaml",
                    "rostopic: /imu0\nupdate_rate: 200.0\naccelerometer_noise_density: 0.0015\n"
                    "accelerometer_random_walk: 0.0002\ngyroscope_noise_density: 0.00014\n"
                    "gyroscope_random_walk: 0.000004\n");
  const std::string report = rig.dir.file("report.json");
  const test::RunResult r = test::runDqpose({"fuse", "--poses", rig.poses, "--imu", imu, "--rate",
                                             "10", "-o", rig.dir.file("fused.tum"), "--calibration",
                                             yaml, "--report", report, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = nlohmann::json::parse(test::slurp(report));
  ASSERT_EQ(j["streams"][1]["kind"], "gyro");
  EXPECT_EQ(j["streams"][1]["estimated"], false);
  EXPECT_DOUBLE_EQ(j["streams"][1]["noise"]["density"].get<double>(), 0.00014);
  EXPECT_DOUBLE_EQ(j["streams"][2]["noise"]["density"].get<double>(), 0.0015);
  EXPECT_EQ(j["calibration"]["imu_noise"]["gyroscope_random_walk"], 0.000004);
  EXPECT_EQ(j["calibration"]["estimated"]["time_offset"], false);
}

struct FaultCase {
  std::string name;
  std::vector<std::string> extra;  // options beyond --poses/--imu/--rate/-o
  std::string message;
};

void expectRefused(const Rig& rig, const std::string& imu, const FaultCase& c) {
  SCOPED_TRACE(c.name);
  const std::string out = rig.dir.file("fused.tum"), report = rig.dir.file("report.json"),
                    cal = rig.dir.file("cal.yaml");
  std::vector<std::string> args = {"fuse", "--poses", rig.poses,  "--rate", "10",
                                   "-o",   out,       "--report", report};
  if (!imu.empty()) args.insert(args.end(), {"--imu", imu});
  args.insert(args.end(), c.extra.begin(), c.extra.end());
  const test::RunResult r = test::runDqpose(args);
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
  EXPECT_THAT(r.err, HasSubstr(c.message)) << r;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r;
  for (const std::string& f : {out, report, cal}) EXPECT_FALSE(std::filesystem::exists(f)) << f;
}

TEST(CliFuseCalibration, ImuUnitMistakesAreRefusedOnEveryFuse) {
  const Rig rig;
  fusion::ImuLog deg = rig.imu_log, in_g = rig.imu_log, swapped = rig.imu_log;
  for (std::size_t k = 0; k < deg.size(); ++k) {
    deg.gyro[k] *= 180.0 / M_PI;
    in_g.accel[k] /= 9.80665;
    std::swap(swapped.gyro[k], swapped.accel[k]);
  }
  const std::string deg_path = rig.writeImu("deg.csv", deg), g_path = rig.writeImu("g.csv", in_g),
                    swapped_path = rig.writeImu("swapped.csv", swapped);
  expectRefused(rig, deg_path,
                {"deg/s", {}, deg_path + ": the gyro looks like it is in deg/s, not rad/s"});
  expectRefused(rig, deg_path,
                {"deg/s, calibrating", kFromNothing, "the gyro looks like it is in deg/s"});
  expectRefused(rig, g_path,
                {"g", {}, g_path + ": the accelerometer looks like it is in g, not m/s^2"});
  expectRefused(
      rig, swapped_path,
      {"swapped", {}, swapped_path + ": the gyro and accelerometer columns look swapped"});
}

TEST(CliFuseCalibration, ImpossibleImuSamplesAreRefusedAtTheirLine) {
  const Rig rig;
  fusion::ImuLog fast = rig.imu_log, huge = rig.imu_log, shock = rig.imu_log;
  fast.gyro[100].y() = 1000.0;  // file line 102 (a header line first)
  huge.gyro[200].x() = 1e100;
  shock.accel[300].z() = -3000.0;
  const std::string fast_path = rig.writeImu("fast.csv", fast),
                    huge_path = rig.writeImu("huge.csv", huge),
                    shock_path = rig.writeImu("shock.csv", shock);
  expectRefused(rig, fast_path,
                {"1000 rad/s", {}, fast_path + ":102: column 3 (wy): 1000 rad/s is beyond"});
  expectRefused(rig, huge_path, {"1e100", {}, huge_path + ":202: column 2 (wx)"});
  expectRefused(rig, shock_path,
                {"3000 m/s^2", {}, shock_path + ":302: column 7 (az): -3000 m/s^2 is beyond"});
}

TEST(CliFuseCalibration, CalibrationOptionsFailClearlyAndEarly) {
  const Rig rig;
  const std::string imu = rig.writeImu("imu.csv", rig.imu_log);
  expectRefused(rig, imu,
                {"time-drift",
                 {"--estimate", "time-offset,time-drift"},
                 "--estimate time-drift: not supported yet"});
  expectRefused(rig, "",
                {"no IMU", {"--estimate", "time-offset"}, "--estimate time-offset needs an IMU"});
  expectRefused(rig, "",
                {"no IMU, out",
                 {"--calibration-out", rig.dir.file("cal.yaml")},
                 "--calibration-out needs an IMU"});
  expectRefused(rig, imu,
                {"missing file", {"--calibration", rig.dir.file("missing.yaml")}, "missing.yaml"});
  // 4 s of data: too short to search a time offset (needs 5 s of overlap).
  expectRefused(rig, imu, {"too short", kFromNothing, "needs at least 5.000 s of overlap"});
  // An unwritable --calibration-out fails before the work (no fit summary, nothing written).
  const std::string nowhere = rig.dir.file("no/such/folder/cal.yaml");
  expectRefused(rig, imu,
                {"unwritable", {"--calibration-out", nowhere}, "no/such/folder/cal.yaml"});
}

TEST(CliFuseCalibration, DegenerateOrUnrelatedLogsAreRefusedFromNothing) {
  const test::ScratchDir dir;
  test::calib::RecordingSpec spec = test::calib::noisySpec(12.0);
  const test::calib::Recording a = test::calib::makeRecording(spec);
  spec.seed = 77;
  const test::calib::Recording b = test::calib::makeRecording(spec);
  spec.rot_step = 0.0;
  const test::calib::Recording still = test::calib::makeRecording(spec);
  const std::string poses_a = dir.file("a.tum"), poses_still = dir.file("still.tum");
  fusion::writeTum(poses_a, a.poses);
  fusion::writeTum(poses_still, still.poses);
  const std::string imu_b = dir.write("b.csv", test::fit::formatImuCsv(b.imu)),
                    imu_still = dir.write("still.csv", test::fit::formatImuCsv(still.imu));
  struct Case {
    std::string poses, imu, message;
  };
  const Case cases[] = {
      {poses_still, imu_still, "no rotation (degenerate motion)"},
      {poses_a, imu_b,
       "the logs do not overlap in time at any offset, or come from different recordings"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.message);
    std::vector<std::string> args = {"fuse",
                                     "--poses",
                                     c.poses,
                                     "--imu",
                                     c.imu,
                                     "--rate",
                                     "10",
                                     "-o",
                                     dir.file("fused.tum"),
                                     "--calibration-out",
                                     dir.file("cal.yaml")};
    args.insert(args.end(), kFromNothing.begin(), kFromNothing.end());
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: " + c.poses + " and " + c.imu + ": ")) << r;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << r;
    EXPECT_FALSE(std::filesystem::exists(dir.file("fused.tum")));
    EXPECT_FALSE(std::filesystem::exists(dir.file("cal.yaml")));
  }
}

}  // namespace
