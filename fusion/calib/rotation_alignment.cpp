#include "fusion/calib/rotation_alignment.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/calib/grid_least_squares.h"
#include "fusion/calib/kernel_smoother.h"
#include "fusion/eval/eval.h"

namespace dqpose::fusion::calib {
namespace {

constexpr double kOffsetTolerance = 1e-8;    ///< [s]
constexpr double kRotationTolerance = 1e-9;  ///< [rad]
constexpr std::size_t kMinRows = 10;
constexpr double kRepairOffset = 1e-5;  ///< [s] re-pair the gyro when the offset moved further

}  // namespace

RotationAlignment alignRotationRates(const RateSamples& pose, const RateSamples& gyro,
                                     double offset_s, const Eigen::Quaterniond& marker_R_imu,
                                     const Eigen::Vector3d& gyro_bias,
                                     const RotationAlignmentOptions& o) {
  const KernelSmoother ps(pose.t_s, o.sigma_s, o.gap_factor * medianStep(pose.t_s));
  const KernelSmoother gs(gyro.t_s, o.sigma_s, o.gap_factor * medianStep(gyro.t_s));
  const double h = kGridStepSigmas * o.sigma_s;
  const double start = ps.firstCovered();
  const std::size_t n =
      ps.lastCovered() > start
          ? static_cast<std::size_t>(std::floor((ps.lastCovered() - start) / h)) + 1
          : 0;
  std::vector<Eigen::Vector3d> y(n, Eigen::Vector3d::Zero());
  std::vector<char> y_ok(n, 0);
  KernelWeights kw;
  for (std::size_t j = 0; j < n; ++j) {
    if (!ps.weights(start + static_cast<double>(j) * h, 0, &kw)) continue;
    y[j] = applyKernel(kw, pose.omega);
    y_ok[j] = 1;
  }

  RotationAlignment res;
  res.marker_R_imu = marker_R_imu.normalized();
  res.gyro_bias = gyro_bias;
  res.offset_s = offset_s;
  std::vector<Eigen::Vector3d> x(n), xd(n);
  std::vector<char> ok(n, 0);
  auto pairUp = [&] {
    std::size_t count = 0;
    for (std::size_t j = 0; j < n; ++j) {
      ok[j] = 0;
      if (!y_ok[j]) continue;
      const double s = start + static_cast<double>(j) * h + res.offset_s;
      if (!gs.weights(s, 0, &kw)) continue;
      x[j] = applyKernel(kw, gyro.omega);
      gs.weights(s, 1, &kw);
      xd[j] = applyKernel(kw, gyro.omega);
      ok[j] = 1;
      ++count;
    }
    if (count < kMinRows)
      throw InputError(
          "the pose and IMU logs overlap by only " + std::to_string(count) +
          " smoothed rate samples at the time offset found: too little to align the rotation");
    return count;
  };
  pairUp();

  // Excitation: covariance of the marker rates over the paired grid points; the gyro's scale.
  {
    Eigen::Vector3d mean_y = Eigen::Vector3d::Zero(), mean_x = Eigen::Vector3d::Zero();
    double m = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      if (!ok[j]) continue;
      mean_y += y[j];
      mean_x += x[j];
      m += 1.0;
    }
    mean_y /= m;
    mean_x /= m;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    double var_x = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      if (!ok[j]) continue;
      C += (y[j] - mean_y) * (y[j] - mean_y).transpose();
      var_x += (x[j] - mean_x).squaredNorm();
    }
    C /= m;
    var_x /= m;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
    res.rate_eigenvalues = eig.eigenvalues().reverse();
    res.rate_axes = eig.eigenvectors().rowwise().reverse();
    res.rate_ratio = C.trace() > 0.0 ? std::sqrt(var_x / C.trace()) : 0.0;
  }

  if (o.estimate_rotation && res.rate_eigenvalues[1] > 1e-12 * res.rate_eigenvalues[0]) {
    std::vector<Eigen::Vector3d> src, dst;
    for (std::size_t j = 0; j < n; ++j)
      if (ok[j]) src.push_back(x[j]), dst.push_back(y[j]);
    try {
      const Sim3 a = umeyamaAlignment(src, dst, false);
      res.marker_R_imu = a.rotation.normalized();
      if (o.estimate_bias) res.gyro_bias = -(a.rotation.conjugate() * a.translation);
      res.closed_form_used = true;
    } catch (const InputError&) {
      // undetermined closed form (collinear rates): keep the start rotation; the covariance says so
    }
  }

  const std::vector<bool> free = {o.estimate_rotation, o.estimate_rotation, o.estimate_rotation,
                                  o.estimate_bias,     o.estimate_bias,     o.estimate_bias,
                                  o.estimate_offset};
  std::vector<char> inlier(n, 1);
  // x_j at the current offset: paired at paired_offset, moved to first order in between (the
  // neglected x'' d^2 / 2 is < 1e-8 rad/s for d below kRepairOffset).
  double paired_offset = res.offset_s;
  auto residual = [&](std::size_t j, const Eigen::Matrix3d& R, Eigen::Vector3d* v) {
    *v = x[j] + xd[j] * (res.offset_s - paired_offset) - res.gyro_bias;
    return Eigen::Vector3d(y[j] - R * *v);
  };
  auto assemble = [&] {
    GridNormalEquations ne(n, 7);
    const Eigen::Matrix3d R = res.marker_R_imu.toRotationMatrix();
    Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 7);
    Eigen::Vector3d v;
    for (std::size_t j = 0; j < n; ++j) {
      if (!ok[j] || !inlier[j]) continue;
      const Eigen::Vector3d r = residual(j, R, &v);
      J.leftCols<3>() = R * dq::hat(v);
      J.middleCols<3>(3) = R;
      J.col(6) = -R * xd[j];
      ne.add(j, r, J);
    }
    return ne;
  };
  auto iterate = [&] {
    for (int it = 0; it < o.max_iterations; ++it) {
      ++res.iterations;
      const Eigen::VectorXd dx = assemble().step(free);
      const Eigen::Vector3d theta = dx.head<3>();
      res.marker_R_imu = (res.marker_R_imu * dq::quatExp(theta)).normalized();
      res.gyro_bias += dx.segment<3>(3);
      res.offset_s += dx[6];
      if (std::abs(res.offset_s - paired_offset) > kRepairOffset) {
        pairUp();
        paired_offset = res.offset_s;
      }
      if (std::abs(dx[6]) < kOffsetTolerance && theta.norm() < kRotationTolerance) break;
    }
  };
  iterate();
  // One robust pass: rows with a residual component beyond outlier_sigmas robust sigmas out.
  {
    const Eigen::Matrix3d R = res.marker_R_imu.toRotationMatrix();
    Eigen::Vector3d v;
    res.rows_dropped = dropOutlierRows(
        n, o.outlier_sigmas, [&](std::size_t j) { return ok[j] != 0; },
        [&](std::size_t j) { return residual(j, R, &v); }, &inlier);
  }
  if (res.rows_dropped > 0) iterate();
  const GridNormalEquations ne = assemble();
  res.rows = ne.rows();
  res.residual_rms = ne.rms();
  res.covariance = ne.covariance(free, kNeweyWestBandwidth);
  return res;
}

}  // namespace dqpose::fusion::calib
