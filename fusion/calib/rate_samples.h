// Angular-rate samples of the two sensors, on their own clocks, as the initializer compares them.
//
// Pose stream (world_T_marker, rows k): the body rate of each interval,
//   w_{k+1/2} = log(q_k^-1 q_{k+1}) / (t_{k+1} - t_k)   [rad/s, marker frame]
// at the interval's midpoint; it is the rate at the midpoint to second order in the step (the
// principal logarithm takes the short way, so rows stored as q or -q give the same rate).
// Gyroscope: the raw samples at their times. Times are seconds since the log's first sample.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "fusion/io/pose_log.h"

namespace dqpose::fusion::calib {

struct RateSamples {
  std::vector<double> t_s;             ///< seconds since the log's first timestamp, increasing
  std::vector<Eigen::Vector3d> omega;  ///< [rad/s] (or the IMU's own unit), sensor frame
};

/// Seconds since t_ns[0] of every timestamp (exact for spans below ~100 days).
std::vector<double> secondsSinceFirst(const std::vector<std::int64_t>& t_ns);

/// The pose stream's interval body rates at the interval midpoints (needs >= 2 poses).
RateSamples poseBodyRates(const PoseLog& poses);

/// The gyroscope samples.
RateSamples gyroRates(const ImuLog& imu);

}  // namespace dqpose::fusion::calib
