// Unit-quaternion exponential, logarithm and power, and the SO3 Jacobians of exp.
//
// Rotation vectors: phi = theta * axis, theta in radians (the FULL rotation angle).
//   quatExp(phi) = (cos(theta/2), sin(theta/2) * axis)          (w, xyz)
//   quatLog(q)   = phi with |phi| <= pi, for q and -q alike (the rotation's log)
//   quatPow(q,t) = quatExp(t * quatLog(q))
// Jacobians (Sophus / Forster et al. convention):
//   quatExp(phi + d) ~= quatExp(phi) * quatExp(rightJacobian(phi) d)
//   quatExp(phi + d) ~= quatExp(leftJacobian(phi) d) * quatExp(phi)
// All functions are smooth for ceres::Jet at phi = 0 (they take |phi|^2, never |phi|).
#pragma once

#include "dq/detail/polynomial.h"
#include "dq/detail/small_matrix.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

/// Unit quaternion of the rotation vector phi: (cos(theta/2), sin(theta/2)/theta * phi).
/// sin(theta/2)/theta = sinc(theta/2)/2 and cos(theta/2) with the series of sincFromSquared /
/// cosFromSquared below kSincSeriesMaxX2 (smooth for Jets at 0), else from one sqrt and the
/// sin and cos of the same half angle (one sincos call): bit for bit the values of
/// sincFromSquared and cosFromSquared, 1.6x faster than calling them (bench_dq_rotation).
template <typename Derived>
Quaternion<typename Derived::Scalar> quatExp(const Eigen::MatrixBase<Derived>& phi) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  using Scalar = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Scalar half2 = Scalar(0.25) * phi.squaredNorm();
  Scalar s, c;  // sin(theta/2) / theta, cos(theta/2)
  if (half2 < Scalar(kSincSeriesMaxX2<Scalar>)) {
    s = Scalar(0.5) * detail::horner(half2, kSincSeries);
    c = detail::horner(half2, kCosSeries);
  } else {
    const Scalar h = sqrt(half2);
    s = Scalar(0.5) * sin(h) / h;
    c = cos(h);
  }
  return quatFromXyzw(Scalar(s * phi[0]), Scalar(s * phi[1]), Scalar(s * phi[2]), c);
}

/// Rotation vector of q (any norm > 0; q and -q give the same result), |result| <= pi.
///   theta = 2 atan2(|v|, |w|),  phi = theta / |v| * sign(w) v
/// atan2, not acos: exact to a few ulp for every angle, no clamping, smooth for Jets at 0.
/// At w == 0 exactly (theta == pi) the sign of v is kept.
template <typename Scalar>
Vector3<Scalar> quatLog(const Quaternion<Scalar>& q) {
  const Scalar n2 = q.vec().squaredNorm();
  const bool flip = q.w() < Scalar(0);
  const Scalar w = flip ? Scalar(-q.w()) : q.w();
  const Scalar k = Scalar(2) * atan2OverX(n2, w);
  return (flip ? Scalar(-k) : k) * q.vec();
}

/// q^t = exp(t log q): the rotation scaled by t along the shortest way (|angle| <= pi).
template <typename Scalar>
Quaternion<Scalar> quatPow(const Quaternion<Scalar>& q, const Scalar& t) {
  return quatExp(Vector3<Scalar>(t * quatLog(q)));
}

/// Rotation angle of q in [0, pi]: 2 atan2(|v|, |w|).
template <typename Scalar>
Scalar rotationAngle(const Quaternion<Scalar>& q) {
  using std::abs;
  using std::atan2;
  using std::sqrt;
  return Scalar(2) * atan2(sqrt(q.vec().squaredNorm()), abs(q.w()));
}

/// Right Jacobian of SO3 exp:
///   Jr(phi) = I - (1 - cos theta)/theta^2 [phi]x + (theta - sin theta)/theta^3 [phi]x^2
/// (Chirikjian; Forster et al. 2017 Eq. 8), entry-wise with [phi]x^2 = phi phi^T - theta^2 I.
/// Jl(phi) = Jr(-phi) = Jr(phi)^T.
template <typename Derived>
Matrix3<typename Derived::Scalar> rightJacobian(const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  const Vector3<Scalar> v = phi;
  const Scalar theta2 = v.squaredNorm();
  return detail::so3Matrix(Scalar(-oneMinusCosOverX2(theta2)), xMinusSinOverX3(theta2), v, theta2);
}

/// Left Jacobian of SO3 exp: Jl(phi) = Jr(-phi) = I + (1 - cos)/theta^2 [phi]x + (theta -
/// sin)/theta^3 [phi]x^2.
template <typename Derived>
Matrix3<typename Derived::Scalar> leftJacobian(const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  const Vector3<Scalar> v = phi;
  const Scalar theta2 = v.squaredNorm();
  return detail::so3Matrix(oneMinusCosOverX2(theta2), xMinusSinOverX3(theta2), v, theta2);
}

/// Inverse right Jacobian: Jr^-1(phi) = I + 1/2 [phi]x + (1/theta^2 - cot(theta/2)/(2 theta))
/// [phi]x^2, valid for theta < 2 pi (quatLog returns theta <= pi).
template <typename Derived>
Matrix3<typename Derived::Scalar> rightJacobianInverse(const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  const Scalar theta2 = phi.squaredNorm();
  const Matrix3<Scalar> K = hat(phi);
  return Matrix3<Scalar>::Identity() + Scalar(0.5) * K + jrInvCoefficient(theta2) * K * K;
}

/// Inverse left Jacobian: Jl^-1(phi) = Jr^-1(-phi) = Jr^-1(phi)^T.
template <typename Derived>
Matrix3<typename Derived::Scalar> leftJacobianInverse(const Eigen::MatrixBase<Derived>& phi) {
  return rightJacobianInverse(phi).transpose();
}

}  // namespace dqpose::dq
