#include "fusion/calib/lever_arm_gravity.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "dq/quaternion.h"
#include "dq/slerp.h"
#include "fusion/calib/grid_least_squares.h"
#include "fusion/calib/kernel_smoother.h"
#include "fusion/calib/rate_samples.h"
#include "fusion/fit/model/gravity.h"

namespace dqpose::fusion::calib {
namespace {

constexpr std::size_t kMinRows = 10;
constexpr int kGravityIterations = 4;

/// world_R_marker at pose-clock time u (SLERP between the neighbouring poses, clamped at the ends).
Eigen::Matrix3d rotationAt(const PoseLog& poses, const std::vector<double>& tp, double u) {
  const auto it = std::upper_bound(tp.begin(), tp.end(), u);
  std::size_t i = it == tp.begin() ? 0 : static_cast<std::size_t>(it - tp.begin()) - 1;
  i = std::min(i, tp.size() - 2);
  const double a = std::clamp((u - tp[i]) / (tp[i + 1] - tp[i]), 0.0, 1.0);
  return dq::slerp(poses.rotation[i], poses.rotation[i + 1], a).toRotationMatrix();
}

}  // namespace

LeverArmProblem::LeverArmProblem(const PoseLog& poses, const ImuLog& imu, double offset_s,
                                 const Eigen::Quaterniond& marker_R_imu,
                                 const Eigen::Vector3d& gyro_bias, const LeverArmOptions& o)
    : options_(o) {
  const std::vector<double> tp = secondsSinceFirst(poses.t_ns);
  std::vector<double> u = secondsSinceFirst(imu.t_ns);
  for (double& v : u) v -= offset_s;  // IMU samples on the pose clock
  const KernelSmoother ps(tp, o.sigma_s, o.gap_factor * medianStep(tp));
  const KernelSmoother is(u, o.sigma_s, o.gap_factor * medianStep(u));
  const Eigen::Matrix3d R_MI = marker_R_imu.normalized().toRotationMatrix();
  const std::size_t m = imu.size();
  std::vector<Eigen::Matrix3d> R(m), W(m);
  std::vector<Eigen::Vector3d> fW(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (u[k] < tp.front() ||
        u[k] > tp.back()) {  // outside the poses: in no usable window (they need both)
      R[k].setIdentity();
      W[k].setZero();
      fW[k].setZero();
      continue;
    }
    R[k] = rotationAt(poses, tp, u[k]);
    W[k] = R[k] * dq::hat(Eigen::Vector3d(R_MI * (imu.gyro[k] - gyro_bias)));
    fW[k] = R[k] * (R_MI * imu.accel[k]);
  }
  const double h = kGridStepSigmas * o.sigma_s;
  const double start = std::max(ps.firstCovered(), is.firstCovered());
  const double end = std::min(ps.lastCovered(), is.lastCovered());
  const std::size_t n =
      end > start ? static_cast<std::size_t>(std::floor((end - start) / h)) + 1 : 0;
  A_.assign(n, Eigen::Matrix3d::Zero());
  B_.assign(n, Eigen::Matrix3d::Zero());
  c_.assign(n, Eigen::Vector3d::Zero());
  ok_.assign(n, 0);
  KernelWeights w_p2, w_i0, w_i1;
  for (std::size_t j = 0; j < n; ++j) {
    const double tau = start + static_cast<double>(j) * h;
    if (!ps.weights(tau, 2, &w_p2) || !is.weights(tau, 0, &w_i0) || !is.weights(tau, 1, &w_i1))
      continue;
    A_[j] = applyKernel(w_i1, W);
    B_[j] = applyKernel(w_i0, R) * R_MI;
    const Eigen::Vector3d p2 = applyKernel(w_p2, poses.position);
    c_[j] = applyKernel(w_i0, fW) - p2;
    motion_rms_ += p2.squaredNorm();
    ok_[j] = 1;
    ++rows_;
  }
  motion_rms_ = rows_ > 0 ? std::sqrt(motion_rms_ / (3.0 * static_cast<double>(rows_))) : 0.0;
  if (rows_ < kMinRows)
    throw InputError(
        "the pose and IMU logs overlap by only " + std::to_string(rows_) +
        " smoothed accelerometer samples at the time offset found: too little for the lever arm");
}

LeverArmSolution LeverArmProblem::solve(const LeverArmState& start) const {
  const std::size_t n = ok_.size();
  const double G = options_.gravity_magnitude;
  LeverArmSolution sol;
  sol.state = start;
  LeverArmState& s = sol.state;
  std::vector<char> use = ok_;
  auto residual = [&](std::size_t j, const Eigen::Vector3d& g) -> Eigen::Vector3d {
    return A_[j] * s.lever_arm + B_[j] * s.accel_bias - g - c_[j];
  };

  // 1. Linear solve with g_W free (9 unknowns); exact in one step.
  {
    const std::vector<bool> free = {s.lever_arm_free,  s.lever_arm_free,  s.lever_arm_free,
                                    s.accel_bias_free, s.accel_bias_free, s.accel_bias_free,
                                    s.gravity_free,    s.gravity_free,    s.gravity_free};
    GridNormalEquations ne(n, 9);
    Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 9);
    for (std::size_t j = 0; j < n; ++j) {
      if (!use[j]) continue;
      J << A_[j], B_[j], -Eigen::Matrix3d::Identity();
      ne.add(j, residual(j, s.gravity), J);
    }
    const Eigen::VectorXd dx = ne.step(free);
    s.lever_arm += dx.head<3>();
    s.accel_bias += dx.segment<3>(3);
    if (s.gravity_free) {
      const Eigen::Vector3d g = s.gravity + dx.tail<3>();
      sol.free_gravity_magnitude = g.norm();
      if (g.norm() > 0.0) s.gravity = g;
    }
  }
  // 2. One robust pass: drop rows beyond outlier_sigmas robust sigmas.
  sol.rows_dropped = dropOutlierRows(
      n, options_.outlier_sigmas, [&](std::size_t j) { return use[j] != 0; },
      [&](std::size_t j) { return residual(j, s.gravity); }, &use);
  // 3. Gauss-Newton with |g_W| = G (2-DoF direction d), on the kept rows.
  GravityModel gm = GravityModel::fromDirection(s.gravity, s.gravity_free ? G : s.gravity.norm());
  double d[2] = {0.0, 0.0};
  const std::vector<bool> free = {s.lever_arm_free,  s.lever_arm_free,  s.lever_arm_free,
                                  s.accel_bias_free, s.accel_bias_free, s.accel_bias_free,
                                  s.gravity_free,    s.gravity_free};
  auto assemble = [&](Eigen::Matrix<double, 3, 2>* Jg) {
    GridNormalEquations ne(n, 8);
    Eigen::Vector3d g = gm.gravity(d, Jg);
    if (!s.gravity_free) g = s.gravity;
    Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 8);
    for (std::size_t j = 0; j < n; ++j) {
      if (!use[j]) continue;
      J << A_[j], B_[j], -*Jg;
      ne.add(j, residual(j, g), J);
    }
    return ne;
  };
  Eigen::Matrix<double, 3, 2> Jg;
  for (int it = 0; it < kGravityIterations; ++it) {
    const GridNormalEquations ne = assemble(&Jg);
    const Eigen::VectorXd dx = ne.step(free);
    s.lever_arm += dx.head<3>();
    s.accel_bias += dx.segment<3>(3);
    d[0] = dx[6];
    d[1] = dx[7];
    gm.recenter(d);
  }
  if (s.gravity_free) s.gravity = gm.gravity(d, nullptr);  // a given gravity stays bit for bit
  const GridNormalEquations ne = assemble(&Jg);
  sol.rows = ne.rows();
  sol.residual_rms = ne.rms();
  sol.covariance = ne.covariance(free, kNeweyWestBandwidth);
  if (s.gravity_free) {
    const Eigen::Matrix2d cdd = sol.covariance.bottomRightCorner<2, 2>();
    if (!cdd.allFinite() || !std::isfinite(cdd.trace())) {
      sol.gravity_std.setConstant(std::numeric_limits<double>::infinity());
      sol.gravity_direction_std = std::numeric_limits<double>::infinity();
    } else {
      const Eigen::Matrix3d cg = Jg * cdd * Jg.transpose();
      sol.gravity_std = cg.diagonal().cwiseMax(0.0).cwiseSqrt();
      sol.gravity_direction_std = std::sqrt(
          std::max(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cdd).eigenvalues()[1], 0.0));
    }
  }
  return sol;
}

}  // namespace dqpose::fusion::calib
