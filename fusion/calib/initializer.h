// Self-calibration initializer: time offset, IMU-to-marker extrinsic, gravity and IMU biases
// from a pose stream (world_T_marker) and a raw IMU, with no initial guess.
//
// Steps (each in its own file):
//  0. Units (sensor_units.h): an accelerometer in g is refused (or converted, convert_units);
//     gross pose outliers are removed (pose_outliers.h).
//  1. Coarse time offset (time_offset_search.h): correlation of the two angular-rate
//     magnitudes over every lag, on each log's own clock (any offset, any epochs).
//  2. Extrinsic rotation, gyro bias and the fine offset (rotation_alignment.h): Kabsch on the
//     paired smoothed rates, then Gauss-Newton on all three. Then the gyro unit: the rate ratio
//     ~57.3 means deg/s (refused, or converted and step 2 repeated).
//  3. Lever arm, accelerometer bias and gravity (2 DoF) (lever_arm_gravity.h): one linear
//     least-squares problem on kernel-smoothed data, given steps 1-2.
//  4. Observability, per parameter, from the Newey-West covariance of its sub-problem: the
//     1-sigma along its weakest direction must be below a bound (options). An unobservable
//     parameter keeps its prior (options.prior) and is reported (Calibration::observable false,
//     a note naming the weak direction); the lever arm and gravity need the time offset and
//     the rotation to be known (estimated and observable, or given), else they keep their
//     priors too. In step 3 an unobservable block is fixed at its prior and the rest solved
//     again (accelerometer bias first: without rotation it is confounded with gravity).
// Failures (InputError naming both logs, the measured numbers and what to do): no rotation
// (degenerate) while the time offset is to be estimated; logs shorter than the minimum overlap;
// no offset that matches (no overlap at any offset); an ambiguous correlation peak; a gyro in
// deg/s or an accelerometer in g (unless convert_units); a gyro scale that is neither.
// Parameters not in options.estimate are fixed at options.prior (as `--calibration` gives them).
#pragma once

#include <string>

#include "fusion/calib/lever_arm_gravity.h"
#include "fusion/calib/rotation_alignment.h"
#include "fusion/calib/time_offset_search.h"
#include "fusion/io/calibration.h"
#include "fusion/io/pose_log.h"

namespace dqpose::fusion::calib {

struct InitializerOptions {
  Calibration prior;  ///< start and fixed values (identity, 0, (0, 0, -G) by default)
  ParameterSet estimate = ParameterSet::all();
  double gravity_magnitude = 9.81;  ///< |g_W| [m/s^2]
  /// Convert a gyro in deg/s or an accelerometer in g (with a note) instead of refusing it.
  bool convert_units = false;
  OffsetSearchOptions search;
  /// Smoothing kernel sigmas of steps 1 (search.sigma_s), 2 and 3; each is raised to at least
  /// kMinSigmaSteps x the larger median sample step of the two logs (a 30 Hz pose stream gets 50
  /// ms).
  double rate_sigma_s = 0.02;
  double accel_sigma_s = 0.04;
  // Observability bounds: 1-sigma along the weakest direction.
  double max_time_offset_std_s = 1e-3;
  double max_rotation_std_rad = 0.0174532925199;  ///< 1 deg
  double max_lever_arm_std_m = 0.01;
  double max_gravity_std_rad = 0.0174532925199;  ///< 1 deg
  double max_accel_bias_std_m_s2 = 0.2;
};

/// A Gaussian kernel needs this many sigmas per sample step for its discrete sums to hold.
inline constexpr double kMinSigmaSteps = 1.5;

struct InitializerResult {
  Calibration calibration;  ///< estimates, priors where not estimated / not observable
  bool searched = false;    ///< step 1 ran
  OffsetSearchResult search;
  RotationAlignment rotation;
  bool lever_arm_solved = false;
  LeverArmSolution lever_arm;
  double search_sigma_s = 0.0, rate_sigma_s = 0.0, accel_sigma_s = 0.0;  ///< the sigmas used
  std::size_t pose_outliers_removed = 0;  ///< gross pose outliers taken out first (pose_outliers.h)
  double accel_median_norm = 0.0;         ///< in the log's unit
  double gyro_scale = 1.0;   ///< applied to the gyro (pi/180 when converted from deg/s)
  double accel_scale = 1.0;  ///< applied to the accelerometer (9.80665 when converted from g)
  double wall_seconds = 0.0, cpu_seconds = 0.0;
};

/// Runs steps 0-4 (see the header comment). Throws InputError on the failures listed there.
InitializerResult initializeCalibration(const PoseLog& poses, const ImuLog& imu,
                                        const InitializerOptions& options);

/// A few lines for stderr: each estimate with its std, observability, the notes.
std::string formatInitializerSummary(const InitializerResult& result);

}  // namespace dqpose::fusion::calib
