// Normal equations of a least-squares problem whose rows live on an evenly spaced time grid
// (one 3-vector residual per grid point), with a covariance that stays honest when the
// residuals of neighbouring grid points are correlated -- as they are after kernel smoothing.
//
// Rows j (some missing): residual r_j in R^3, Jacobian J_j = d r_j / d x (3 x P). Step:
//   H = sum_j J_j^T J_j,  g = sum_j J_j^T r_j,  dx = -H_ff^-1 g_f  over the free parameters f.
// Covariance (Newey & West 1987, Bartlett weights, bandwidth L grid steps):
//   S = sum_{|l| <= L} (1 - |l| / (L + 1)) sum_j s_j s_{j+l}^T,   s_j = J_j^T r_j (pairs of present
//   rows), Cov = H_ff^-1 S_ff H_ff^-1.
// With white residuals of variance v this is v H^-1 (L = 0); with residuals smoothed by a
// kernel of sigma s on a grid of step s / 2 the plain v H^-1 would be ~5x too small in variance.
// Null directions: H_ff is scaled to unit diagonal; eigenvalues below 1e-10 of the largest are
// not inverted, and every parameter with a component above 1e-3 in such a direction gets an
// infinite variance (the data do not determine it).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "fusion/fit/solver/noise_estimation.h"

namespace dqpose::fusion::calib {

/// The kernel-smoothed sub-problems (rotation_alignment.h, lever_arm_gravity.h) put a row every
/// kGridStepSigmas kernel sigmas and use a Newey-West bandwidth of kNeweyWestBandwidth rows =
/// 10 sigmas (kernel-smoothed white noise decorrelates within ~4 sigma; the rest leaves room for
/// slowly varying model error).
inline constexpr double kGridStepSigmas = 0.5;
inline constexpr int kNeweyWestBandwidth = 20;

/// One robust pass over grid rows j < n with present(j): those with a residual component beyond
/// sigmas x the robust scale (1.4826 MAD) of all present rows' components get (*keep)[j] = 0.
/// Returns how many. residual(j) -> Eigen::Vector3d.
template <typename Present, typename Residual>
std::size_t dropOutlierRows(std::size_t n, double sigmas, Present present, Residual residual,
                            std::vector<char>* keep) {
  std::vector<double> components;
  for (std::size_t j = 0; j < n; ++j) {
    if (!present(j)) continue;
    const Eigen::Vector3d r = residual(j);
    components.insert(components.end(), {r.x(), r.y(), r.z()});
  }
  const double limit = sigmas * robustScale(components);
  std::size_t dropped = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (!present(j) || residual(j).cwiseAbs().maxCoeff() <= limit) continue;
    (*keep)[j] = 0;
    ++dropped;
  }
  return dropped;
}

class GridNormalEquations {
 public:
  GridNormalEquations(std::size_t grid_size, int num_params);

  /// Adds row j (each j at most once).
  void add(std::size_t j, const Eigen::Vector3d& r,
           const Eigen::Matrix<double, 3, Eigen::Dynamic>& J);

  std::size_t rows() const { return rows_; }
  /// sqrt(mean |r_j|^2 / 3) over the present rows.
  double rms() const;
  const Eigen::MatrixXd& hessian() const { return H_; }

  /// The Gauss-Newton step over the parameters with free[i] (zero for the others); null
  /// directions of H_ff get no step.
  Eigen::VectorXd step(const std::vector<bool>& free) const;

  /// Newey-West covariance (see the header comment) of the free parameters, zero rows and
  /// columns for the fixed ones, +inf on the diagonal of undetermined ones.
  Eigen::MatrixXd covariance(const std::vector<bool>& free, int bandwidth) const;

 private:
  Eigen::MatrixXd H_;
  Eigen::VectorXd g_;
  std::vector<Eigen::VectorXd> score_;  ///< s_j, empty where row j is missing
  std::vector<char> present_;
  double sse_ = 0.0;
  std::size_t rows_ = 0;
  int p_ = 0;
};

}  // namespace dqpose::fusion::calib
