// Lever arm, accelerometer bias and gravity from the accelerometer, given the time offset, the
// extrinsic rotation and the gyro bias (rotation_alignment.h): one linear least-squares problem.
//
// The IMU sits at p_WI = p_WM + R_WM t (t = t_MI, the lever arm in the marker frame), so
//   p_WI'' = p_WM'' + R_WM'' t = R_WM R_MI (f - b_a) + g_W,    R_WM'' = (R_WM [w_M]x)'.
// Smoothed by one Gaussian kernel (kernel_smoother.h: S_d f = S_0 f^(d)), at grid times tau_j of
// the pose clock (step sigma / 2), every term is a smoothing of measured data:
//   S_2 p_WM + S_1 (R_WM [w_M]x) t = S_0 (R_WM R_MI f) - S_0 (R_WM) R_MI b_a + g_W,
// with w_M = R_MI (w_gyro - b_g) and R_WM at the IMU samples interpolated (SLERP) from the poses.
// So the rows
//   r_j = A_j t + B_j b_a - g_W - c_j,   A_j = S_1 (R_WM [w_M]x),  B_j = S_0 (R_WM) R_MI,
//   c_j = S_0 (R_WM R_MI f) - S_2 p_WM
// are linear in (t, b_a, g_W). Why this smoother and not a spline of the poses: S_2 p and S_0 f
// are the SAME smoothing of the same acceleration, so the rows hold exactly (no bias from a
// smoother that cannot follow the motion) and the noise of the position log's second derivative
// is attenuated as sigma^-2.5 (1 mm white pose noise at 300 Hz gives 0.08 m/s^2 at sigma = 40 ms;
// an interpolating spline through the poses would give ~200 m/s^2); the "angular acceleration"
// enters through S_1 (R_WM [w_M]x), the smoothed derivative of R_WM [w_M]x = R_WM', with w_M
// from the gyro, ~5x less noisy than differentiating the pose rotations twice.
// Gravity has 2 DoF (fusion/fit/model/gravity.h: g_W = R_ref exp([d, 0]) (0, 0, -G)): first the
// 9-unknown linear solve with g_W free (its |g_W| is reported: far from G means a scale problem),
// then Gauss-Newton on (t, b_a, d) with |g_W| = G. One robust pass: rows with a residual component
// beyond 5 robust sigmas (1.4826 MAD) are dropped and the problem solved again.
// Observability: the Newey-West covariance (grid_least_squares.h); fixed blocks stay at their
// given values (the initializer fixes unobservable ones and solves again).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "fusion/io/pose_log.h"

namespace dqpose::fusion::calib {

struct LeverArmOptions {
  double sigma_s = 0.04;  ///< smoothing kernel sigma [s]; grid step sigma / 2
  double gap_factor = 4.0;
  double gravity_magnitude = 9.81;
  double outlier_sigmas = 5.0;
};

/// Parameters and which of them are free.
struct LeverArmState {
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();         ///< t_MI [m]
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();        ///< [m/s^2]
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);  ///< g_W
  bool lever_arm_free = true, accel_bias_free = true, gravity_free = true;
};

struct LeverArmSolution {
  LeverArmState state;
  /// Newey-West covariance of [t (3), b_a (3), d (2)], d the gravity direction's tangent
  /// coordinates [rad]; zero for fixed blocks, +inf on the diagonal of undetermined ones.
  Eigen::Matrix<double, 8, 8> covariance = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Vector3d gravity_std = Eigen::Vector3d::Zero();  ///< per component of g_W [m/s^2]
  double gravity_direction_std = 0.0;                     ///< largest std of d [rad]
  double free_gravity_magnitude = 0.0;  ///< |g_W| of the 9-unknown solve (0 if g fixed)
  double residual_rms = 0.0;            ///< [m/s^2] per axis, after trimming
  std::size_t rows = 0, rows_dropped = 0;
};

/// The rows of the problem, built once for a time offset, extrinsic rotation and gyro bias.
class LeverArmProblem {
 public:
  /// offset_s: IMU-local minus pose-local seconds. Throws InputError if fewer than 10 rows.
  LeverArmProblem(const PoseLog& poses, const ImuLog& imu, double offset_s,
                  const Eigen::Quaterniond& marker_R_imu, const Eigen::Vector3d& gyro_bias,
                  const LeverArmOptions& options = {});

  /// Solves for the free blocks of `start` (fixed ones keep its values).
  LeverArmSolution solve(const LeverArmState& start) const;

  std::size_t rows() const { return rows_; }
  /// RMS per axis of S_2 p_WM over the rows: the marker's own smoothed acceleration [m/s^2],
  /// the signal the residuals are to be compared with.
  double motionRms() const { return motion_rms_; }

 private:
  std::vector<Eigen::Matrix3d> A_, B_;
  std::vector<Eigen::Vector3d> c_;
  std::vector<char> ok_;
  std::size_t rows_ = 0;
  double motion_rms_ = 0.0;
  LeverArmOptions options_;
};

}  // namespace dqpose::fusion::calib
