#include "fusion/calib/rotation_alignment.h"

#include <Eigen/Eigenvalues>

#include <cmath>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/calib/grid_least_squares.h"
#include "fusion/calib/kernel_smoother.h"
#include "fusion/eval.h"

namespace fusion::calib {
namespace {

constexpr double kOffsetTolerance = 1e-8;    ///< [s]
constexpr double kRotationTolerance = 1e-9;  ///< [rad]
constexpr std::size_t kMinRows = 10;
/// Newey-West bandwidth in kernel sigmas: smoothed white noise decorrelates within ~4 sigma.
constexpr double kBandwidthSigmas = 10.0;

}  // namespace

RotationAlignment alignRotationRates(const RateSamples& pose, const RateSamples& gyro, double offset_s,
                                     const Eigen::Quaterniond& marker_R_imu, const Eigen::Vector3d& gyro_bias,
                                     const RotationAlignmentOptions& o) {
  const KernelSmoother ps(pose.t_s, o.sigma_s, o.gap_factor * medianStep(pose.t_s));
  const KernelSmoother gs(gyro.t_s, o.sigma_s, o.gap_factor * medianStep(gyro.t_s));
  const double h = 0.5 * o.sigma_s;
  const double start = ps.firstCovered();
  const std::size_t n =
      ps.lastCovered() > start ? static_cast<std::size_t>(std::floor((ps.lastCovered() - start) / h)) + 1 : 0;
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
      throw InputError("the pose and IMU logs overlap by only " + std::to_string(count) +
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

  const std::vector<bool> free = {o.estimate_rotation, o.estimate_rotation, o.estimate_rotation, o.estimate_bias,
                                  o.estimate_bias,     o.estimate_bias,     o.estimate_offset};
  auto assemble = [&] {
    GridNormalEquations ne(n, 7);
    const Eigen::Matrix3d R = res.marker_R_imu.toRotationMatrix();
    Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 7);
    for (std::size_t j = 0; j < n; ++j) {
      if (!ok[j]) continue;
      const Eigen::Vector3d v = x[j] - res.gyro_bias;
      const Eigen::Vector3d r = y[j] - R * v;
      J.leftCols<3>() = R * dq::hat(v);
      J.middleCols<3>(3) = R;
      J.col(6) = -R * xd[j];
      ne.add(j, r, J);
    }
    return ne;
  };
  for (res.iterations = 0; res.iterations < o.max_iterations; ++res.iterations) {
    const GridNormalEquations ne = assemble();
    const Eigen::VectorXd dx = ne.step(free);
    const Eigen::Vector3d theta = dx.head<3>();
    res.marker_R_imu = (res.marker_R_imu * dq::quatExp(theta)).normalized();
    res.gyro_bias += dx.segment<3>(3);
    res.offset_s += dx[6];
    if (dx[6] != 0.0) pairUp();
    if (std::abs(dx[6]) < kOffsetTolerance && theta.norm() < kRotationTolerance) {
      ++res.iterations;
      break;
    }
  }
  const GridNormalEquations ne = assemble();
  res.rows = ne.rows();
  res.residual_rms = ne.rms();
  const int bandwidth = static_cast<int>(std::ceil(kBandwidthSigmas * o.sigma_s / h));
  res.covariance = ne.covariance(free, bandwidth);
  return res;
}

}  // namespace fusion::calib
