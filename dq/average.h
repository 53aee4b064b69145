// Rotation averaging of unit quaternions (weighted), both invariant under q_i -> -q_i and under
// left and right multiplication of all inputs by a fixed rotation.
//
// markleyMean: the chordal L2 mean (Markley, Cheng, Crassidis & Oshman, "Averaging Quaternions",
//   J. Guidance, Control, and Dynamics 30(4), 2007, Eq. 13): the unit eigenvector of the largest
//   eigenvalue of M = sum_i w_i q_i q_i^T (4x4, symmetric), which minimizes
//   sum_i w_i ||R(q) - R(q_i)||_F^2. Closed form (one eigen-solve); unique when the top eigenvalue
//   is simple.
// karcherMean: the geodesic L2 (Karcher / Fréchet) mean, minimizing sum_i w_i theta(q, q_i)^2, by
//   the fixed-point iteration q <- q Exp(sum_i w_i log(q^-1 q_i) / sum_i w_i) started at the
//   Markley mean (Hartley, Trumpf, Dai & Li, "Rotation Averaging", IJCV 2013, Alg. 1). It
//   converges when the inputs lie in a ball of radius < pi/2; for two inputs it is exactly
//   slerp(q_0, q_1, w_1 / (w_0 + w_1)).
// Both return a MeanResult (a solver outcome, never an exception). The returned mean has
// mean . q_0 >= 0.
#pragma once

#include <Eigen/Eigenvalues>
#include <cassert>
#include <span>
#include <type_traits>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"
#include "dq/slerp.h"

namespace dqpose::dq {

/// Outcome of an averaging method.
template <typename Scalar>
struct MeanResult {
  Quaternion<Scalar> mean;
  /// Iterations run (markleyMean: 1).
  int iterations = 0;
  /// karcherMean: the last step was <= tolerance. markleyMean: the eigen-solve succeeded and
  /// the top eigenvalue is simple (the mean is unique).
  bool converged = false;
  /// karcherMean: |last step| [rad]. markleyMean: 0.
  RealOf<Scalar> step_norm = 0;
  /// karcherMean: |sum w_i log(mean^-1 q_i)| / sum w_i at the returned mean [rad], the gradient
  /// norm. markleyMean: 1 - lambda_max / sum w_i in [0, 1] (0 when all inputs agree).
  RealOf<Scalar> residual = 0;
};

/// Settings of karcherMean.
struct KarcherOptions {
  int max_iterations = 50;
  /// Stop when |step| <= tolerance [rad]; 0 means 32 eps of the scalar's real type.
  double tolerance = 0;
};

/// Weighted chordal (Markley) mean. weights: empty for equal weights, else one w_i >= 0 per
/// input with sum > 0. Preconditions: at least one input, unit inputs.
template <typename Scalar>
MeanResult<Scalar> markleyMean(std::span<const Quaternion<Scalar>> qs,
                               std::span<const Scalar> weights = {}) {
  assert(!qs.empty());
  assert(weights.empty() || weights.size() == qs.size());
  Eigen::Matrix<Scalar, 4, 4> M = Eigen::Matrix<Scalar, 4, 4>::Zero();
  Scalar total(0);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Scalar w = weights.empty() ? Scalar(1) : weights[i];
    M += w * qs[i].coeffs() * qs[i].coeffs().transpose();
    total += w;
  }
  // The eigen-solve runs on the values (Eigen's solver does not take Jets). For Jets, one
  // Newton step from the converged (v0, lambda0) adds the exact first derivatives
  // (first-order perturbation: dv = sum_{j != top} v_j (v_j . dM v0) / (lambda0 - lambda_j)):
  //   v = v0 + sum_j v_j (v_j . F) / (lambda0 - lambda_j),  F = M v0 - lambda0 v0 (value ~ 0).
  using Real = RealOf<Scalar>;
  Eigen::Matrix<Real, 4, 4> M_real;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) M_real(i, j) = realValue(M(i, j));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<Real, 4, 4>> solver(M_real);
  MeanResult<Scalar> r;
  r.iterations = 1;
  // Eigenvalues come in increasing order.
  const Vector4<Real> v0 = solver.eigenvectors().col(3);
  const Real lambda0 = solver.eigenvalues()[3];
  const Real gap = lambda0 - solver.eigenvalues()[2];
  r.converged =
      solver.info() == Eigen::Success && gap > Real(8) * epsilon<Scalar>() * realValue(total);
  Vector4<Scalar> v;
  if constexpr (std::is_same_v<Scalar, Real>) {
    v = v0;
  } else {
    v = v0.template cast<Scalar>();
    if (r.converged) {
      const Vector4<Scalar> F = M * v - Scalar(lambda0) * v;
      Vector4<Scalar> dv = Vector4<Scalar>::Zero();
      for (int j = 0; j < 3; ++j) {
        const Vector4<Real> vj = solver.eigenvectors().col(j);
        dv += vj.template cast<Scalar>() *
              (vj.template cast<Scalar>().dot(F) / Scalar(lambda0 - solver.eigenvalues()[j]));
      }
      v += dv;
    }
  }
  r.mean =
      quatFromCoeffs(Vector4<Scalar>(v.dot(qs[0].coeffs()) < Scalar(0) ? Vector4<Scalar>(-v) : v));
  const Real lambda_max = lambda0;
  r.step_norm = 0;
  r.residual = Real(1) - lambda_max / realValue(total);
  return r;
}

/// Weighted geodesic (Karcher) mean, iterated from the Markley mean. weights as in markleyMean.
template <typename Scalar>
MeanResult<Scalar> karcherMean(std::span<const Quaternion<Scalar>> qs,
                               std::span<const Scalar> weights = {},
                               const KarcherOptions& options = {}) {
  using Real = RealOf<Scalar>;
  using std::sqrt;
  MeanResult<Scalar> r = markleyMean(qs, weights);
  const Real tol = options.tolerance > 0 ? Real(options.tolerance) : Real(32) * epsilon<Scalar>();
  Scalar total(0);
  for (std::size_t i = 0; i < qs.size(); ++i) total += weights.empty() ? Scalar(1) : weights[i];
  const auto meanLog = [&](const Quaternion<Scalar>& mu) {
    Vector3<Scalar> g = Vector3<Scalar>::Zero();
    for (std::size_t i = 0; i < qs.size(); ++i) {
      const Scalar w = weights.empty() ? Scalar(1) : weights[i];
      g += w * slerpAngularVelocityBody(mu, qs[i], Scalar(1));  // log(mu^-1 q_i), shortest
    }
    return Vector3<Scalar>(g / total);
  };
  Quaternion<Scalar> mu = r.mean;
  Vector3<Scalar> step = meanLog(mu);
  r.iterations = 0;
  r.converged = false;
  while (r.iterations < options.max_iterations) {
    mu = mu * quatExp(step);
    mu.coeffs() /= sqrt(mu.coeffs().squaredNorm());
    ++r.iterations;
    r.step_norm = sqrt(realValue(step.squaredNorm()));
    step = meanLog(mu);
    if (r.step_norm <= tol) {
      r.converged = true;
      break;
    }
  }
  r.mean = mu.coeffs().dot(qs[0].coeffs()) < Scalar(0) ? negated(mu) : mu;
  r.residual = sqrt(realValue(step.squaredNorm()));
  return r;
}

/// std::vector overloads (vectors do not deduce to std::span<const Quaternion<Scalar>>).
template <typename Scalar, typename Alloc>
MeanResult<Scalar> markleyMean(const std::vector<Quaternion<Scalar>, Alloc>& qs,
                               const std::vector<Scalar>& weights = {}) {
  return markleyMean(std::span<const Quaternion<Scalar>>(qs), std::span<const Scalar>(weights));
}
template <typename Scalar, typename Alloc>
MeanResult<Scalar> karcherMean(const std::vector<Quaternion<Scalar>, Alloc>& qs,
                               const std::vector<Scalar>& weights = {},
                               const KarcherOptions& options = {}) {
  return karcherMean(std::span<const Quaternion<Scalar>>(qs), std::span<const Scalar>(weights),
                     options);
}

}  // namespace dqpose::dq
