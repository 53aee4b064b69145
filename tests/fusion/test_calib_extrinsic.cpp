// Extrinsic rotation from the paired rates (fusion/calib/rotation_alignment.h) and lever arm,
// accelerometer bias and gravity (fusion/calib/lever_arm_gravity.h) on synthetic recordings
// with known truth: identity, tiny, near-pi and random rotations, antipodal quaternion signs,
// the fine time offset, and the excitation each needs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dq/exp_log.h"
#include "fusion/calib/lever_arm_gravity.h"
#include "fusion/calib/rate_samples.h"
#include "fusion/calib/rotation_alignment.h"
#include "fusion/calib_testing.h"

using namespace dqpose;

namespace {

using fusion::calib::alignRotationRates;
using fusion::calib::gyroRates;
using fusion::calib::LeverArmProblem;
using fusion::calib::LeverArmSolution;
using fusion::calib::LeverArmState;
using fusion::calib::poseBodyRates;
using fusion::calib::RotationAlignment;
using test::calib::angleBetween;
using test::calib::directionAngle;
using test::calib::makeRecording;
using test::calib::Recording;
using test::calib::RecordingSpec;

/// IMU-local minus pose-local seconds of the truth.
double localOffset(const Recording& r) {
  return static_cast<double>(r.offset_ns - (r.imu.t_ns.front() - r.poses.t_ns.front())) * 1e-9;
}

RotationAlignment align(const Recording& r, double offset_error_s = 0.0) {
  return alignRotationRates(poseBodyRates(r.poses), gyroRates(r.imu),
                            localOffset(r) + offset_error_s, Eigen::Quaterniond::Identity(),
                            Eigen::Vector3d::Zero());
}

Recording withExtrinsic(const Eigen::Quaterniond& R_MI, RecordingSpec spec = {}) {
  test::fit::Truth truth = test::calib::defaultTruth(spec);
  truth.marker_R_imu = R_MI;
  return makeRecording(spec, truth);
}

TEST(CalibRotation, RecoversIdentityTinyNearPiAndRandomRotations) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  std::vector<Eigen::Quaterniond> cases = {
      Eigen::Quaterniond::Identity(),
      dq::quatExp(Eigen::Vector3d(1e-8, -2e-8, 0.5e-8)),
      dq::quatExp(Eigen::Vector3d(0.0, M_PI - 1e-6, 0.0)),
      dq::quatExp(Eigen::Vector3d(M_PI - 1e-6, 0.0, 0.0)),
  };
  for (int i = 0; i < 3; ++i)
    cases.push_back(dq::quatExp(Eigen::Vector3d(n01(rng), n01(rng), n01(rng))));
  // 300 Hz poses: the interval rates' O(dt^2) midpoint error (4e-6 rad at 100 Hz, 5e-7 at 300 Hz
  // on this motion) is the noise-free floor.
  RecordingSpec spec;
  spec.pose_period_ns = 3'333'333;
  for (const Eigen::Quaterniond& R_MI : cases) {
    const Recording r = withExtrinsic(R_MI, spec);
    const RotationAlignment a = align(r, 0.004);  // start 4 ms off
    EXPECT_LT(angleBetween(a.marker_R_imu, R_MI), 2e-6) << R_MI.coeffs().transpose();
    EXPECT_LT((a.gyro_bias - r.truth.gyro_bias).norm(), 2e-5);
    EXPECT_NEAR(a.offset_s, localOffset(r), 2e-6);
    EXPECT_TRUE(a.closed_form_used);
    EXPECT_NEAR(a.rate_ratio, 1.0, 1e-3);
  }
}

TEST(CalibRotation, AntipodalPoseQuaternionsGiveTheSameAnswer) {
  Recording r = withExtrinsic(dq::quatExp(Eigen::Vector3d(0.3, -1.2, 2.0)));
  const RotationAlignment a = align(r);
  for (std::size_t k = 0; k < r.poses.size(); k += 2) r.poses.rotation[k].coeffs() *= -1.0;
  const RotationAlignment b = align(r);
  EXPECT_LT(angleBetween(a.marker_R_imu, b.marker_R_imu), 1e-12);
  EXPECT_LT((a.gyro_bias - b.gyro_bias).norm(), 1e-12);
  EXPECT_NEAR(a.offset_s, b.offset_s, 1e-12);
}

TEST(CalibRotation, NoisyDataGiveAnHonestStandardDeviation) {
  // 2 mrad pose noise at 100 Hz and a 0.01 rad/s gyro: the error is within 4 sigma of the
  // Newey-West covariance, and sigma is not absurdly pessimistic either.
  RecordingSpec spec;
  spec.rot_sigma = 2e-3;
  spec.pos_sigma = 1e-3;
  spec.gyro_sigma = 0.01;
  spec.duration_s = 40.0;
  const Recording r = makeRecording(spec);
  const RotationAlignment a = align(r, -0.01);
  const Eigen::Vector3d err =
      dq::quatLog(Eigen::Quaterniond(r.truth.marker_R_imu.conjugate() * a.marker_R_imu));
  const Eigen::Vector3d sd = a.covariance.topLeftCorner<3, 3>().diagonal().cwiseSqrt();
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(err[i]), 4.0 * sd[i]) << i;
    EXPECT_LT(sd[i], 2e-3);
  }
  const double off_sd = std::sqrt(a.covariance(6, 6));
  EXPECT_LT(std::abs(a.offset_s - localOffset(r)), 4.0 * off_sd);
  EXPECT_LT(off_sd, 2e-4);
  EXPECT_GT(a.rows, 3000u);
}

TEST(CalibRotation, OneAxisMotionLeavesTheRotationAboutItUndetermined) {
  // The marker turns about its own z axis only (yaw swings): the rotation about z is free.
  RecordingSpec spec;
  const int n = 303;
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) {
    q.push_back(dq::quatExp(
        Eigen::Vector3d(0.0, 0.0, 1.5 * std::sin(0.21 * i) + 0.7 * std::sin(0.05 * i))));
    p.push_back(Eigen::Vector3d(0.1 * std::sin(0.1 * i), 0.05 * std::cos(0.13 * i), 0.0));
  }
  test::fit::Truth truth = test::calib::defaultTruth(spec);
  truth.spline = dq::PoseSpline<double>(dq::KnotVector::uniform(4, 0.0, 0.1, n), q, p);
  const Recording r = makeRecording(spec, truth);
  const RotationAlignment a = align(r);
  EXPECT_LT(a.rate_eigenvalues[1], 1e-12 * a.rate_eigenvalues[0]);
  const Eigen::Matrix3d c = a.covariance.topLeftCorner<3, 3>();
  const bool undetermined = !c.allFinite() || c.trace() > 1.0;
  EXPECT_TRUE(undetermined) << c;
  // The rates themselves are still matched: the gyro's z axis maps onto the marker's.
  EXPECT_LT(
      directionAngle(a.marker_R_imu * (r.truth.marker_R_imu.conjugate() * Eigen::Vector3d::UnitZ()),
                     Eigen::Vector3d::UnitZ()),
      1e-4);
}

TEST(CalibRotation, FixedRotationAndBiasStayWhereTheyAre) {
  const Recording r = withExtrinsic(dq::quatExp(Eigen::Vector3d(0.2, 0.1, -0.4)));
  fusion::calib::RotationAlignmentOptions o;
  o.estimate_rotation = false;
  o.estimate_bias = false;
  const Eigen::Quaterniond given = dq::quatExp(Eigen::Vector3d(0.21, 0.1, -0.4));
  const RotationAlignment a =
      alignRotationRates(poseBodyRates(r.poses), gyroRates(r.imu), localOffset(r) + 0.003, given,
                         Eigen::Vector3d(0.01, 0.0, 0.0), o);
  EXPECT_EQ(a.marker_R_imu.coeffs(), given.normalized().coeffs());
  EXPECT_EQ(a.gyro_bias, Eigen::Vector3d(0.01, 0.0, 0.0));
  EXPECT_EQ((a.covariance.topLeftCorner<6, 6>().norm()), 0.0);
  EXPECT_GT(a.covariance(6, 6), 0.0);
  EXPECT_FALSE(a.closed_form_used);
}

TEST(CalibRotation, TooLittleOverlapIsAnInputError) {
  RecordingSpec spec;
  spec.duration_s = 5.0;
  const Recording r = makeRecording(spec);
  EXPECT_THROW(alignRotationRates(poseBodyRates(r.poses), gyroRates(r.imu), localOffset(r) + 100.0,
                                  Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()),
               fusion::InputError);
}

LeverArmSolution solveLever(const Recording& r, LeverArmState start = {}) {
  const LeverArmProblem problem(r.poses, r.imu, localOffset(r), r.truth.marker_R_imu,
                                r.truth.gyro_bias);
  return problem.solve(start);
}

// Noise-free floor: the synthetic spline's jerk jumps at every knot, so the trapezoid sums over
// the IMU samples carry an O(dt^2) error: 4.5e-5 m at 200 Hz, 5e-6 m at 600 Hz (fixed g and b_a).
TEST(CalibLeverArm, ExactOnNoiseFreeData) {
  RecordingSpec spec;
  spec.knot_dt_s = 0.05;  // faster motion: more angular acceleration
  spec.imu_period_ns = 2'500'000;
  const Recording r = makeRecording(spec);
  const LeverArmSolution s = solveLever(r);
  EXPECT_LT((s.state.lever_arm - r.truth.marker_p_imu).norm(), 2e-5);
  EXPECT_LT((s.state.accel_bias - r.truth.accel_bias).norm(), 2e-4);
  EXPECT_LT(directionAngle(s.state.gravity, r.truth.gravity), 2e-5);
  EXPECT_NEAR(s.state.gravity.norm(), 9.81, 1e-12);
  EXPECT_NEAR(s.free_gravity_magnitude, 9.81, 1e-3);
  EXPECT_EQ(s.rows_dropped, 0u);
}

TEST(CalibLeverArm, NoisyDataGiveAnHonestStandardDeviation) {
  RecordingSpec spec;
  spec.knot_dt_s = 0.05;
  spec.pos_sigma = 1e-3;
  spec.rot_sigma = 2e-3;
  spec.accel_sigma = 0.3;
  spec.gyro_sigma = 0.01;
  spec.duration_s = 40.0;
  const Recording r = makeRecording(spec);
  const LeverArmSolution s = solveLever(r);
  const Eigen::Vector3d sd = s.covariance.topLeftCorner<3, 3>().diagonal().cwiseSqrt();
  const Eigen::Vector3d err = s.state.lever_arm - r.truth.marker_p_imu;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(err[i]), 4.0 * sd[i])
        << i << ": " << err.transpose() << " sd " << sd.transpose();
    EXPECT_LT(sd[i], 2e-3);
  }
  EXPECT_LT(directionAngle(s.state.gravity, r.truth.gravity), 4.0 * s.gravity_direction_std);
}

TEST(CalibLeverArm, GivenBlocksStayFixed) {
  RecordingSpec spec;
  spec.knot_dt_s = 0.05;
  spec.imu_period_ns = 1'666'667;
  const Recording r = makeRecording(spec);
  LeverArmState start;
  start.gravity = r.truth.gravity;
  start.gravity_free = false;
  start.accel_bias = r.truth.accel_bias;
  start.accel_bias_free = false;
  const LeverArmSolution s = solveLever(r, start);
  EXPECT_EQ(s.state.gravity, r.truth.gravity);
  EXPECT_EQ(s.state.accel_bias, r.truth.accel_bias);
  EXPECT_LT((s.state.lever_arm - r.truth.marker_p_imu).norm(), 2e-5);
  EXPECT_EQ((s.covariance.bottomRightCorner<5, 5>().norm()), 0.0);
}

TEST(CalibLeverArm, WithoutRotationNothingButGravityWithAGivenBiasIsDetermined) {
  RecordingSpec spec;
  spec.rot_step = 0.0;
  const Recording r = makeRecording(spec);
  const LeverArmSolution s = solveLever(r);
  const Eigen::Matrix<double, 8, 8>& c = s.covariance;
  EXPECT_FALSE(std::isfinite(c(0, 0)) && std::isfinite(c(1, 1)) &&
               std::isfinite(c(2, 2)));  // lever arm: no rotation
  EXPECT_FALSE(std::isfinite(c(3, 3)) && std::isfinite(c(4, 4)) &&
               std::isfinite(c(5, 5)));  // bias ~ gravity
  LeverArmState start;
  start.lever_arm_free = false;
  start.accel_bias = r.truth.accel_bias;
  start.accel_bias_free = false;
  const LeverArmSolution g = solveLever(r, start);
  EXPECT_TRUE(std::isfinite(g.gravity_direction_std));
  EXPECT_LT(directionAngle(g.state.gravity, r.truth.gravity), 1e-6);
}

}  // namespace
