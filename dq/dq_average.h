// Weighted average of poses as unit dual quaternions: DLB start, then fixed-point refinement to
// the exponential barycentre in SE3.
//
//   mean m solves  sum_i w_i log(m^-1 q_i) = 0                       (Pennec & Arsigny 2012)
//   m_0 = dlb(q_i, w_i) (heaviest pivot),  m_{k+1} = m_k exp(delta_k),
//   delta_k = sum_i w_i log(m_k^-1 q_i) / sum_i w_i
// i.e. a Karcher-like mean taken in the left-trivialized SE3 tangent. It is left and right
// invariant (log(m^-1 q) transforms by Ad under right multiplication, and the weighted sum is
// linear), independent of the sign of each q_i (log folds q and -q alike), and for two poses
// with equal weights it is exactly sclerp(q_0, q_1, 1/2). Convergence is linear with a rate that
// shrinks with the spread; DLB starts it within a few iterations of the answer.
// Preconditions: unit dual quaternions, weights >= 0 with a positive sum, rotations within less
// than pi/2 of the mean (so every log stays away from the pi fold and the mean is unique).
// References: Pennec, Arsigny, "Exponential barycenters of the canonical Cartan connection and
// invariant means on Lie groups", 2012; Kavan et al., TOG 2008 (DLB, Sec. 3-4).
#pragma once

#include <cassert>
#include <cstddef>
#include <span>
#include <vector>

#include "dq/dlb.h"
#include "dq/dual_quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

/// Stopping rules of dqAverage.
template <typename Scalar>
struct DqAverageOptions {
  /// Upper bound on refinement iterations (0 returns the DLB start).
  int max_iterations = 50;
  /// Converged when |delta_k| <= tolerance * max(1, max_i |log(m_k^-1 q_i)|); the default is
  /// 64 machine epsilons of the real type (a few times the rounding floor of delta).
  RealOf<Scalar> tolerance = RealOf<Scalar>(64) * epsilon<Scalar>();
};

/// Outcome of dqAverage.
template <typename Scalar>
struct DqAverageResult {
  DualQuaternion<Scalar> mean;         ///< the refined mean (includes the last step taken)
  int iterations = 0;                  ///< refinement steps taken
  bool converged = false;              ///< the last step met the tolerance
  RealOf<Scalar> final_step_norm = 0;  ///< |delta| of the last step taken (value part; 0 if none)
};

namespace detail {

/// dqAverage with weight(i) giving w_i; dlb_start is the DLB of the inputs.
template <typename Scalar, typename WeightAt>
DqAverageResult<Scalar> dqAverageFrom(std::span<const DualQuaternion<Scalar>> poses,
                                      const WeightAt& weight,
                                      const DualQuaternion<Scalar>& dlb_start,
                                      const DqAverageOptions<Scalar>& options) {
  using std::sqrt;
  using Real = RealOf<Scalar>;
  assert(!poses.empty());
  Scalar weight_sum(0);
  for (std::size_t i = 0; i < poses.size(); ++i) weight_sum += weight(i);
  const Scalar inv_weight_sum = Scalar(1) / weight_sum;

  DqAverageResult<Scalar> result;
  result.mean = dlb_start;
  for (int k = 0; k < options.max_iterations; ++k) {
    const DualQuaternion<Scalar> mean_inv = result.mean.inverse();
    Vector6<Scalar> delta = Vector6<Scalar>::Zero();
    Real scale2(1);
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const Vector6<Scalar> xi = (mean_inv * poses[i]).log();
      const Real n2 = realValue(Scalar(xi.squaredNorm()));
      if (n2 > scale2) scale2 = n2;
      delta += weight(i) * xi;
    }
    delta *= inv_weight_sum;
    result.mean = (result.mean * DualQuaternion<Scalar>::exp(delta)).normalized();
    result.iterations = k + 1;
    Real step2(0);
    for (int j = 0; j < 6; ++j) step2 += realValue(delta[j]) * realValue(delta[j]);
    result.final_step_norm = sqrt(step2);
    if (result.final_step_norm <= options.tolerance * sqrt(scale2)) {
      result.converged = true;
      break;
    }
  }
  return result;
}

}  // namespace detail

/// Weighted exponential-barycentre mean of poses (see the file comment).
template <typename Scalar>
DqAverageResult<Scalar> dqAverage(std::span<const DualQuaternion<Scalar>> poses,
                                  std::span<const Scalar> weights,
                                  const DqAverageOptions<Scalar>& options = {}) {
  assert(poses.size() == weights.size());
  return detail::dqAverageFrom(
      poses, [&](std::size_t i) -> const Scalar& { return weights[i]; },
      dlb(poses, weights, DlbPivot::kHeaviest), options);
}

/// Equal-weight mean of poses (no allocation).
template <typename Scalar>
DqAverageResult<Scalar> dqAverage(std::span<const DualQuaternion<Scalar>> poses,
                                  const DqAverageOptions<Scalar>& options = {}) {
  assert(!poses.empty());
  Vector8<Scalar> c = Vector8<Scalar>::Zero();
  const Vector4<Scalar> pivot_r = poses[0].real().coeffs();
  for (const DualQuaternion<Scalar>& q : poses) {
    c += pivot_r.dot(q.real().coeffs()) < Scalar(0) ? Vector8<Scalar>(-q.coeffs()) : q.coeffs();
  }
  const DualQuaternion<Scalar> start = DualQuaternion<Scalar>::fromCoeffs(c).normalized();
  return detail::dqAverageFrom(
      poses, [](std::size_t) { return Scalar(1); }, start, options);
}

/// std::vector convenience overloads.
template <typename Scalar>
DqAverageResult<Scalar> dqAverage(const std::vector<DualQuaternion<Scalar>>& poses,
                                  const std::vector<Scalar>& weights,
                                  const DqAverageOptions<Scalar>& options = {}) {
  return dqAverage(std::span<const DualQuaternion<Scalar>>(poses), std::span<const Scalar>(weights),
                   options);
}

template <typename Scalar>
DqAverageResult<Scalar> dqAverage(const std::vector<DualQuaternion<Scalar>>& poses,
                                  const DqAverageOptions<Scalar>& options = {}) {
  return dqAverage(std::span<const DualQuaternion<Scalar>>(poses), options);
}

}  // namespace dqpose::dq
