// Unit detection for the IMU: a gyro in deg/s instead of rad/s, an accelerometer in g instead
// of m/s^2 -- the two mistakes that otherwise give a calibration that is garbage.
//   gyro:  the ratio of the gyro's rate signal to the pose stream's (std of the smoothed rate
//          vectors over their overlap, after the time offset is known) is ~1 in rad/s and
//          ~180/pi = 57.3 in deg/s;
//   accel: the median |f| over the log is ~G (9.81 m/s^2) for any motion that returns to where
//          it started (the mean acceleration is ~0), ~1 in g.
//   swapped columns: a gyro column whose median |w| is like gravity while the accelerometer's
//          median |a| is not.
// checkImuUnits runs all three cheaply (no time alignment: windowed rate RMS over the overlap)
// on every fuse with an IMU, before the fit and the initializer.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fusion/io/pose_log.h"

namespace dqpose::fusion::calib {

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

/// Median |gyro| of the log [its unit].
double medianGyroNorm(const ImuLog& imu);

/// RMS of the rotation rate over consecutive windows of about window_s [rad/s]: the pose
/// stream's |log(q_a^-1 q_b)| / (t_b - t_a), the gyro's |mean w| over the window (its unit), each
/// over [begin_ns, end_ns] of its own clock; windows over a dropout (> 2 windows long) are
/// skipped. 0 when no window fits.
double windowRateRms(const PoseLog& poses, std::int64_t begin_ns, std::int64_t end_ns,
                     double window_s);
double windowRateRms(const ImuLog& imu, std::int64_t begin_ns, std::int64_t end_ns,
                     double window_s);

struct ImuUnitCheck {
  double gyro_median = 0.0, accel_median = 0.0;     ///< median norms [the log's units]
  double pose_rate_rms = 0.0, gyro_rate_rms = 0.0;  ///< windowRateRms (100 ms windows)
  double rate_ratio = 0.0;  ///< gyro / pose (0: the motion is too slow to tell, < 0.05 rad/s)
  bool aligned = false;     ///< over the overlap at the given time offset (else the whole logs)
  std::vector<std::string> warnings;
};

/// The three unit checks of the header comment. Throws InputError "IMU_FILE: ..." for swapped
/// columns, an accelerometer in g, a gyro in deg/s (ratio within 25 % of 57.3), an
/// accelerometer whose median |a| is neither ~G nor ~1 (an all-zero one is left to the fit's
/// own message). A rate ratio outside [0.5, 2] that is not deg/s is a warning. time_offset_ns:
/// t_imu = t_pose + offset when known (nullopt: to be estimated; the whole logs are compared).
ImuUnitCheck checkImuUnits(const PoseLog& poses, const ImuLog& imu,
                           std::optional<std::int64_t> time_offset_ns, double gravity_magnitude);

/// The IMU with its gyro multiplied by gyro_scale and its accelerometer by accel_scale.
ImuLog scaledImu(const ImuLog& imu, double gyro_scale, double accel_scale);

}  // namespace dqpose::fusion::calib
