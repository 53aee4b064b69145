// The rotation group SO(3) on unit quaternions, with the Lie-group interface every group of
// dq/lie/ has (Sophus / manif style), written for the generic code above it: the cumulative
// splines (dq/spline/) and the interpolation solve.
//
//   Element: unit quaternion q (q and -q are the same rotation);  Tangent: rotation vector
//   phi = theta * axis in R^3 (body frame when used on the right);  Matrix: 3x3.
//   exp(phi) = quatExp(phi),  log(q) = quatLog(q) (|phi| <= pi, q and -q alike),
//   compose(a, b) = a b,  inverse(a) = a^*,  between(a, b) = a^-1 b,  plus(x, d) = x exp(d),
//   Ad(q) = R(q),  ad(v) = [v]x,  [v, w] = v x w,
//   exp(v + e) ~= exp(v) exp(Jr(v) e),  log(exp(d) exp(e)) ~= d + Jr^-1(d) e,
//   log(exp(-e) exp(d)) ~= d - Jl^-1(d) e,  Jl(v) = Jr(-v) = Jr(v)^T.
// Two products: compose is the Hamilton product written out (it inlines in the spline
// recurrences); between and plus use Eigen's quaternion product (SIMD for float and double),
// as the spline increments and the interpolation solve always have. The two round differently
// in the last bit; the outputs built on each are regression-tested bit for bit, so each keeps
// its own. Likewise rightJacobianInverse is the matrix expression of dq/exp_log.h (the
// interpolation solve's), jacobianInverses the entry-wise pair of the spline chain rule; they
// agree to a few ulp (tests/dq/test_lie_group.cpp).
#pragma once

#include "dq/detail/small_matrix.h"
#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

template <typename ScalarT>
struct So3Group {
  using Scalar = ScalarT;
  static constexpr int kDof = 3;         ///< tangent dimension
  static constexpr int kParameters = 4;  ///< stored coefficients [x y z w]
  using Element = Quaternion<Scalar>;
  using Tangent = Vector3<Scalar>;
  using Matrix = Matrix3<Scalar>;

  static Element identity() { return quatIdentity<Scalar>(); }
  static Element exp(const Tangent& v) { return quatExp(v); }
  static Tangent log(const Element& a) { return quatLog(a); }

  /// Hamilton product a b, written out (inlines; Eigen's quat_product often is not).
  static Element compose(const Element& a, const Element& b) {
    return quatFromXyzw(Scalar(a.w() * b.x() + a.x() * b.w() + a.y() * b.z() - a.z() * b.y()),
                        Scalar(a.w() * b.y() - a.x() * b.z() + a.y() * b.w() + a.z() * b.x()),
                        Scalar(a.w() * b.z() + a.x() * b.y() - a.y() * b.x() + a.z() * b.w()),
                        Scalar(a.w() * b.w() - a.x() * b.x() - a.y() * b.y() - a.z() * b.z()));
  }
  /// a^-1 = a^* (a unit).
  static Element inverse(const Element& a) { return a.conjugate(); }
  /// a^-1 b by Eigen's product (see the file comment).
  static Element between(const Element& a, const Element& b) { return Element(a.conjugate() * b); }
  /// x exp(d) by Eigen's product (see the file comment).
  static Element plus(const Element& x, const Tangent& d) { return Element(x * exp(d)); }

  /// -a: the same rotation, the other sign.
  static Element antipode(const Element& a) { return negated(a); }
  /// True when b lies in the other hemisphere than a (a . b < 0).
  static bool oppositeSign(const Element& a, const Element& b) {
    return a.coeffs().dot(b.coeffs()) < Scalar(0);
  }

  /// The element stored at p as [x y z w] (Ceres parameter blocks, Eigen's coeffs()).
  static Element fromParameters(const Scalar* p) { return quatFromXyzw(p[0], p[1], p[2], p[3]); }

  /// Ad(a) = R(a), the rotation matrix.
  static Matrix adjoint(const Element& a) { return adjointInverse(a).transpose(); }
  /// Ad(a^-1) = R(a)^T (a unit), written out.
  static Matrix adjointInverse(const Element& q) {
    const Scalar x2 = q.x() + q.x(), y2 = q.y() + q.y(), z2 = q.z() + q.z();
    const Scalar wx = q.w() * x2, wy = q.w() * y2, wz = q.w() * z2;
    const Scalar xx = q.x() * x2, xy = q.x() * y2, xz = q.x() * z2;
    const Scalar yy = q.y() * y2, yz = q.y() * z2, zz = q.z() * z2;
    Matrix rt;                                      // transpose of the rotation matrix of q
    rt << Scalar(1) - (yy + zz), xy + wz, xz - wy,  //
        xy - wz, Scalar(1) - (xx + zz), yz + wx,    //
        xz + wy, yz - wx, Scalar(1) - (xx + yy);
    return rt;
  }
  /// ad(v) = [v]x: ad(v) w = [v, w].
  static Matrix ad(const Tangent& v) { return hat(v); }
  /// Lie bracket [v, w] = v x w.
  static Tangent bracket(const Tangent& v, const Tangent& w) { return v.cross(w); }

  /// a b and m v for the group's matrices, written out (detail/small_matrix.h).
  EIGEN_ALWAYS_INLINE static Matrix mul(const Matrix& a, const Matrix& b) {
    return detail::mul3(a, b);
  }
  EIGEN_ALWAYS_INLINE static Tangent apply(const Matrix& m, const Tangent& v) {
    return detail::apply3(m, v);
  }

  /// Jr(v), Jl(v) (dq/exp_log.h, entry-wise).
  static Matrix rightJacobian(const Tangent& v) { return dq::rightJacobian(v); }
  static Matrix leftJacobian(const Tangent& v) { return dq::leftJacobian(v); }
  /// Jr^-1(v) and Jl^-1(v) = Jr^-1(v)^T (dq/exp_log.h), valid for |v| < 2 pi.
  static Matrix rightJacobianInverse(const Tangent& v) { return dq::rightJacobianInverse(v); }
  static Matrix leftJacobianInverse(const Tangent& v) { return dq::leftJacobianInverse(v); }
  /// Jr^-1(v) = I + 1/2 [v]x + c(t^2) [v]x^2 and Jl^-1(v) = Jr^-1(v)^T together, entry-wise.
  static void jacobianInverses(const Tangent& v, Matrix* jr_inv, Matrix* jl_inv) {
    const Scalar t2 = v.squaredNorm();
    *jr_inv = detail::so3Matrix(Scalar(0.5), jrInvCoefficient(t2), v, t2);
    *jl_inv = jr_inv->transpose();
  }
};

}  // namespace dqpose::dq
