// Acceptance of the calibration initializer alone on MoCap2GT data (tests/data/mocap2gt):
//  - simulated, with known truth (simulator_config.yaml: p_MI, q_MI, q_WG, toff_MI = 3 ms),
//    against issue 10's targets for the refined fit (offset 0.1 ms, extrinsic 1 mm / 0.05 deg,
//    gravity 0.05 deg): the initializer alone already meets them;
//  - real, with the IMU turned by an arbitrary rotation and its clock shifted by an arbitrary
//    amount here (so the answer cannot be the authors' numbers by luck), against the authors'
//    calibration (mocap2gt_calib.yaml) within the 1 mm, 0.1 deg and 0.5 ms;
//  - the initializer's CPU time on the 75 s recording;
//  - real, thinned to 30 Hz with noise, outliers and dropouts (the fuse accuracy protocol's input):
//    within its own standard deviations and the fit's basin (not the targets).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <random>

#include "dq/exp_log.h"
#include "fusion/calib/initializer.h"
#include "fusion/calib_testing.h"
#include "fusion/io/calibration_file.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using fusion::calib::Calibration;
using fusion::calib::initializeCalibration;
using fusion::calib::InitializerOptions;
using fusion::calib::InitializerResult;
using test::calib::angleBetween;
using test::calib::directionAngle;

constexpr double kDeg = M_PI / 180.0;

std::string dataDir(const char* which) { return test::testDataDir() + "/mocap2gt/" + which + "/"; }

/// The initializer's errors against a reference calibration (the truth, or the authors').
struct Errors {
  double offset_s, rotation_rad, lever_arm_m, gravity_rad;
};

Errors errorsAgainst(const Calibration& ref, const InitializerResult& r, const char* what) {
  const Calibration& c = r.calibration;
  EXPECT_TRUE(c.observable.time_offset && c.observable.extrinsic_rotation &&
              c.observable.lever_arm && c.observable.gravity)
      << what;
  const Errors e{static_cast<double>(c.time_offset_ns - ref.time_offset_ns) * 1e-9,
                 angleBetween(c.marker_R_imu, ref.marker_R_imu),
                 (c.marker_p_imu - ref.marker_p_imu).norm(),
                 directionAngle(c.gravity_world, ref.gravity_world)};
  std::printf(
      "[%s] offset %+.4f ms, rotation %.4f deg, lever arm %.3f mm, gravity %.4f deg; cpu %.3f s, "
      "wall %.3f s\n",
      what, e.offset_s * 1e3, e.rotation_rad / kDeg, e.lever_arm_m * 1e3, e.gravity_rad / kDeg,
      r.cpu_seconds, r.wall_seconds);
  std::fputs(fusion::calib::formatInitializerSummary(r).c_str(), stdout);
  return e;
}

/// Issue 10's targets: 1 mm, and per dataset the offset and angle bounds (the real gravity's
/// 0.1 deg is ours: the issue bounds gravity on the simulated data only).
void expectWithin(const Errors& e, double offset_s, double rotation_rad, double gravity_rad) {
  EXPECT_LT(std::abs(e.offset_s), offset_s);
  EXPECT_LT(e.rotation_rad, rotation_rad);
  EXPECT_LT(e.lever_arm_m, 1e-3);
  EXPECT_LT(e.gravity_rad, gravity_rad);
}

TEST(CalibMocap2gt, SimulatedFromNothing) {
  const std::string dir = dataDir("simulated");
  const fusion::PoseLog poses = fusion::readPoseLog(dir + "mocap_data.txt");
  const fusion::ImuLog imu = fusion::readImuLog(dir + "imu_data.txt");
  fusion::CalibrationReadOptions ro;
  ro.gravity_magnitude = 9.81;  // the simulator's (estimator_config.yaml)
  const Calibration truth =
      fusion::readCalibrationFile(dir + "simulator_config.yaml", ro).calibration;
  InitializerOptions o;
  o.gravity_magnitude = 9.81;
  const InitializerResult r = initializeCalibration(poses, imu, o);
  expectWithin(errorsAgainst(truth, r, "simulated"), 1e-4, 0.05 * kDeg, 0.05 * kDeg);
}

TEST(CalibMocap2gt, RealWithARotatedImuOnAShiftedClock) {
  const std::string dir = dataDir("real");
  const fusion::PoseLog poses = fusion::readPoseLog(dir + "mocap_data.txt");
  fusion::ImuLog imu = fusion::readImuLog(dir + "imu_data.txt");
  fusion::CalibrationReadOptions ro;
  ro.gravity_magnitude = 9.8;  // the authors' (estimator_config.yaml)
  const Calibration authors =
      fusion::readCalibrationFile(dir + "mocap2gt_calib.yaml", ro).calibration;
  // The IMU frame I' = I turned by Q (gyro_I = Q gyro_I'), its clock 123456.789012345 s later.
  const Eigen::Quaterniond Q = dq::quatExp(Eigen::Vector3d(1.9, -0.7, 2.4));
  const std::int64_t shift_ns = 123'456'789'012'345;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    imu.t_ns[k] += shift_ns;
    imu.gyro[k] = Q.conjugate() * imu.gyro[k];
    imu.accel[k] = Q.conjugate() * imu.accel[k];
  }
  InitializerOptions o;
  o.gravity_magnitude = 9.8;
  const InitializerResult r = initializeCalibration(poses, imu, o);
  Calibration expected = authors;  // the authors' calibration of the turned, shifted IMU
  expected.time_offset_ns += shift_ns;
  expected.marker_R_imu = authors.marker_R_imu * Q;
  expectWithin(errorsAgainst(expected, r, "real vs authors"), 5e-4, 0.1 * kDeg, 0.1 * kDeg);
  // The whole initialization is a small part of the 4 s budget for calibration + fit.
  EXPECT_LT(r.cpu_seconds, 1.0);
}

TEST(CalibMocap2gt, RealThinnedTo30HzWithNoiseOutliersAndDropouts) {
  // The input of the fuse accuracy protocol (bench_fusion_accuracy): every 10th mocap row (30 Hz)
  // with N(0, 1 mm) / N(0, 0.3 deg) noise, 1 % outliers of 5 cm and 5 deg, and dropouts of 0.5,
  // 1 and 2 s; the real IMU as recorded.
  const std::string dir = dataDir("real");
  const fusion::PoseLog ref = fusion::readPoseLog(dir + "mocap_data.txt");
  const fusion::ImuLog imu = fusion::readImuLog(dir + "imu_data.txt");
  fusion::CalibrationReadOptions ro;
  ro.gravity_magnitude = 9.8;
  const Calibration authors =
      fusion::readCalibrationFile(dir + "mocap2gt_calib.yaml", ro).calibration;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  auto unit = [&] {
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized().eval();
  };
  const double gaps[3][2] = {{20.0, 20.5}, {35.0, 36.0}, {50.0, 52.0}};
  fusion::PoseLog in;
  in.path = "degraded-30Hz";
  std::size_t outliers = 0;
  for (std::size_t k = 0; k < ref.size(); k += 10) {
    Eigen::Vector3d p =
        ref.position[k] + 1e-3 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    Eigen::Quaterniond q =
        ref.rotation[k] * dq::quatExp(Eigen::Vector3d(
                              0.3 * kDeg * Eigen::Vector3d(normal(rng), normal(rng), normal(rng))));
    const bool outlier = uniform(rng) < 0.01;
    if (outlier) {
      p += 0.05 * unit();
      q = q * dq::quatExp(Eigen::Vector3d(5.0 * kDeg * unit()));
    }
    const double t = static_cast<double>(ref.t_ns[k]) * 1e-9;
    if (std::any_of(std::begin(gaps), std::end(gaps),
                    [&](const double* g) { return t > g[0] && t < g[1]; }))
      continue;
    outliers += outlier ? 1 : 0;
    in.t_ns.push_back(ref.t_ns[k]);
    in.rotation.push_back(q.normalized());
    in.position.push_back(p);
    in.line.push_back(0);
  }
  ASSERT_GT(outliers, 10u);
  InitializerOptions o;
  o.gravity_magnitude = 9.8;
  const InitializerResult r = initializeCalibration(in, imu, o);
  const Calibration& c = r.calibration;
  const Errors e = errorsAgainst(authors, r, "real, 30 Hz degraded, vs authors");
  EXPECT_NEAR(r.rate_sigma_s, 0.05, 1e-6);                // 1.5 x the 33 ms pose step
  EXPECT_GE(r.pose_outliers_removed, outliers * 8 / 10);  // the gross outliers go first ...
  EXPECT_LE(r.pose_outliers_removed, outliers + 3);       // ... and hardly anything else
  // Noisy 30 Hz input is not where the targets apply (they are for the refined fit on
  // the recordings as they are): here the initializer must land inside the fit's basin and its
  // errors must agree with its own standard deviations.
  ASSERT_TRUE(c.std_dev.time_offset_s && c.std_dev.rotation_rad && c.std_dev.translation_m &&
              c.std_dev.gravity_direction_rad);
  EXPECT_LT(std::abs(e.offset_s), 4.0 * *c.std_dev.time_offset_s);
  EXPECT_LT(e.rotation_rad, 4.0 * c.std_dev.rotation_rad->norm());
  EXPECT_LT(e.lever_arm_m, 4.0 * c.std_dev.translation_m->norm());
  EXPECT_LT(e.gravity_rad, 4.0 * *c.std_dev.gravity_direction_rad);
  EXPECT_LT(std::abs(e.offset_s), 5e-4);
  EXPECT_LT(e.rotation_rad, 0.5 * kDeg);
  EXPECT_LT(e.lever_arm_m, 5e-3);
  EXPECT_LT(e.gravity_rad, 0.2 * kDeg);
}

}  // namespace
