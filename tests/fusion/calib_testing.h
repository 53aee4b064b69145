// Synthetic recordings for the calibration tests: the fitter tests' smooth random motion
// (fit_synthetic.h) seen by a pose stream on one clock and an IMU on another,
//   t_imu = t_pose + offset_ns,
// with a known extrinsic, biases and gravity; helpers to compare estimates with the truth.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/io/calibration.h"
#include "fusion/io/pose_log.h"
#include "fusion/fit_synthetic.h"

namespace calibtest {

struct Recording {
  fittest::Truth truth;
  std::int64_t offset_ns = 0;  ///< t_imu = t_pose + offset
  fusion::PoseLog poses;
  fusion::ImuLog imu;
};

struct RecordingSpec {
  double duration_s = 30.0;
  double knot_dt_s = 0.1;       ///< of the true motion (smaller: faster motion)
  double rot_step = 0.06;       ///< rad per knot (fit_synthetic.h)
  double pos_step = 0.02;       ///< m per knot
  std::int64_t pose_period_ns = 10'000'000;  ///< 100 Hz
  std::int64_t imu_period_ns = 5'000'000;    ///< 200 Hz
  std::int64_t offset_ns = 0;
  /// IMU samples cover [imu_begin_s, imu_end_s] of the true motion (pose-clock seconds since
  /// fittest::kOrigin); poses [pose_begin_s, pose_end_s]. Negative end: the whole duration.
  double pose_begin_s = 0.0, pose_end_s = -1.0, imu_begin_s = 0.0, imu_end_s = -1.0;
  double rot_sigma = 0.0, pos_sigma = 0.0, gyro_sigma = 0.0, accel_sigma = 0.0;
  unsigned seed = 7;
};

/// Times kOrigin + begin, + period, ... <= kOrigin + end.
inline std::vector<std::int64_t> times(double begin_s, double end_s, std::int64_t period_ns) {
  std::vector<std::int64_t> t;
  const auto b = static_cast<std::int64_t>(std::llround(begin_s * 1e9));
  const auto e = static_cast<std::int64_t>(std::llround(end_s * 1e9));
  for (std::int64_t x = b; x <= e; x += period_ns) t.push_back(fittest::kOrigin + x);
  return t;
}

/// A recording of the truth (its extrinsic set by fittest::setExtrinsic unless changed after).
inline Recording makeRecording(const RecordingSpec& s, const fittest::Truth& truth) {
  Recording r;
  r.truth = truth;
  r.offset_ns = s.offset_ns;
  const double pose_end = s.pose_end_s < 0.0 ? s.duration_s : s.pose_end_s;
  const double imu_end = s.imu_end_s < 0.0 ? s.duration_s : s.imu_end_s;
  r.poses = fittest::samplePoses(truth, times(s.pose_begin_s, pose_end, s.pose_period_ns), s.rot_sigma, s.pos_sigma,
                                 s.seed);
  r.imu = fittest::sampleImu(truth, times(s.imu_begin_s, imu_end, s.imu_period_ns), s.gyro_sigma, s.accel_sigma,
                             s.seed + 1);
  for (std::int64_t& t : r.imu.t_ns) t += s.offset_ns;
  return r;
}

inline fittest::Truth defaultTruth(const RecordingSpec& s) {
  fittest::Truth t = fittest::makeTruth(4, s.knot_dt_s, s.duration_s, s.seed, s.rot_step, s.pos_step);
  fittest::setExtrinsic(&t);
  return t;
}

inline Recording makeRecording(const RecordingSpec& s) { return makeRecording(s, defaultTruth(s)); }

/// Rotation angle between two rotations [rad].
inline double angleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return dq::rotationAngle(Eigen::Quaterniond(a.conjugate() * b));
}

/// Angle between two directions [rad].
inline double directionAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace calibtest
