// Unit detection for the IMU: a gyro in deg/s instead of rad/s, an accelerometer in g instead
// of m/s^2 -- the two mistakes that otherwise give a calibration that is garbage.
//   gyro:  the ratio of the gyro's rate signal to the pose stream's (std of the smoothed rate
//          vectors over their overlap, after the time offset is known) is ~1 in rad/s and
//          ~180/pi = 57.3 in deg/s;
//   accel: the median |f| over the log is ~G (9.81 m/s^2) for any motion that returns to where
//          it started (the mean acceleration is ~0), ~1 in g.
#pragma once

#include <string>

#include "fusion/io/pose_log.h"

namespace fusion::calib {

inline constexpr double kDegPerRad = 57.29577951308232;
inline constexpr double kStandardGravity = 9.80665;  ///< 1 g [m/s^2]

enum class GyroUnit { kRadPerSecond, kDegPerSecond, kUnknown };
enum class AccelUnit { kMetresPerSecond2, kG, kUnknown };

/// rad/s when |ratio - 1| <= 0.25, deg/s when |ratio / 57.3 - 1| <= 0.25, else unknown.
GyroUnit classifyGyroRatio(double rate_ratio);

/// Median |accel| of the log [its unit].
double medianAccelNorm(const ImuLog& imu);

/// m/s^2 when the median |a| is within [0.5, 2] x gravity_magnitude, g when within [0.5, 2],
/// else unknown.
AccelUnit classifyAccelNorm(double median_norm, double gravity_magnitude);

/// The IMU with its gyro multiplied by gyro_scale and its accelerometer by accel_scale.
ImuLog scaledImu(const ImuLog& imu, double gyro_scale, double accel_scale);

}  // namespace fusion::calib
