// NLERP: normalized linear blend of unit quaternions (the cheapest rotation interpolation).
//
//   nlerp(q0, q1, t) = ((1 - t) q0 + t s q1) / |(1 - t) q0 + t s q1|,   s = sign(q0 . q1)
//
// With s chosen so q0 . (s q1) >= 0 the blend follows the shortest way (Path::kShortest, the
// default); Path::kLong takes s = -sign(q0 . q1). NLERP traces the same great arc as SLERP but
// not at constant angular speed (the speed error is largest at t = 1/2 and grows with the
// angle); it is C-infinity in t and exactly commutative in its weights.
// Conventions: Hamilton quaternions, Eigen coefficient order [x y z w] (DESIGN.md).
#pragma once

#include <type_traits>

#include "dq/quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

/// Which way round a two-point rotation interpolation goes: the shortest rotation (angle
/// <= pi, q1 taken with q0 . q1 >= 0) or the long one (angle >= pi, q0 . q1 <= 0).
enum class Path { kShortest, kLong };

namespace detail {

/// True when x equals value and (for ceres::Jet) carries no derivative part, i.e. when an
/// interpolator may return its keyframe verbatim without losing a derivative with respect to t.
template <typename Scalar>
bool isExactly(const Scalar& x, RealOf<Scalar> value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    return x == value;
  } else {
    return x.a == value && x.v.isZero();
  }
}

/// +1 or -1: the sign that puts s * q1 on the side of q0 that `path` asks for.
template <typename Scalar>
Scalar pathSign(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1, Path path) {
  const Scalar dot = q0.coeffs().dot(q1.coeffs());
  const bool flip = path == Path::kShortest ? dot < Scalar(0) : dot > Scalar(0);
  return flip ? Scalar(-1) : Scalar(1);
}

}  // namespace detail

/// NLERP: ((1 - t) q0 + t s q1) normalized, s = +-1 chosen by `path` (see the file comment).
/// Preconditions: q0, q1 unit; for Path::kLong q1 != +-q0 (the blend passes through 0).
/// At t == 0 and t == 1 (plain values) it returns q0 and s q1 exactly.
template <typename Scalar>
Quaternion<Scalar> nlerp(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1,
                         const Scalar& t, Path path = Path::kShortest) {
  using std::sqrt;
  const Vector4<Scalar> b = detail::pathSign(q0, q1, path) * q1.coeffs();
  if (detail::isExactly(t, RealOf<Scalar>(0))) return q0;
  if (detail::isExactly(t, RealOf<Scalar>(1))) return quatFromCoeffs(b);
  const Vector4<Scalar> r = (Scalar(1) - t) * q0.coeffs() + t * b;
  return quatFromCoeffs(Vector4<Scalar>(r / sqrt(r.squaredNorm())));
}

/// NLERP of the sign-aligned unit keys a, b at u in [0, 1] (no path choice: the keys' own
/// signs) and, if omega_body != nullptr, its body angular velocity [rad/s] for a blend lasting
/// dt seconds. With c = (1 - u) a + u b, r = c / |c|:
///   r' = (c' - r (r . c')) / |c|  (c' = b - a per unit u),   omega_body = 2 vec(r^* r') / dt.
template <typename Scalar>
inline Quaternion<Scalar> nlerpAligned(const Quaternion<Scalar>& a, const Quaternion<Scalar>& b,
                                       double u, const Scalar& dt,
                                       Vector3<Scalar>* omega_body = nullptr) {
  using std::sqrt;
  const Vector4<Scalar> ca = a.coeffs(), cb = b.coeffs();
  const Vector4<Scalar> c = Scalar(1 - u) * ca + Scalar(u) * cb;
  const Scalar inv_norm = Scalar(1) / sqrt(c.squaredNorm());
  const Vector4<Scalar> r = c * inv_norm;
  if (omega_body != nullptr) {
    const Vector4<Scalar> dc = cb - ca;
    const Vector4<Scalar> dr = (dc - r * r.dot(dc)) * inv_norm;
    *omega_body = twiceVecConjProduct(r, dr) / dt;
  }
  return quatFromCoeffs(r);
}

}  // namespace dqpose::dq
