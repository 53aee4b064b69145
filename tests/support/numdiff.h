// Central-difference Jacobians, the reference every analytic derivative is tested against.
#pragma once

#include <Eigen/Core>
#include <functional>

namespace dqpose::test {

/// J = d f / d x at x by central differences with step h (O(h^2) error); f: R^n -> R^m.
template <typename F>
Eigen::MatrixXd centralDiff(const F& f, const Eigen::VectorXd& x, double h = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    J.col(i) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Derivative of a curve c: R -> R^m at t by central differences.
template <typename F>
Eigen::VectorXd centralDiff1(const F& c, double t, double h = 1e-6) {
  return (Eigen::VectorXd(c(t + h)) - Eigen::VectorXd(c(t - h))) / (2.0 * h);
}

/// Max absolute difference, scaled by max(1, |reference|) entries.
inline double relativeError(const Eigen::MatrixXd& got, const Eigen::MatrixXd& ref) {
  const double scale = std::max(1.0, ref.cwiseAbs().maxCoeff());
  return (got - ref).cwiseAbs().maxCoeff() / scale;
}

}  // namespace dqpose::test
