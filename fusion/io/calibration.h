// The calibration of an IMU against a pose stream: what `--calibration FILE.yaml` reads, what
// `--calibration-out` writes, what the initializer (initializer.h) and later the fit estimate.
//
// Conventions (DESIGN.md, the MoCap2GT data README):
//   time        t_imu = t_pose + time_offset   (an IMU sample at t_imu is at pose time t_imu -
//   offset) extrinsic   marker_T_imu = M_T_I:  p_marker = R_MI p_imu + t_MI   (W_T_I = W_T_M M_T_I)
//   gravity     g_W, the gravity vector in the pose stream's world frame [m/s^2] (points down,
//               |g_W| = the gravity magnitude); the accelerometer reads f = R_WI^T (a_W - g_W)
//   biases      gyro  w_meas = R_MI^T w_M + b_g,   accelerometer  f_meas = f + b_a  (IMU frame)
// Standard deviations are 1-sigma, of the estimate as the data determine it: rotation as the
// three components of a right perturbation R_MI exp(delta) [rad], gravity as the std of each
// component of g_W [m/s^2] and of its direction [rad] (2 DoF: the magnitude is fixed).
//
// Plain data, Eigen only (no Ceres, no files): shared by fusion/calib (estimation) and
// fusion/io (calibration_file.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dqpose::fusion::calib {

/// A set of the calibration's parameters: which to estimate (InitializerOptions::estimate), which
/// were to be estimated (Calibration::estimated; the others are given values), and which of those
/// the recording excited enough to be determined (Calibration::observable; false: the prior was
/// kept, and for a given parameter).
struct ParameterSet {
  bool time_offset = false;
  bool extrinsic_rotation = false;
  bool lever_arm = false;
  bool gravity = false;
  bool gyro_bias = false;
  bool accel_bias = false;
  static ParameterSet all() { return {true, true, true, true, true, true}; }
  friend bool operator==(const ParameterSet&, const ParameterSet&) = default;
};

/// 1-sigma of each estimate (nullopt: not estimated, or no linear sub-problem gave one).
struct CalibrationStdDev {
  std::optional<double> time_offset_s;
  std::optional<double> time_drift;              ///< [s/s]
  std::optional<Eigen::Vector3d> rotation_rad;   ///< right perturbation of R_MI, per axis
  std::optional<Eigen::Vector3d> translation_m;  ///< of t_MI
  std::optional<Eigen::Vector3d> gravity_m_s2;   ///< per component of g_W
  std::optional<double> gravity_direction_rad;   ///< largest std of the 2-DoF direction
  std::optional<Eigen::Vector3d> gyro_bias_rad_s;
  std::optional<Eigen::Vector3d> accel_bias_m_s2;
};

/// IMU noise as continuous densities (Kalibr's imu.yaml convention); nullopt: not given.
struct ImuNoiseDensities {
  std::optional<double> accelerometer_noise_density;  ///< m/s^2/sqrt(Hz)
  std::optional<double> accelerometer_random_walk;    ///< m/s^3/sqrt(Hz)
  std::optional<double> gyroscope_noise_density;      ///< rad/s/sqrt(Hz)
  std::optional<double> gyroscope_random_walk;        ///< rad/s^2/sqrt(Hz)
  std::optional<double> update_rate_hz;  ///< the rate the densities were discretized at
  bool empty() const {
    return !accelerometer_noise_density && !accelerometer_random_walk && !gyroscope_noise_density &&
           !gyroscope_random_walk && !update_rate_hz;
  }
};

struct Calibration {
  std::int64_t time_offset_ns = 0;  ///< t_imu = t_pose + offset (+ drift (t_pose - t_first_pose))
  /// Clock drift [s/s]: t_imu = t_pose + offset + drift (t_pose - t0), t0 the first pose; nullopt:
  /// not estimated or given (0). YAML: time_drift_ppm (1e-6 s/s).
  std::optional<double> time_drift;
  /// Where std_dev comes from: "fit" (the fit's covariance for time offset, drift, extrinsic and
  /// gravity; the biases' from the initializer), "initializer" (Newey-West), "initializer;
  /// gravity: fit" (nothing else refined, gravity estimated in the fit), empty: none.
  std::string std_source;
  Eigen::Quaterniond marker_R_imu = Eigen::Quaterniond::Identity();
  Eigen::Vector3d marker_p_imu = Eigen::Vector3d::Zero();            ///< [m]
  Eigen::Vector3d gravity_world = Eigen::Vector3d(0.0, 0.0, -9.81);  ///< g_W [m/s^2]
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();               ///< [rad/s]
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();              ///< [m/s^2]
  ParameterSet observable;
  ParameterSet estimated;
  CalibrationStdDev std_dev;
  ImuNoiseDensities imu_noise;
  std::vector<std::string> notes;  ///< human-readable messages (observability, units)
};

}  // namespace dqpose::fusion::calib
