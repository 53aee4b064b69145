// Extrinsic rotation, gyro bias and the fine time offset from the paired angular rates.
//
// Model: the marker's body rate is the gyro's, rotated and unbiased, at the matching time,
//   w_M(t) = R_MI (w_I(t + offset) - b_g).
// Both sides smoothed by the same Gaussian kernel (kernel_smoother.h; smoothing commutes with a
// constant rotation and bias), on a grid tau_j of the pose clock (step sigma / 2):
//   y_j = S_0 w_M (tau_j),  x_j = S_0 w_I (tau_j + offset),  x'_j = S_1 w_I (tau_j + offset).
// Closed form first (Kabsch / Horn with a translation: umeyamaAlignment of x onto y gives
// y = R x + c, so R_MI = R and b_g = -R^T c), then Gauss-Newton on all three jointly,
//   r_j = y_j - R_MI exp(theta) (x_j(offset + delta) - b_g)
//   dr/dtheta = R_MI [x_j - b_g]x,  dr/db_g = R_MI,  dr/ddelta = -R_MI x'_j,
// until the offset moves by < 10 ns; then one robust pass (rows with a residual component beyond
// 5 robust sigmas, 1.4826 MAD, are dropped: pose outliers) and Gauss-Newton again. Covariance:
// Newey-West on the grid (grid_least_squares.h).
// Observability of the rotation (from its information): the rotation's information block is
// sum_j [v_j]x^T [v_j]x = N (tr(C) I - C) for the centred rates v_j with covariance C
// (eigenvalues l1 >= l2 >= l3), so the weakest axis has N (l2 + l3): a motion that turns about
// one axis only leaves the rotation about it undetermined. Reported: C's eigenvalues.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "fusion/calib/rate_samples.h"

namespace dqpose::fusion::calib {

struct RotationAlignmentOptions {
  double sigma_s = 0.02;  ///< smoothing kernel sigma [s]; the grid step is sigma / 2
  double gap_factor = 4.0;
  int max_iterations = 10;
  double outlier_sigmas =
      5.0;  ///< one robust pass: rows beyond this many robust sigmas are dropped
  bool estimate_rotation = true;  ///< false: R_MI stays at the start value
  bool estimate_bias = true;
  bool estimate_offset = true;
};

struct RotationAlignment {
  Eigen::Quaterniond marker_R_imu = Eigen::Quaterniond::Identity();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  double offset_s = 0.0;  ///< IMU-local minus pose-local seconds
  /// Newey-West covariance of [theta (3, right perturbation of R_MI), b_g (3), offset (1)];
  /// rows / columns of fixed parameters are 0, undetermined ones +inf on the diagonal.
  Eigen::Matrix<double, 7, 7> covariance = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Vector3d rate_eigenvalues = Eigen::Vector3d::Zero();  ///< of C, descending [rad^2/s^2]
  Eigen::Matrix3d rate_axes =
      Eigen::Matrix3d::Identity();  ///< C's eigenvectors (columns, marker frame)
  /// RMS of the gyro's centred smoothed rates over the marker's (at the start offset): ~1 when
  /// the gyro is in rad/s, ~57.3 in deg/s (sensor_units.h).
  double rate_ratio = 0.0;
  double residual_rms = 0.0;  ///< [rad/s] per axis
  std::size_t rows = 0, rows_dropped = 0;
  int iterations = 0;
  bool closed_form_used =
      false;  ///< false: the rotation was fixed or its closed form was undetermined
};

/// Aligns the rates starting from the given rotation, bias and offset (IMU-local minus
/// pose-local seconds; within a few smoothing sigmas of the truth). Throws InputError if
/// fewer than 10 grid points pair up.
RotationAlignment alignRotationRates(const RateSamples& pose, const RateSamples& gyro,
                                     double offset_s, const Eigen::Quaterniond& marker_R_imu,
                                     const Eigen::Vector3d& gyro_bias,
                                     const RotationAlignmentOptions& options = {});

}  // namespace dqpose::fusion::calib
