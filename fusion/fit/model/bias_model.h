// Slowly varying IMU biases: a linear B-spline (order 2) of 3-vectors with a knot every
// `spacing` seconds, or one constant knot for short logs, plus the random-walk prior that
// ties neighbouring knots together.
//
//   b(t) = (1 - u) b_k + u b_{k+1},  k = floor((t - t_0) / spacing), u = (t - t_k) / spacing
// (clamped to the first / last knot interval; constant when there is one knot).
// Random walk with continuous density sigma_w (Kalibr: bias random walk, [unit / s / sqrt(Hz)]):
// b_{k+1} - b_k ~ N(0, sigma_w^2 spacing I), so the prior residual is
//   r = (b_{k+1} - b_k) / (sigma_w sqrt(spacing))        in R^3.
// A knot every 10 s (the default) keeps 1-minute to 1-hour logs linear in cost (6 parameters
// per 10 s) while following the bias drift of MEMS IMUs (drift over 10 s at sigma_w = 1e-3
// m/s^2/s/sqrt(Hz): 3e-3 m/s^2).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace dqpose::fusion {

/// Knot layout of a bias spline over [t_begin, t_end] (spline seconds).
class BiasKnots {
 public:
  /// Knots every ~spacing seconds covering [t_begin, t_end]; one constant knot when the span
  /// is shorter than 2 * spacing (a bias spline needs at least two intervals to say anything
  /// a constant does not). The spacing is shrunk so the knots end exactly at t_end.
  static BiasKnots make(double t_begin, double t_end, double spacing) {
    BiasKnots b;
    b.t0_ = t_begin;
    const double span = std::max(0.0, t_end - t_begin);
    if (!(spacing > 0.0) || span < 2.0 * spacing) {
      b.count_ = 1;
      b.spacing_ = std::max(span, 1e-9);
      return b;
    }
    const int intervals = std::max(2, static_cast<int>(std::round(span / spacing)));
    b.count_ = intervals + 1;
    b.spacing_ = span / intervals;
    return b;
  }

  int count() const { return count_; }
  bool constant() const { return count_ == 1; }
  double spacing() const { return spacing_; }
  double knotTime(int k) const { return t0_ + k * spacing_; }

  /// Which knots act at t and with what weights (count 1 or 2).
  struct Weights {
    int first = 0;
    int count = 1;
    double w[2] = {1.0, 0.0};
  };
  Weights weights(double t) const {
    Weights out;
    if (count_ == 1) return out;
    const double x = (t - t0_) / spacing_;
    const int k = std::clamp(static_cast<int>(std::floor(x)), 0, count_ - 2);
    const double u = x - k;
    out.first = k;
    out.count = 2;
    out.w[0] = 1.0 - u;
    out.w[1] = u;
    return out;
  }

 private:
  double t0_ = 0.0;
  double spacing_ = 1.0;
  int count_ = 1;
};

/// Random-walk prior between two neighbouring bias knots (see the header comment):
/// r = (b_1 - b_0) * inv_sigma, inv_sigma = 1 / (sigma_w sqrt(spacing)) read through a pointer.
class BiasWalkCost final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  explicit BiasWalkCost(const double* inv_sigma) : inv_sigma_(inv_sigma) {}

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const double s = *inv_sigma_;
    for (int k = 0; k < 3; ++k) residuals[k] = s * (params[1][k] - params[0][k]);
    if (jacobians == nullptr) return true;
    for (int b = 0; b < 2; ++b) {
      if (jacobians[b] == nullptr) continue;
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobians[b]);
      J = (b == 0 ? -s : s) * Eigen::Matrix3d::Identity();
    }
    return true;
  }

 private:
  const double* inv_sigma_;
};

}  // namespace dqpose::fusion
