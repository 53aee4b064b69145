// The calibration around `dqpose fuse` (fusion/calib/fuse_calibration.h) and the cheap IMU unit
// checks it runs on every fuse (sensor_units.h checkImuUnits, windowRateRms):
//  - windowRateRms: a constant rate is returned exactly (poses and gyro), a dropout window is
//    skipped, an empty range gives 0;
//  - checkImuUnits: a clean recording passes with a ratio ~1 (aligned at the given offset, and
//    over the whole logs when the offset is to be estimated); deg/s, g and swapped columns are
//    refused; a gyro 3x too large is a warning; a motion too slow to tell is not judged;
//  - parseEstimateList, prepareFuseCalibration (files, command-line precedence, noise from a
//    file, the fit's options from the initializer, gravity not estimated when unobservable),
//    reportWithCalibration.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "dq/exp_log.h"
#include "fusion/calib/fuse_calibration.h"
#include "fusion/calib/sensor_units.h"
#include "fusion/calib_testing.h"
#include "fusion/input_error_testing.h"
#include "fusion/io/calibration_file.h"
#include "fusion/io/input_error.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using namespace fusion::calib;

/// test::calib::noisySpec, offset 7 ms.
test::calib::RecordingSpec noisySpec(double duration_s) {
  test::calib::RecordingSpec s = test::calib::noisySpec(duration_s);
  s.offset_ns = 7'000'000;
  return s;
}

/// A 12 s recording with the default truth's extrinsic.
test::calib::Recording recording() { return test::calib::makeRecording(noisySpec(12.0)); }

template <typename F>
std::string messageOf(F&& f) {
  return test::inputErrorMessage(std::forward<F>(f));
}

TEST(CalibUnitCheck, WindowRateRmsOfAConstantRate) {
  fusion::PoseLog poses;
  fusion::ImuLog imu;
  const Eigen::Vector3d w(0.3, -0.5, 0.2);  // |w| = 0.616 rad/s
  for (int k = 0; k <= 1000; ++k) {
    const std::int64_t t = 1'000'000'000'000 + k * 10'000'000LL;
    poses.t_ns.push_back(t);
    poses.rotation.push_back(dq::quatExp(Eigen::Vector3d(w * (k * 0.01))));
    poses.position.push_back(Eigen::Vector3d::Zero());
    imu.t_ns.push_back(t);
    imu.gyro.push_back(w);
    imu.accel.push_back(Eigen::Vector3d(0, 0, 9.81));
  }
  const std::int64_t b = poses.t_ns.front(), e = poses.t_ns.back();
  EXPECT_NEAR(windowRateRms(poses, b, e, 0.1), w.norm(), 1e-12);
  EXPECT_NEAR(windowRateRms(imu, b, e, 0.1), w.norm(), 1e-12);
  EXPECT_NEAR(medianGyroNorm(imu), w.norm(), 1e-15);
  // Tiny and near-pi rates: 1e-8 rad/s, and 30 rad/s (3 rad per 0.1 s window, just under pi).
  for (const double scale : {1e-8 / w.norm(), 30.0 / w.norm()}) {
    fusion::PoseLog p = poses;
    for (int k = 0; k <= 1000; ++k)
      p.rotation[k] = dq::quatExp(Eigen::Vector3d(scale * w * (k * 0.01)));
    EXPECT_NEAR(windowRateRms(p, b, e, 0.1) / (scale * w.norm()), 1.0, 1e-9) << scale;
  }
  // Signs: q and -q rows give the same rates.
  fusion::PoseLog flipped = poses;
  for (std::size_t k = 0; k < flipped.size(); k += 3) flipped.rotation[k].coeffs() *= -1.0;
  EXPECT_NEAR(windowRateRms(flipped, b, e, 0.1), w.norm(), 1e-12);
  // A range with no full window, and an empty one.
  EXPECT_EQ(windowRateRms(poses, b, b + 50'000'000, 0.1), 0.0);
  EXPECT_EQ(windowRateRms(poses, e + 1, e + 2, 0.1), 0.0);
  // A dropout longer than two windows is skipped, not averaged over: rows 0..499, then 700..1000
  // rotated by a large extra angle that a window over the gap would see.
  fusion::PoseLog gap;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (k >= 500 && k < 700) continue;
    gap.t_ns.push_back(poses.t_ns[k]);
    gap.rotation.push_back(
        k >= 700 ? Eigen::Quaterniond(dq::quatExp(Eigen::Vector3d(0, 0, 2.0)) * poses.rotation[k])
                 : poses.rotation[k]);
    gap.position.push_back(Eigen::Vector3d::Zero());
  }
  EXPECT_NEAR(windowRateRms(gap, b, e, 0.1), w.norm(), 1e-9);
}

TEST(CalibUnitCheck, CleanRecordingPasses) {
  const test::calib::Recording r = recording();
  const ImuUnitCheck aligned = checkImuUnits(r.poses, r.imu, r.offset_ns, 9.81);
  EXPECT_TRUE(aligned.aligned);
  EXPECT_NEAR(aligned.rate_ratio, 1.0, 0.05);
  EXPECT_NEAR(aligned.accel_median, 9.81, 2.0);
  EXPECT_TRUE(aligned.warnings.empty());
  const ImuUnitCheck whole = checkImuUnits(r.poses, r.imu, std::nullopt, 9.81);
  EXPECT_FALSE(whole.aligned);
  EXPECT_NEAR(whole.rate_ratio, 1.0, 0.05);
}

TEST(CalibUnitCheck, UnitMistakesAreRefusedOrWarned) {
  const test::calib::Recording r = recording();
  fusion::ImuLog deg = scaledImu(r.imu, 180.0 / M_PI, 1.0),
                 in_g = scaledImu(r.imu, 1.0, 1.0 / 9.80665), triple = scaledImu(r.imu, 3.0, 1.0),
                 swapped = r.imu;
  for (std::size_t k = 0; k < swapped.size(); ++k) std::swap(swapped.gyro[k], swapped.accel[k]);
  EXPECT_THAT(messageOf([&] { checkImuUnits(r.poses, deg, r.offset_ns, 9.81); }),
              HasSubstr("the gyro looks like it is in deg/s, not rad/s: its rotation rate RMS is"));
  EXPECT_THAT(messageOf([&] { checkImuUnits(r.poses, deg, std::nullopt, 9.81); }),
              HasSubstr("(whole logs)"));
  EXPECT_THAT(messageOf([&] { checkImuUnits(r.poses, in_g, r.offset_ns, 9.81); }),
              HasSubstr("the accelerometer looks like it is in g, not m/s^2"));
  EXPECT_THAT(messageOf([&] { checkImuUnits(r.poses, swapped, r.offset_ns, 9.81); }),
              HasSubstr("the gyro and accelerometer columns look swapped"));
  const ImuUnitCheck t = checkImuUnits(r.poses, triple, r.offset_ns, 9.81);
  EXPECT_NEAR(t.rate_ratio, 3.0, 0.15);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_THAT(t.warnings[0], HasSubstr("the gyro does not match the poses' rotation"));
  // No rotation: the ratio cannot tell, nothing is said.
  test::calib::Recording still = r;
  for (auto& q : still.poses.rotation) q = Eigen::Quaterniond::Identity();
  for (auto& w : still.imu.gyro) w *= 1e-3;
  const ImuUnitCheck s = checkImuUnits(still.poses, still.imu, r.offset_ns, 9.81);
  EXPECT_EQ(s.rate_ratio, 0.0);
  EXPECT_TRUE(s.warnings.empty());
}

TEST(CalibFuseCalibration, EstimateList) {
  const EstimateList all =
      parseEstimateList(" biases, gravity ,time-offset,extrinsic,imu-intrinsics");
  EXPECT_TRUE(all.biases && all.gravity && all.time_offset && all.extrinsic && all.intrinsics);
  EXPECT_EQ(all.parameters(), ParameterSet::all());
  const EstimateList none = parseEstimateList("none");
  EXPECT_FALSE(none.biases || none.gravity || none.time_offset || none.extrinsic ||
               none.intrinsics);
  EXPECT_EQ(parseEstimateList("").parameters(), ParameterSet{});
  const ParameterSet ext = parseEstimateList("extrinsic").parameters();
  EXPECT_TRUE(ext.extrinsic_rotation && ext.lever_arm && !ext.time_offset && !ext.gravity &&
              !ext.gyro_bias);
  EXPECT_THROW(parseEstimateList("biases,wind"), UnknownEstimateItem);
  EXPECT_THAT(messageOf([] { parseEstimateList("time-drift"); }),
              HasSubstr("time-drift: not supported yet"));
  EXPECT_FALSE(all.time_drift);
}

TEST(CalibFuseCalibration, FilesAndCommandLineMakeTheStart) {
  const test::ScratchDir dir;
  const test::calib::Recording r = recording();
  Calibration file;
  file.time_offset_ns = 5'000'000;
  file.marker_p_imu = Eigen::Vector3d(0.01, 0.02, 0.03);
  file.imu_noise.gyroscope_noise_density = 2e-4;
  file.imu_noise.accelerometer_noise_density = 3e-3;
  const std::string yaml = dir.write("cal.yaml", fusion::formatCalibrationYaml(file));
  fusion::FitInputs in;
  in.streams.push_back({r.poses});
  in.imu = r.imu;
  FuseCalibrationRequest req;
  req.estimate = parseEstimateList("biases");
  req.calibration_files = {yaml};
  req.time_offset_given = true;  // --time-offset 7 ms overrides the file's 5 ms
  fusion::FitOptions o;
  o.time_offset_ns = r.offset_ns;
  o.imu_noise.accel = 1e-2;  // --imu-noise given: kept
  const FuseCalibration c = prepareFuseCalibration(in, req, &o);
  EXPECT_FALSE(c.initializer.has_value());
  EXPECT_EQ(o.time_offset_ns, r.offset_ns);
  EXPECT_EQ(o.marker_p_imu, file.marker_p_imu);
  EXPECT_EQ(o.imu_noise.gyro, 2e-4);
  EXPECT_EQ(o.imu_noise.accel, 1e-2);
  EXPECT_TRUE(o.estimate_biases);
  EXPECT_FALSE(o.estimate_gravity);
  EXPECT_EQ(c.calibration.estimated, ParameterSet{});
  const nlohmann::json j = nlohmann::json::parse(reportWithCalibration("{\"a\": 1}", c));
  EXPECT_EQ(j["a"], 1);
  EXPECT_EQ(j["calibration"]["time_offset_ns"], r.offset_ns);
  // Without an IMU: the report is left alone; calibration options are refused.
  fusion::FitInputs no_imu;
  no_imu.streams.push_back({r.poses});
  fusion::FitOptions o2;
  FuseCalibrationRequest plain;
  EXPECT_EQ(reportWithCalibration("{\"a\": 1}", prepareFuseCalibration(no_imu, plain, &o2)),
            "{\"a\": 1}");
  EXPECT_THAT(messageOf([&] { prepareFuseCalibration(no_imu, req, &o2); }),
              HasSubstr("--calibration needs an IMU"));
  FuseCalibrationRequest offset;
  offset.estimate = parseEstimateList("time-offset");
  EXPECT_THAT(messageOf([&] { prepareFuseCalibration(no_imu, offset, &o2); }),
              HasSubstr("--estimate time-offset needs an IMU"));
}

TEST(CalibFuseCalibration, InitializerResultGoesToTheFit) {
  const test::calib::Recording r = recording();
  fusion::FitInputs in;
  in.streams.push_back({r.poses});
  in.imu = r.imu;
  FuseCalibrationRequest req;
  req.estimate = parseEstimateList("time-offset,extrinsic,gravity,biases");
  fusion::FitOptions o;
  const FuseCalibration c = prepareFuseCalibration(in, req, &o);
  ASSERT_TRUE(c.initializer.has_value());
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
  EXPECT_THAT(c.summary, HasSubstr("calibration initializer"));
  EXPECT_EQ(o.time_offset_ns, c.calibration.time_offset_ns);
  EXPECT_NEAR(static_cast<double>(o.time_offset_ns - r.offset_ns) * 1e-9, 0.0, 2e-4);
  EXPECT_LT(test::calib::angleBetween(o.marker_R_imu, r.truth.marker_R_imu), 0.2 * M_PI / 180.0);
  EXPECT_LT((o.marker_p_imu - r.truth.marker_p_imu).norm(), 5e-3);
  EXPECT_TRUE(o.estimate_gravity && o.estimate_biases);
  // Refined in the fit from the initializer's values (the offset held: fuse_calibration.cpp); no
  // drift unless listed.
  EXPECT_FALSE(o.estimate_extrinsic_rotation || o.estimate_lever_arm || o.estimate_time_offset ||
               o.estimate_time_drift);
  ASSERT_TRUE(o.gravity_world.has_value() && o.gyro_bias.has_value());
  EXPECT_EQ(*o.gravity_world, c.calibration.gravity_world);
  EXPECT_EQ(*o.gyro_bias, c.calibration.gyro_bias);

  // Yaw only: rotation, lever arm and gravity unobservable, the fit does not estimate gravity.
  const test::calib::RecordingSpec spec = noisySpec(20.0);
  const test::calib::Recording yaw =
      test::calib::makeRecording(spec, test::calib::yawOnlyTruth(spec, 403));
  fusion::FitInputs yin;
  yin.streams.push_back({yaw.poses});
  yin.imu = yaw.imu;
  fusion::FitOptions yo;
  const FuseCalibration yc = prepareFuseCalibration(yin, req, &yo);
  ASSERT_EQ(yc.warnings.size(), 1u);
  EXPECT_THAT(
      yc.warnings[0],
      HasSubstr("the extrinsic rotation, the lever arm, gravity, the accelerometer bias not "
                "observable from this motion"));
  EXPECT_FALSE(yo.estimate_gravity);
  EXPECT_TRUE(yo.estimate_biases);
  // The unobservable ones stay constant blocks in the fit.
  EXPECT_FALSE(yo.estimate_extrinsic_rotation || yo.estimate_lever_arm || yo.estimate_time_offset);
  EXPECT_EQ(yo.marker_R_imu.coeffs(), Eigen::Quaterniond::Identity().coeffs());
}

}  // namespace
