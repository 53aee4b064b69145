// Synthetic recordings for the calibration tests: the fitter tests' smooth random motion
// (fit_synthetic.h) seen by a pose stream on one clock and an IMU on another,
//   t_imu = t_pose + offset_ns,
// with a known extrinsic, biases and gravity; helpers to compare estimates with the truth.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/fit_synthetic.h"
#include "fusion/io/calibration.h"
#include "fusion/io/pose_log.h"

namespace dqpose::test::calib {

struct Recording {
  test::fit::Truth truth;
  std::int64_t offset_ns = 0;  ///< t_imu = t_pose + offset
  fusion::PoseLog poses;
  fusion::ImuLog imu;
};

struct RecordingSpec {
  double duration_s = 30.0;
  double knot_dt_s = 0.1;                    ///< of the true motion (smaller: faster motion)
  double rot_step = 0.06;                    ///< rad per knot (fit_synthetic.h)
  double pos_step = 0.02;                    ///< m per knot
  std::int64_t pose_period_ns = 10'000'000;  ///< 100 Hz
  std::int64_t imu_period_ns = 5'000'000;    ///< 200 Hz
  std::int64_t offset_ns = 0;
  /// IMU samples cover [imu_begin_s, imu_end_s] of the true motion (pose-clock seconds since
  /// test::fit::kOrigin); poses [pose_begin_s, pose_end_s]. Negative end: the whole duration.
  double pose_begin_s = 0.0, pose_end_s = -1.0, imu_begin_s = 0.0, imu_end_s = -1.0;
  double rot_sigma = 0.0, pos_sigma = 0.0, gyro_sigma = 0.0, accel_sigma = 0.0;
  unsigned seed = 7;
};

/// Times kOrigin + begin, + period, ... <= kOrigin + end.
inline std::vector<std::int64_t> times(double begin_s, double end_s, std::int64_t period_ns) {
  std::vector<std::int64_t> t;
  const auto b = static_cast<std::int64_t>(std::llround(begin_s * 1e9));
  const auto e = static_cast<std::int64_t>(std::llround(end_s * 1e9));
  for (std::int64_t x = b; x <= e; x += period_ns) t.push_back(test::fit::kOrigin + x);
  return t;
}

/// A recording of the truth (its extrinsic set by test::fit::setExtrinsic unless changed after).
inline Recording makeRecording(const RecordingSpec& s, const test::fit::Truth& truth) {
  Recording r;
  r.truth = truth;
  r.offset_ns = s.offset_ns;
  const double pose_end = s.pose_end_s < 0.0 ? s.duration_s : s.pose_end_s;
  const double imu_end = s.imu_end_s < 0.0 ? s.duration_s : s.imu_end_s;
  r.poses = test::fit::samplePoses(truth, times(s.pose_begin_s, pose_end, s.pose_period_ns),
                                   s.rot_sigma, s.pos_sigma, s.seed);
  r.imu = test::fit::sampleImu(truth, times(s.imu_begin_s, imu_end, s.imu_period_ns), s.gyro_sigma,
                               s.accel_sigma, s.seed + 1);
  for (std::int64_t& t : r.imu.t_ns) t += s.offset_ns;
  return r;
}

inline test::fit::Truth defaultTruth(const RecordingSpec& s) {
  test::fit::Truth t =
      test::fit::makeTruth(4, s.knot_dt_s, s.duration_s, s.seed, s.rot_step, s.pos_step);
  test::fit::setExtrinsic(&t);
  return t;
}

inline Recording makeRecording(const RecordingSpec& s) { return makeRecording(s, defaultTruth(s)); }

/// A spec with the initializer tests' noise: 1 mrad / 0.5 mm poses at 100 Hz, 0.005 rad/s /
/// 0.05 m/s^2 IMU at 200 Hz, on the same clock.
inline RecordingSpec noisySpec(double duration_s) {
  RecordingSpec s;
  s.duration_s = duration_s;
  s.rot_sigma = 1e-3;
  s.pos_sigma = 5e-4;
  s.gyro_sigma = 0.005;
  s.accel_sigma = 0.05;
  return s;
}

/// The default truth of s, its motion replaced by a yaw-only one on `knots` knots 50 ms apart: a
/// random AR(1) turn rate (a sum of sinusoids nearly repeats: ambiguous in time) and a small
/// smooth translation. Rotation about one axis: the extrinsic rotation, the lever arm and
/// gravity are not observable.
inline test::fit::Truth yawOnlyTruth(const RecordingSpec& s, int knots) {
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  double rate = 0.0, yaw = 0.0;
  for (int i = 0; i < knots; ++i) {
    rate = 0.9 * rate + 0.44 * n01(rng);
    yaw += 0.08 * rate;
    q.push_back(dq::quatExp(Eigen::Vector3d(0.0, 0.0, yaw)));
    p.push_back(Eigen::Vector3d(0.1 * std::sin(0.1 * i), 0.05 * std::cos(0.13 * i),
                                0.02 * std::sin(0.07 * i)));
  }
  test::fit::Truth truth = defaultTruth(s);
  truth.spline = dq::PoseSpline<double>(dq::KnotVector::uniform(4, 0.0, 0.05, knots), q, p);
  return truth;
}

/// The values of two calibrations are the same, bit for bit (not their stds, flags or notes).
inline void expectSameValues(const fusion::calib::Calibration& a,
                             const fusion::calib::Calibration& b) {
  EXPECT_EQ(a.time_offset_ns, b.time_offset_ns);
  EXPECT_EQ(a.marker_R_imu.coeffs(), b.marker_R_imu.coeffs());
  EXPECT_EQ(a.marker_p_imu, b.marker_p_imu);
  EXPECT_EQ(a.gravity_world, b.gravity_world);
  EXPECT_EQ(a.gyro_bias, b.gyro_bias);
  EXPECT_EQ(a.accel_bias, b.accel_bias);
}

/// Rotation angle between two rotations [rad].
inline double angleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return dq::rotationAngle(Eigen::Quaterniond(a.conjugate() * b));
}

/// Angle between two directions [rad].
inline double directionAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace dqpose::test::calib
