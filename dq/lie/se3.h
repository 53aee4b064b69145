// The rigid-motion group SE(3) on unit dual quaternions, with the Lie-group interface of
// dq/lie/so3.h (see there), for the generic spline and interpolation code.
//
//   Element: unit dual quaternion q = r + eps d of a_T_b (q and -q are the same pose);
//   Tangent: twist xi = [v; omega] in R^6 (linear first);  Matrix: 6x6.
//   exp / log: DualQuaternion::exp / log (|omega| <= pi, q and -q alike),
//   compose(a, b) = r_a r_b + eps (r_a d_b + d_a r_b) written out,  inverse(a) = a^*,
//   Ad = [R, [t]x R; 0, R],  ad([v; w]) = [[w]x, [v]x; 0, [w]x],  [a, b] = ad(a) b,
//   exp(xi + e) ~= exp(xi) exp(Jr(xi) e),  log(exp(d) exp(e)) ~= d + Jr^-1(d) e,
//   log(exp(-e) exp(d)) ~= d - Jl^-1(d) e,  Jr(xi) = Jl(-xi),  Jl(xi) = Ad(exp(xi)) Jr(xi).
// With xi = [rho; phi] (Barfoot, "State Estimation for Robotics", Eq. 7.85-7.86):
//   Jl(xi) = [ J(phi)  Q(rho, phi) ]      Jl^-1(xi) = [ J^-1  -J^-1 Q J^-1 ]
//            [ 0       J(phi)      ]                  [ 0      J^-1        ]
// where J is the SO3 left Jacobian. Jl(xi) = sum_n ad(xi)^n / (n+1)!, and ad(xi) = ad(phi) +
// eps ad(rho) is a dual-number matrix, so Q is the directional derivative of J along rho:
//   J(phi) = I + A(y) [phi]x + B(y) [phi]x^2,   y = |phi|^2,
//   Q      = A [rho]x + B ([rho]x [phi]x + [phi]x [rho]x) + 2 (phi . rho) (A'(y) [phi]x + B'(y)
//   [phi]x^2)
//          = [A rho + y1 A' phi]x + B (rho phi^T + phi rho^T - y1 I) + y1 B' (phi phi^T - y I),
// y1 = 2 phi.rho, A = (1 - cos th)/th^2, B = (th - sin th)/th^3 and their y-derivatives A', B'
// (dq/scalar.h). This equals Barfoot's Q (his phi^ rho^ phi^ terms collapse by
// a^ b^ a^ = -(a.b) a^) with fewer products; Q(-rho, -phi) = Q^T.
// Every matrix the spline recurrences build from these (Ad, ad, Jr, Jr^-1, Jl^-1, products and
// sums) has the "dual" block form [A B; 0 A] (the SE3 objects are the SO3 ones over dual numbers
// A + eps B), which mul and apply exploit (3 instead of 8 3x3 products): they read the top
// blocks only and return that form.
#pragma once

#include "dq/detail/polynomial.h"
#include "dq/detail/small_matrix.h"
#include "dq/dual_quaternion.h"
#include "dq/lie/so3.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

namespace detail {

/// kJrInvSeries rounded to Real, for Estrin evaluation.
template <typename Real>
inline constexpr auto kJrInvSeriesAs = roundedSeries<Real>(kJrInvSeries);

/// jrInvCoefficient(y) = 1/x^2 - cot(x/2)/(2x), x^2 = y, with the same series, threshold and
/// closed form, but the 22-term series by Estrin's scheme (a tree of depth 5 instead of
/// Horner's chain of 21 dependent multiply-adds, the longest latency in jacobianInverses).
/// Agrees with jrInvCoefficient to a few ulp (tested).
template <typename Scalar>
Scalar jrInvCoefficientEstrin(const Scalar& y) {
  if (y < Scalar(kJrInvSeriesMaxX2<Scalar>)) return estrin(y, kJrInvSeriesAs<RealOf<Scalar>>);
  return jrInvCoefficient(y);
}

/// The coefficient functions of the SE3 Jacobians at y = |phi|^2 (file comment):
///   a = (1 - cos x)/x^2,  b = (x - sin x)/x^3,  da = da/dy,  db = db/dy   (x = sqrt(y)).
template <typename Scalar>
struct Se3Coefficients {
  Scalar a, b, da, db;
};

template <typename Scalar>
Se3Coefficients<Scalar> se3Coefficients(const Scalar& y) {
  const JacobianCoefficientDerivatives<Scalar> d = jacobianCoefficientDerivatives(y);
  return {oneMinusCosOverX2(y), xMinusSinOverX3(y), d.one_minus_cos, d.x_minus_sin};
}

}  // namespace detail

template <typename ScalarT>
struct Se3Group {
  using Scalar = ScalarT;
  static constexpr int kDof = 6;         ///< tangent dimension
  static constexpr int kParameters = 8;  ///< stored coefficients [r.x r.y r.z r.w d.x d.y d.z d.w]
  using Element = DualQuaternion<Scalar>;
  using Tangent = Vector6<Scalar>;
  using Matrix = Matrix6<Scalar>;

  static Element identity() { return Element::identity(); }
  /// DualQuaternion::exp (any |omega|, series near 0, exact for pure translations).
  static Element exp(const Tangent& v) { return Element::exp(v); }
  /// DualQuaternion::log (|omega| <= pi, a and -a alike).
  static Tangent log(const Element& a) { return a.log(); }

  /// a b = r_a r_b + eps (r_a d_b + d_a r_b), with the written-out Hamilton product of So3Group.
  static Element compose(const Element& a, const Element& b) {
    using Q = So3Group<Scalar>;
    const Quaternion<Scalar> r = Q::compose(a.real(), b.real());
    const Quaternion<Scalar> d1 = Q::compose(a.real(), b.dual());
    const Quaternion<Scalar> d2 = Q::compose(a.dual(), b.real());
    return Element(r, quatFromXyzw(Scalar(d1.x() + d2.x()), Scalar(d1.y() + d2.y()),
                                   Scalar(d1.z() + d2.z()), Scalar(d1.w() + d2.w())));
  }
  /// a^-1 = a^* (a unit).
  static Element inverse(const Element& a) { return a.quaternionConjugate(); }
  /// a^-1 b.
  static Element between(const Element& a, const Element& b) { return compose(inverse(a), b); }
  /// x exp(d).
  static Element plus(const Element& x, const Tangent& d) { return compose(x, exp(d)); }

  /// -a: the same pose, the other sign.
  static Element antipode(const Element& a) { return -a; }
  /// True when b lies in the other hemisphere than a (real parts' dot < 0).
  static bool oppositeSign(const Element& a, const Element& b) {
    return a.real().coeffs().dot(b.real().coeffs()) < Scalar(0);
  }

  /// The element stored at p as [r.x r.y r.z r.w d.x d.y d.z d.w] (DualQuaternion::coeffs()).
  static Element fromParameters(const Scalar* p) {
    return Element(quatFromXyzw(p[0], p[1], p[2], p[3]), quatFromXyzw(p[4], p[5], p[6], p[7]));
  }

  /// Ad(a) = [R, [t]x R; 0, R].
  static Matrix adjoint(const Element& a) { return a.adjoint(); }
  /// Ad(a^-1) = [R^T, -R^T [t]x; 0, R^T] for a = (R, t) unit, written out.
  static Matrix adjointInverse(const Element& a) {
    const Matrix3<Scalar> rt = So3Group<Scalar>::adjointInverse(a.real());  // R^T
    const Vector3<Scalar> t = a.translation();
    Matrix m;
    for (int i = 0; i < 3; ++i) {
      // -R^T [t]x: column j is -R^T (t x e_j) = R^T (e_j x t).
      m(i, 3) = rt(i, 2) * t[1] - rt(i, 1) * t[2];  // e_x x t = (0, -t_z, t_y)
      m(i, 4) = rt(i, 0) * t[2] - rt(i, 2) * t[0];  // e_y x t = (t_z, 0, -t_x)
      m(i, 5) = rt(i, 1) * t[0] - rt(i, 0) * t[1];  // e_z x t = (-t_y, t_x, 0)
    }
    detail::setDualFormDiagonal(m, rt);
    return m;
  }

  /// ad([v; w]) = [[w]x, [v]x; 0, [w]x], written out.
  static Matrix ad(const Tangent& x) {
    Matrix m;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) m(i + 3, j) = Scalar(0);
    for (int o = 0; o < 6; o += 3) {  // diagonal blocks [w]x
      m(o, o) = m(o + 1, o + 1) = m(o + 2, o + 2) = Scalar(0);
      m(o, o + 1) = -x[5];
      m(o, o + 2) = x[4];
      m(o + 1, o) = x[5];
      m(o + 1, o + 2) = -x[3];
      m(o + 2, o) = -x[4];
      m(o + 2, o + 1) = x[3];
    }
    m(0, 3) = m(1, 4) = m(2, 5) = Scalar(0);  // [v]x
    m(0, 4) = -x[2];
    m(0, 5) = x[1];
    m(1, 3) = x[2];
    m(1, 5) = -x[0];
    m(2, 3) = -x[1];
    m(2, 4) = x[0];
    return m;
  }

  /// [a, b] = ad(a) b = [w_a x v_b + v_a x w_b; w_a x w_b].
  static Tangent bracket(const Tangent& a, const Tangent& b) {
    Tangent out;
    out[0] = a[4] * b[2] - a[5] * b[1] + a[1] * b[5] - a[2] * b[4];
    out[1] = a[5] * b[0] - a[3] * b[2] + a[2] * b[3] - a[0] * b[5];
    out[2] = a[3] * b[1] - a[4] * b[0] + a[0] * b[4] - a[1] * b[3];
    out[3] = a[4] * b[5] - a[5] * b[4];
    out[4] = a[5] * b[3] - a[3] * b[5];
    out[5] = a[3] * b[4] - a[4] * b[3];
    return out;
  }

  /// a b and m v for dual-form matrices (file comment; detail/small_matrix.h).
  EIGEN_ALWAYS_INLINE static Matrix mul(const Matrix& a, const Matrix& b) {
    return detail::mulDualForm(a, b);
  }
  EIGEN_ALWAYS_INLINE static Tangent apply(const Matrix& m, const Tangent& x) {
    return detail::applyDualForm(m, x);
  }

  /// Jr([rho; phi]) = [J, Q^T; 0, J] with J = I - A [phi]x + B [phi]x^2 the SO3 right Jacobian
  /// and Q = Q(rho, phi) (file comment), entry-wise.
  static Matrix rightJacobian(const Tangent& xi) {
    const Vector3<Scalar> rho = xi.template head<3>(), phi = xi.template tail<3>();
    const Scalar y = phi.squaredNorm();
    const detail::Se3Coefficients<Scalar> k = detail::se3Coefficients(y);
    const Matrix3<Scalar> q = qMatrix(rho, phi, y, k);
    Matrix m;
    detail::setDualFormDiagonal(m, detail::so3Matrix(Scalar(-k.a), k.b, phi, y));
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) m(i, j + 3) = q(j, i);
    return m;
  }
  /// Jl(xi) = Jr(-xi).
  static Matrix leftJacobian(const Tangent& xi) { return rightJacobian(Tangent(-xi)); }

  /// Jl^-1(xi) = [Ji, -Ji Q Ji; 0, Ji] (Ji = SO3 Jl^-1(phi), Q = Q(rho, phi)) and
  /// Jr^-1(xi) = Jl^-1(-xi) = [Ji^T, -(Ji Q Ji)^T; 0, Ji^T] (block-wise transposes, since
  /// Q(-rho, -phi) = Q^T), entry-wise. Valid for |phi| < 2 pi.
  static void jacobianInverses(const Tangent& xi, Matrix* jr_inv, Matrix* jl_inv) {
    Matrix3<Scalar> ji, top;
    inverseBlocks(xi, &ji, &top);
    Matrix& l = *jl_inv;
    Matrix& r = *jr_inv;
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) {
        l(i, j) = l(i + 3, j + 3) = ji(i, j);
        r(i, j) = r(i + 3, j + 3) = ji(j, i);
        l(i, j + 3) = -top(i, j);
        r(i, j + 3) = -top(j, i);
        l(i + 3, j) = r(i + 3, j) = Scalar(0);
      }
    }
  }
  /// Jr^-1(xi) and Jl^-1(xi) alone (the values of jacobianInverses).
  static Matrix rightJacobianInverse(const Tangent& xi) {
    Matrix jr, jl;
    jacobianInverses(xi, &jr, &jl);
    return jr;
  }
  static Matrix leftJacobianInverse(const Tangent& xi) {
    Matrix jr, jl;
    jacobianInverses(xi, &jr, &jl);
    return jl;
  }

  /// Barfoot's Q(rho, phi) (file comment) given y = |phi|^2 and its coefficients, entry-wise.
  static Matrix3<Scalar> qMatrix(const Vector3<Scalar>& rho, const Vector3<Scalar>& phi,
                                 const Scalar& y, const detail::Se3Coefficients<Scalar>& k) {
    const Scalar a = k.a, b = k.b;
    const Scalar y1 = Scalar(2) * phi.dot(rho);
    const Scalar c = y1 * k.db;
    const Scalar e = y1 * k.da;
    const Scalar diag = -(b * y1 + c * y);
    const Scalar s0 = a * rho[0] + e * phi[0], s1 = a * rho[1] + e * phi[1],
                 s2 = a * rho[2] + e * phi[2];
    Matrix3<Scalar> q;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        q(i, j) = b * (rho[i] * phi[j] + phi[i] * rho[j]) + c * phi[i] * phi[j];
    q(0, 0) += diag;
    q(1, 1) += diag;
    q(2, 2) += diag;
    q(0, 1) -= s2;
    q(0, 2) += s1;
    q(1, 0) += s2;
    q(1, 2) -= s0;
    q(2, 0) -= s1;
    q(2, 1) += s0;
    return q;
  }

 private:
  /// Ji = SO3 Jl^-1(phi) and Ji Q Ji of the inverse Jacobians.
  static void inverseBlocks(const Tangent& xi, Matrix3<Scalar>* ji, Matrix3<Scalar>* top) {
    using Q3 = So3Group<Scalar>;
    const Vector3<Scalar> rho = xi.template head<3>(), phi = xi.template tail<3>();
    const Scalar y = phi.squaredNorm();
    const detail::Se3Coefficients<Scalar> k = detail::se3Coefficients(y);
    *ji = detail::so3Matrix(Scalar(-0.5), detail::jrInvCoefficientEstrin(y), phi, y);  // Jl^-1(phi)
    const Matrix3<Scalar> q = qMatrix(rho, phi, y, k);
    *top = Q3::mul(Q3::mul(*ji, q), *ji);
  }
};

}  // namespace dqpose::dq
