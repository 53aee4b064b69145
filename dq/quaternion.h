// Unit-quaternion basics: the ONE place that builds Eigen quaternions from four scalars,
// the skew (hat) operator, and small helpers every other dq header uses.
//
// Conventions (DESIGN.md): Hamilton product, unit norm, files store x y z w. Eigen's
// Quaternion(w, x, y, z) constructor takes w first but stores [x y z w]; call it only here.
#pragma once

#include "dq/matrix_types.h"
#include "dq/scalar.h"

namespace dqpose::dq {

/// Quaternion from x, y, z, w (the file order).
template <typename Scalar>
Quaternion<Scalar> quatFromXyzw(const Scalar& x, const Scalar& y, const Scalar& z,
                                const Scalar& w) {
  return Quaternion<Scalar>(w, x, y, z);
}

/// Quaternion from w, x, y, z (EuRoC order).
template <typename Scalar>
Quaternion<Scalar> quatFromWxyz(const Scalar& w, const Scalar& x, const Scalar& y,
                                const Scalar& z) {
  return Quaternion<Scalar>(w, x, y, z);
}

/// Quaternion from its coefficient vector [x y z w].
template <typename Derived>
Quaternion<typename Derived::Scalar> quatFromCoeffs(const Eigen::MatrixBase<Derived>& xyzw) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 4);
  return quatFromXyzw(xyzw[0], xyzw[1], xyzw[2], xyzw[3]);
}

/// Pure quaternion (0, v).
template <typename Derived>
Quaternion<typename Derived::Scalar> pureQuat(const Eigen::MatrixBase<Derived>& v) {
  using Scalar = typename Derived::Scalar;
  return quatFromXyzw(Scalar(v[0]), Scalar(v[1]), Scalar(v[2]), Scalar(0));
}

/// The identity rotation.
template <typename Scalar>
Quaternion<Scalar> quatIdentity() {
  return quatFromXyzw(Scalar(0), Scalar(0), Scalar(0), Scalar(1));
}

/// Cast a quaternion to another scalar type (works for Jets, unlike some Eigen casts).
template <typename To, typename From>
Quaternion<To> quatCast(const Quaternion<From>& q) {
  return quatFromXyzw(To(q.x()), To(q.y()), To(q.z()), To(q.w()));
}

/// hat(v) = [v]x, the skew matrix with hat(a) b = a x b.
template <typename Derived>
Matrix3<typename Derived::Scalar> hat(const Eigen::MatrixBase<Derived>& v) {
  using Scalar = typename Derived::Scalar;
  Matrix3<Scalar> m;
  m << Scalar(0), -v[2], v[1],  //
      v[2], Scalar(0), -v[0],   //
      -v[1], v[0], Scalar(0);
  return m;
}

/// q with w >= 0 (same rotation). At w == 0 exactly the sign is kept.
template <typename Scalar>
Quaternion<Scalar> positiveW(const Quaternion<Scalar>& q) {
  if (q.w() < Scalar(0))
    return quatFromXyzw(Scalar(-q.x()), Scalar(-q.y()), Scalar(-q.z()), Scalar(-q.w()));
  return q;
}

/// -q (the same rotation, the antipodal unit quaternion).
template <typename Scalar>
Quaternion<Scalar> negated(const Quaternion<Scalar>& q) {
  return quatFromXyzw(Scalar(-q.x()), Scalar(-q.y()), Scalar(-q.z()), Scalar(-q.w()));
}

/// 2 vec(a^* b) for quaternions given as 4-vectors [x y z w] (any norm).
template <typename Scalar>
Vector3<Scalar> twiceVecConjProduct(const Vector4<Scalar>& a, const Vector4<Scalar>& b) {
  const Vector3<Scalar> av = a.template head<3>(), bv = b.template head<3>();
  return Scalar(2) * (a[3] * bv - b[3] * av - av.cross(bv));
}

/// 2 vec(a b^*) for 4-vectors [x y z w].
template <typename Scalar>
Vector3<Scalar> twiceVecProductConj(const Vector4<Scalar>& a, const Vector4<Scalar>& b) {
  const Vector3<Scalar> av = a.template head<3>(), bv = b.template head<3>();
  return Scalar(2) * (b[3] * av - a[3] * bv - av.cross(bv));
}

}  // namespace dqpose::dq
