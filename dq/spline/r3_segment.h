// Cumulative B-spline in R^3, for one segment: position, velocity, acceleration and their
// Jacobians w.r.t. the K control points (which are just the basis weights).
//
//   p(t) = p_0 + sum_{j=1}^{K-1} lambda_j(t) (p_j - p_{j-1}) = sum_{i=0}^{K-1} B_i(t) p_i
//   v(t) = sum_j lambda'_j (p_j - p_{j-1}),   a(t) = sum_j lambda''_j (p_j - p_{j-1})
// (the vector-space instance of the cumulative form, Kim et al. 1995; Sommer et al. 2020),
// B_i = lambda_i - lambda_{i+1} (lambda_0 = 1, lambda_K = 0). Control points of the segment are
// indexed 0 .. K-1 = spline control points s .. s+K-1. Time and basis double, points Scalar.
#pragma once

#include <array>

#include "dq/quaternion.h"
#include "dq/spline/basis.h"

namespace dqpose::dq {

/// Position [m], velocity [m/s] and acceleration [m/s^2] at one time (the control points' frame).
template <typename Scalar>
struct R3Sample {
  Vector3<Scalar> position;
  Vector3<Scalar> velocity;
  Vector3<Scalar> acceleration;
};

/// Jacobians of one R3 segment w.r.t. its K control points, in the same shape as So3Jacobians
/// but scalar: d position / d p_i = position[i] * I3 (likewise velocity, acceleration); the
/// weights are the non-cumulative basis B_i(t), B_i'(t), B_i''(t). They do not depend on the
/// control points, so they are double for every Scalar.
template <int K>
struct R3Jacobians {
  std::array<double, K> position{};
  std::array<double, K> velocity{};
  std::array<double, K> acceleration{};
  /// The 3x3 block d position / d p_i = position[i] I.
  Eigen::Matrix3d positionMatrix(int i) const { return position[i] * Eigen::Matrix3d::Identity(); }
  Eigen::Matrix3d velocityMatrix(int i) const { return velocity[i] * Eigen::Matrix3d::Identity(); }
  Eigen::Matrix3d accelerationMatrix(int i) const {
    return acceleration[i] * Eigen::Matrix3d::Identity();
  }
};

/// Control-point weights of one segment (the Jacobians): B = basisFromCumulative(lambda) etc.
template <int K>
R3Jacobians<K> r3SegmentJacobians(const CumulativeBasis<K>& b) {
  return {basisFromCumulative<K>(b.value), basisFromCumulative<K>(b.d1),
          basisFromCumulative<K>(b.d2)};
}

/// One R3 segment from its K control points: p, and for derivatives >= 1 v, >= 2 a (others
/// zero); jac (optional) gets the weights of the requested outputs. O(K).
template <int K, typename Scalar>
R3Sample<Scalar> r3SegmentEvaluate(const std::array<Vector3<Scalar>, K>& ctrl,
                                   const CumulativeBasis<K>& b, int derivatives = 2,
                                   R3Jacobians<K>* jac = nullptr) {
  R3Sample<Scalar> out;
  out.position = ctrl[0];
  out.velocity.setZero();
  out.acceleration.setZero();
  for (int j = 1; j < K; ++j) {
    const Vector3<Scalar> diff = ctrl[j] - ctrl[j - 1];
    out.position += Scalar(b.value[j]) * diff;
    if (derivatives >= 1) out.velocity += Scalar(b.d1[j]) * diff;
    if (derivatives >= 2) out.acceleration += Scalar(b.d2[j]) * diff;
  }
  if (jac != nullptr) {
    *jac = R3Jacobians<K>{};
    jac->position = basisFromCumulative<K>(b.value);
    if (derivatives >= 1) jac->velocity = basisFromCumulative<K>(b.d1);
    if (derivatives >= 2) jac->acceleration = basisFromCumulative<K>(b.d2);
  }
  return out;
}

/// Same, with the control points as K pointers to [x y z] (Ceres parameter blocks).
template <int K, typename Scalar>
R3Sample<Scalar> r3SegmentEvaluate(const Scalar* const* ctrl_xyz, const CumulativeBasis<K>& b,
                                   int derivatives = 2, R3Jacobians<K>* jac = nullptr) {
  std::array<Vector3<Scalar>, K> ctrl;
  for (int i = 0; i < K; ++i)
    ctrl[i] = Vector3<Scalar>(ctrl_xyz[i][0], ctrl_xyz[i][1], ctrl_xyz[i][2]);
  return r3SegmentEvaluate<K, Scalar>(ctrl, b, derivatives, jac);
}

}  // namespace dqpose::dq
