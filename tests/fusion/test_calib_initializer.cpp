// The whole initializer (fusion/calib/initializer.h) on synthetic recordings: from nothing to
// the truth, given parameters kept, observability decisions, unit detection and every failure
// with its message.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "dq/exp_log.h"
#include "fusion/calib/initializer.h"
#include "fusion/calib_testing.h"
#include "fusion/input_error_testing.h"
#include "fusion/io/calibration_file.h"

using namespace dqpose;

namespace {

using fusion::calib::Calibration;
using fusion::calib::initializeCalibration;
using fusion::calib::InitializerOptions;
using fusion::calib::InitializerResult;
using test::inputErrorMessage;
using test::calib::angleBetween;
using test::calib::directionAngle;
using test::calib::makeRecording;
using test::calib::Recording;
using test::calib::RecordingSpec;

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::string notes(const Calibration& c) {
  std::string s;
  for (const std::string& n : c.notes) s += n + "\n";
  return s;
}

/// A realistic synthetic rig: 100 Hz poses with 0.5 mm / 1 mrad noise, a 400 Hz IMU with
/// sheet-like noise, the IMU on a device clock (offset ~ -1.4e18 ns), a 40-degree extrinsic.
RecordingSpec realisticSpec() {
  RecordingSpec s;
  s.duration_s = 40.0;
  s.knot_dt_s = 0.05;
  s.imu_period_ns = 2'500'000;
  s.rot_sigma = 1e-3;
  s.pos_sigma = 5e-4;
  s.gyro_sigma = 0.005;
  s.accel_sigma = 0.05;
  s.offset_ns = -test::fit::kOrigin + 987'654'321'987;
  return s;
}

TEST(CalibInitializer, FromNothingToTheTruth) {
  const Recording r = makeRecording(realisticSpec());
  const InitializerResult res = initializeCalibration(r.poses, r.imu, InitializerOptions{});
  const Calibration& c = res.calibration;
  EXPECT_TRUE(c.observable.time_offset && c.observable.extrinsic_rotation &&
              c.observable.lever_arm && c.observable.gravity && c.observable.gyro_bias &&
              c.observable.accel_bias)
      << notes(c);
  EXPECT_EQ(c.estimated, fusion::calib::ParameterSet::all());
  EXPECT_NEAR(static_cast<double>(c.time_offset_ns - r.offset_ns) * 1e-9, 0.0, 5e-5);
  EXPECT_LT(angleBetween(c.marker_R_imu, r.truth.marker_R_imu), 0.05 / 57.3);
  EXPECT_LT((c.marker_p_imu - r.truth.marker_p_imu).norm(), 1e-3);
  EXPECT_LT(directionAngle(c.gravity_world, r.truth.gravity), 0.05 / 57.3);
  EXPECT_LT((c.gyro_bias - r.truth.gyro_bias).norm(), 1e-3);
  EXPECT_LT((c.accel_bias - r.truth.accel_bias).norm(), 0.02);
  ASSERT_TRUE(c.std_dev.time_offset_s && c.std_dev.rotation_rad && c.std_dev.translation_m &&
              c.std_dev.gravity_direction_rad && c.std_dev.gyro_bias_rad_s &&
              c.std_dev.accel_bias_m_s2);
  EXPECT_LT(std::abs(static_cast<double>(c.time_offset_ns - r.offset_ns) * 1e-9),
            5.0 * *c.std_dev.time_offset_s);
  EXPECT_TRUE(c.notes.empty()) << notes(c);
  EXPECT_TRUE(res.searched);
  EXPECT_LT(res.cpu_seconds, 2.0);
  const std::string summary = fusion::calib::formatInitializerSummary(res);
  EXPECT_TRUE(has(summary, "time offset")) << summary;
  EXPECT_FALSE(has(summary, "NOT observable")) << summary;
}

TEST(CalibInitializer, GivenParametersAreKeptExactly) {
  const Recording r = makeRecording(realisticSpec());
  InitializerOptions o;
  o.prior.time_offset_ns = r.offset_ns + 1'000'000;  // 1 ms off, but given
  o.prior.marker_R_imu = dq::quatExp(Eigen::Vector3d(0.31, -0.5, 0.4));
  o.prior.gravity_world = r.truth.gravity;
  o.estimate.time_offset = false;
  o.estimate.extrinsic_rotation = false;
  o.estimate.gravity = false;
  const Calibration c = initializeCalibration(r.poses, r.imu, o).calibration;
  EXPECT_EQ(c.time_offset_ns, o.prior.time_offset_ns);
  EXPECT_EQ(c.marker_R_imu.coeffs(), o.prior.marker_R_imu.coeffs());
  EXPECT_EQ(c.gravity_world, r.truth.gravity);
  EXPECT_FALSE(c.estimated.time_offset || c.estimated.extrinsic_rotation || c.estimated.gravity);
  EXPECT_FALSE(c.observable.time_offset || c.observable.extrinsic_rotation || c.observable.gravity);
  EXPECT_TRUE(c.estimated.lever_arm && c.observable.lever_arm) << notes(c);
  EXPECT_FALSE(c.std_dev.time_offset_s || c.std_dev.rotation_rad ||
               c.std_dev.gravity_direction_rad);
  // The lever arm absorbs some of the given errors but stays close.
  EXPECT_LT((c.marker_p_imu - r.truth.marker_p_imu).norm(), 0.01);
}

TEST(CalibInitializer, GyroInDegreesPerSecond) {
  Recording r = makeRecording(realisticSpec());
  for (Eigen::Vector3d& w : r.imu.gyro) w *= 180.0 / M_PI;
  const std::string m =
      inputErrorMessage([&] { initializeCalibration(r.poses, r.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "imu.csv: the gyro looks like it is in deg/s, not rad/s")) << m;
  EXPECT_TRUE(has(m, "57.")) << m;
  EXPECT_TRUE(has(m, "multiply it by pi/180")) << m;
  InitializerOptions o;
  o.convert_units = true;
  const InitializerResult res = initializeCalibration(r.poses, r.imu, o);
  EXPECT_DOUBLE_EQ(res.gyro_scale, M_PI / 180.0);
  EXPECT_TRUE(has(notes(res.calibration), "converted (x pi/180)")) << notes(res.calibration);
  EXPECT_LT(angleBetween(res.calibration.marker_R_imu, r.truth.marker_R_imu), 1e-3);
  EXPECT_LT((res.calibration.gyro_bias - r.truth.gyro_bias).norm(), 1e-3);
}

TEST(CalibInitializer, AccelerometerInG) {
  Recording r = makeRecording(realisticSpec());
  for (Eigen::Vector3d& a : r.imu.accel) a /= 9.80665;
  const std::string m =
      inputErrorMessage([&] { initializeCalibration(r.poses, r.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "imu.csv: the accelerometer looks like it is in g, not m/s^2")) << m;
  EXPECT_TRUE(has(m, "multiply it by 9.80665")) << m;
  InitializerOptions o;
  o.convert_units = true;
  const InitializerResult res = initializeCalibration(r.poses, r.imu, o);
  EXPECT_DOUBLE_EQ(res.accel_scale, 9.80665);
  EXPECT_LT((res.calibration.marker_p_imu - r.truth.marker_p_imu).norm(), 2e-3);
}

TEST(CalibInitializer, AccelerometerNeitherGNorMetresPerSecondSquared) {
  Recording r = makeRecording(realisticSpec());
  for (Eigen::Vector3d& a : r.imu.accel) a *= 100.0;
  const std::string m =
      inputErrorMessage([&] { initializeCalibration(r.poses, r.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "neither about 9.81 (m/s^2) nor about 1 (g)")) << m;
}

TEST(CalibInitializer, PositionsInMillimetres) {
  Recording r = makeRecording(realisticSpec());
  for (Eigen::Vector3d& p : r.poses.position) p *= 1000.0;
  const std::string m =
      inputErrorMessage([&] { initializeCalibration(r.poses, r.imu, InitializerOptions{}); });
  EXPECT_TRUE(
      has(m, "poses.tum and imu.csv: the accelerometer does not match the poses' acceleration"))
      << m;
  EXPECT_TRUE(has(m, "are the positions in metres (not mm or cm)")) << m;
}

TEST(CalibInitializer, GyroOfTheWrongScale) {
  Recording r = makeRecording(realisticSpec());
  for (Eigen::Vector3d& w : r.imu.gyro) w *= 3.0;
  const std::string m =
      inputErrorMessage([&] { initializeCalibration(r.poses, r.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "the gyro's rates are 3")) << m;
  EXPECT_TRUE(has(m, "expected 1 for rad/s")) << m;
}

TEST(CalibInitializer, NoRotationIsRefusedWhenTheOffsetIsWanted) {
  RecordingSpec spec = realisticSpec();
  spec.rot_step = 0.0;
  const Recording r = makeRecording(spec);
  const std::string m =
      inputErrorMessage([&] { initializeCalibration(r.poses, r.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "poses.tum and imu.csv: no rotation (degenerate motion)")) << m;
  EXPECT_TRUE(has(m, "rotate the rig about at least two axes, or give them")) << m;
}

TEST(CalibInitializer, NoRotationWithAGivenOffsetKeepsPriorsAndSaysWhy) {
  RecordingSpec spec = realisticSpec();
  spec.rot_step = 0.0;
  const Recording r = makeRecording(spec);
  InitializerOptions o;
  o.prior.time_offset_ns = r.offset_ns;
  o.estimate.time_offset = false;
  const Calibration c = initializeCalibration(r.poses, r.imu, o).calibration;
  EXPECT_FALSE(c.observable.extrinsic_rotation);
  EXPECT_FALSE(c.observable.lever_arm);
  EXPECT_FALSE(c.observable.gravity);
  EXPECT_EQ(c.marker_R_imu.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_EQ(c.marker_p_imu, Eigen::Vector3d::Zero());
  const std::string n = notes(c);
  EXPECT_TRUE(has(n, "extrinsic rotation not observable")) << n;
  EXPECT_TRUE(has(n, "need the extrinsic rotation")) << n;
  EXPECT_NO_THROW(fusion::formatCalibrationYaml(c));
}

TEST(CalibInitializer, NoRotationWithAGivenExtrinsicStillFindsGravity) {
  // Rotation and offset given: gravity and the accelerometer bias are confounded without
  // rotation, so the bias keeps its prior (0) and gravity is what the accelerometer says.
  RecordingSpec spec = realisticSpec();
  spec.rot_step = 0.0;
  test::fit::Truth truth = test::calib::defaultTruth(spec);
  truth.accel_bias.setZero();
  const Recording r = makeRecording(spec, truth);
  InitializerOptions o;
  o.prior.time_offset_ns = r.offset_ns;
  o.prior.marker_R_imu = truth.marker_R_imu;
  o.estimate.time_offset = false;
  o.estimate.extrinsic_rotation = false;
  const Calibration c = initializeCalibration(r.poses, r.imu, o).calibration;
  EXPECT_TRUE(c.observable.gravity) << notes(c);
  EXPECT_FALSE(c.observable.lever_arm);
  EXPECT_LT(directionAngle(c.gravity_world, truth.gravity), 1e-3);
  EXPECT_EQ(c.accel_bias, Eigen::Vector3d::Zero());
  EXPECT_TRUE(c.estimated.accel_bias);
  EXPECT_FALSE(c.observable.accel_bias);
  EXPECT_FALSE(c.std_dev.accel_bias_m_s2.has_value());
  const std::string n = notes(c);
  EXPECT_TRUE(has(n, "accelerometer bias not observable")) << n;
  EXPECT_TRUE(has(n, "lever arm not observable")) << n;
}

TEST(CalibInitializer, OneAxisRotationLeavesTheExtrinsicAtItsPrior) {
  const RecordingSpec spec = realisticSpec();
  const test::fit::Truth truth = test::calib::yawOnlyTruth(spec, 803);
  const Recording r = makeRecording(spec, truth);
  const Calibration c = initializeCalibration(r.poses, r.imu, InitializerOptions{}).calibration;
  EXPECT_TRUE(c.observable.time_offset) << notes(c);
  EXPECT_NEAR(static_cast<double>(c.time_offset_ns - r.offset_ns) * 1e-9, 0.0, 2e-4);
  EXPECT_FALSE(c.observable.extrinsic_rotation);
  EXPECT_FALSE(c.observable.lever_arm);
  EXPECT_FALSE(c.observable.gravity);
  EXPECT_TRUE(has(notes(c), "turn about at least two axes")) << notes(c);
  EXPECT_NO_THROW(fusion::formatCalibrationYaml(c));  // no undetermined (infinite) std is kept
}

TEST(CalibInitializer, DifferentRecordingsAndTooShortLogsAreRefused) {
  RecordingSpec spec = realisticSpec();
  const Recording a = makeRecording(spec);
  spec.seed = 77;
  const Recording b = makeRecording(spec);
  std::string m =
      inputErrorMessage([&] { initializeCalibration(a.poses, b.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "do not overlap in time at any offset")) << m;
  EXPECT_TRUE(has(m, "give the time offset if it is known")) << m;
  spec.duration_s = 3.0;
  const Recording c = makeRecording(spec);
  m = inputErrorMessage([&] { initializeCalibration(c.poses, c.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "needs at least 5.000 s of overlap")) << m;
  fusion::PoseLog few = a.poses;
  few.t_ns.resize(5);
  few.rotation.resize(5);
  few.position.resize(5);
  m = inputErrorMessage([&] { initializeCalibration(few, a.imu, InitializerOptions{}); });
  EXPECT_TRUE(has(m, "at least 10 poses and IMU samples")) << m;
}

}  // namespace
