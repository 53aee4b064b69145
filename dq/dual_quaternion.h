// Unit dual quaternions: rigid motions a_T_b as q = r + eps d, with their exp, log and pow.
//
// Conventions (DESIGN.md):
//   q = r + eps d,  d = 1/2 (0, t) * r,  r unit (Hamilton), eps^2 = 0.
//   The pose a_T_b maps points of b into a: p_a = R(r) p_b + t.
//   Twists / se3 tangent vectors are Vector6 [v; omega] (linear first, angular second, the
//   Sophus / manif order). exp(xi) has rotation quatExp(omega) and translation V(omega) v,
//     V(omega) = I + (1 - cos th)/th^2 [omega]x + (th - sin th)/th^3 [omega]x^2,  th = |omega|.
//   8-vector coefficients: [r.x r.y r.z r.w d.x d.y d.z d.w] (Eigen's x y z w order, twice).
//
// exp / log work on the pure dual quaternion a = (omega + eps v) / 2 with dual functions of
// its dual square y = a.a = th^2/4 + eps (omega . v)/2 (f(y0 + eps y1) = f(y0) + eps y1 f'(y0)):
//   exp(a) = C(y) + S(y) a,   C(y) = cos(sqrt y),  S(y) = sin(sqrt y)/sqrt(y),
//   C'(y) = -S/2,  S'(y) = -D/2,  D(y) = (S - C)/y = (sinc x - cos x)/x^2  (x = th/2).
// Every coefficient is a function of y0 = th^2/4 (never of th), with a series branch near 0, so
// exp/log/pow are smooth for ceres::Jet at th = 0 and exact for pure translations. The closed
// forms used at and above each threshold agree with the series to a few ulp (tested).
// References: Kavan, Collins, Zara, O'Sullivan, "Geometric skinning with approximate dual
// quaternion blending", ACM TOG 2008 (Sec. 2-3); Selig, "Geometric Fundamentals of Robotics"
// (exp of dual vectors); Barfoot, "State Estimation for Robotics" Sec. 7.1 (SE3 exp, V).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "dq/detail/polynomial.h"
#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

/// The 8 coefficients [r.x r.y r.z r.w d.x d.y d.z d.w] and the homogeneous 4x4 matrix.
template <typename Scalar>
using Vector8 = VectorN<Scalar, 8>;
template <typename Scalar>
using Matrix4 = MatrixN<Scalar, 4>;

namespace detail {

/// The series of dq/scalar.h rounded to Real, for the Estrin evaluations below.
template <typename Real>
inline constexpr std::array<Real, kSincSeries.size()> kSincSeriesAs =
    roundedSeries<Real>(kSincSeries);
template <typename Real>
inline constexpr std::array<Real, kCosSeries.size()> kCosSeriesAs = roundedSeries<Real>(kCosSeries);
template <typename Real>
inline constexpr std::array<Real, kAtanOverXSeries.size()> kAtanOverXSeriesAs =
    roundedSeries<Real>(kAtanOverXSeries);

}  // namespace detail

// ---------------------------------------------------------------------------------------
// Series for the dual part of exp / log.

/// (sin(x)/x - cos(x)) / x^2 = sum_j (-1)^j 2(j+1) y^j / (2j+3)!,  y = x^2.
/// 12 terms: relative truncation error 4e-23 at the threshold y = 2.
inline constexpr std::array<long double, 12> kSincMinusCosOverX2Series =
    detail::seriesTable<12>([](int j) {
      return detail::alternatingSign(j) * 2.0L * static_cast<long double>(j + 1) /
             detail::factorial(2 * j + 3);
    });

/// kSincMinusCosOverX2Series rounded to Real.
template <typename Real>
inline constexpr std::array<Real, 12> kSincMinusCosOverX2SeriesAs =
    detail::roundedSeries<Real>(kSincMinusCosOverX2Series);

/// Below this x^2, sincMinusCosOverX2 uses its series; at and above it the closed form
/// (sinc - cos)/x^2 loses less than 2 bits to cancellation (<= 2 ulp measured at y = 2).
template <typename Scalar>
constexpr RealOf<Scalar> kSincMinusCosSeriesMaxX2 = RealOf<Scalar>(2.0);

/// (sinc(x) - cos(x)) / x^2 from x^2, given sinc(x) and cos(x) already computed (the exp / log
/// hot path shares them). Series below kSincMinusCosSeriesMaxX2; 1/3 at x = 0.
template <typename Scalar>
Scalar sincMinusCosOverX2(const Scalar& x2, const Scalar& sinc_x, const Scalar& cos_x) {
  if (x2 < Scalar(kSincMinusCosSeriesMaxX2<Scalar>))
    return detail::estrin(x2, kSincMinusCosOverX2SeriesAs<RealOf<Scalar>>);
  return (sinc_x - cos_x) / x2;
}

/// (sinc(x) - cos(x)) / x^2 from x^2 alone.
template <typename Scalar>
Scalar sincMinusCosOverX2(const Scalar& x2) {
  return sincMinusCosOverX2(x2, sincFromSquared(x2), cosFromSquared(x2));
}

namespace detail {

/// The three coefficients of exp from y = x^2 (x = th/2): sinc(x), cos(x) and
/// D = (sinc(x) - cos(x))/x^2, with the series and thresholds of sincFromSquared /
/// cosFromSquared (dq/scalar.h) and sincMinusCosOverX2, evaluated for low latency: Estrin for
/// the series, and in the closed forms one sqrt, sin and cos of the same x (merged to sincos by
/// the compiler) and 1/x computed alongside them, so no division waits for the trig calls:
/// sinc = sin(x) (1/x), D = (sinc - cos) (1/x)^2. Agrees with the scalar.h functions to 2 ulp.
template <typename Scalar>
void expCoefficients(const Scalar& y, Scalar& sinc_x, Scalar& cos_x, Scalar& d) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using Real = RealOf<Scalar>;
  static_assert(kSincSeriesMaxX2<Real> < kSincMinusCosSeriesMaxX2<Real>);
  if (y < Scalar(kSincSeriesMaxX2<Scalar>)) {
    sinc_x = estrin(y, kSincSeriesAs<Real>);
    cos_x = estrin(y, kCosSeriesAs<Real>);
    d = estrin(y, kSincMinusCosOverX2SeriesAs<Real>);
    return;
  }
  const Scalar x = sqrt(y);
  const Scalar inv_x = Scalar(1) / x;
  cos_x = cos(x);
  sinc_x = sin(x) * inv_x;
  if (y < Scalar(kSincMinusCosSeriesMaxX2<Scalar>)) {
    d = estrin(y, kSincMinusCosOverX2SeriesAs<Real>);
  } else {
    d = (sinc_x - cos_x) * (inv_x * inv_x);
  }
}

}  // namespace detail

/// How DualQuaternion::isApprox treats q and -q (the same pose).
enum class DqSign {
  kExact,   ///< q and -q are different (coefficient comparison).
  kEither,  ///< q matches p or -p.
};

/// Unit dual quaternion q = r + eps d of a rigid motion a_T_b (see the file comment).
///
/// Class invariants (for the values produced by the factories and the group operations):
///   |r| = 1 and r . d = 0 (4-vector dot), up to rounding. The raw constructor and fromCoeffs
///   store what they are given; call normalized() to project back onto the invariants.
/// q and -q represent the same pose; log() and isApprox(..., DqSign::kEither) treat them alike.
/// Works for Scalar = float, double, long double and ceres::Jet<T, N>.
template <typename Scalar>
class DualQuaternion {
 public:
  using QuaternionType = Quaternion<Scalar>;
  using Real = RealOf<Scalar>;

  /// The identity pose.
  DualQuaternion() : real_(quatIdentity<Scalar>()), dual_(zeroQuat()) {}

  /// Raw constructor: stores r and d as given (no normalization, no check).
  DualQuaternion(const QuaternionType& real, const QuaternionType& dual)
      : real_(real), dual_(dual) {}

  /// The identity pose 1 + eps 0.
  static DualQuaternion identity() { return DualQuaternion(); }

  /// Pose with rotation q (unit, precondition) and translation t: q + eps 1/2 (0, t) q.
  static DualQuaternion fromRotationTranslation(const QuaternionType& rotation,
                                                const Vector3<Scalar>& translation) {
    // (0, t) * q = (-t . q.v, q.w t + t x q.v)
    const Vector3<Scalar> dv =
        Scalar(0.5) * (rotation.w() * translation + translation.cross(rotation.vec()));
    const Scalar dw = Scalar(-0.5) * translation.dot(rotation.vec());
    return DualQuaternion(rotation, quatFromXyzw(dv[0], dv[1], dv[2], dw));
  }

  /// Pure rotation q (unit, precondition).
  static DualQuaternion fromRotation(const QuaternionType& rotation) {
    return DualQuaternion(rotation, zeroQuat());
  }

  /// Pure translation t: 1 + eps (0, t/2).
  static DualQuaternion fromTranslation(const Vector3<Scalar>& translation) {
    const Vector3<Scalar> h = Scalar(0.5) * translation;
    return DualQuaternion(quatIdentity<Scalar>(), quatFromXyzw(h[0], h[1], h[2], Scalar(0)));
  }

  /// From the 8 coefficients [r.x r.y r.z r.w d.x d.y d.z d.w] (stored as given).
  template <typename Derived>
  static DualQuaternion fromCoeffs(const Eigen::MatrixBase<Derived>& c) {
    EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 8);
    return DualQuaternion(quatFromXyzw(Scalar(c[0]), Scalar(c[1]), Scalar(c[2]), Scalar(c[3])),
                          quatFromXyzw(Scalar(c[4]), Scalar(c[5]), Scalar(c[6]), Scalar(c[7])));
  }

  /// Exponential of the twist xi = [v; omega]: rotation quatExp(omega), translation V(omega) v.
  ///   r = (C, S/2 omega),  d = (-(omega.v) S/4,  S/2 v - (omega.v) D/8 omega)
  /// with C = cos(th/2), S = sin(th/2)/(th/2), D = (S - C)/(th/2)^2 (series below th/2 = sqrt 2).
  /// Any |omega| (no folding); exact for pure translations (omega = 0 gives 1 + eps v/2).
  static DualQuaternion exp(const Vector6<Scalar>& xi) {
    const Scalar w0 = xi[3], w1 = xi[4], w2 = xi[5];
    return expScaled(xi, Scalar(1), Scalar(Scalar(0.25) * (w0 * w0 + w1 * w1 + w2 * w2)),
                     Scalar(w0 * xi[0] + w1 * xi[1] + w2 * xi[2]));
  }

  /// exp(u xi) given y0 = |omega|^2 / 4 and wv = omega . v of xi (so that repeated evaluations
  /// along one screw, as in ScLERP, skip recomputing them); exp(xi) is expScaled(xi, 1, ...).
  static DualQuaternion expScaled(const Vector6<Scalar>& xi, const Scalar& u, const Scalar& y0,
                                  const Scalar& wv) {
    // Scalar code on purpose: Vector3 head/tail views of a Vector6 straddle Eigen's 2-double
    // packets and cost store-forwarding stalls in this hot path.
    const Scalar u2 = u * u;
    const Scalar y = u2 * y0;
    const Scalar uwv = u2 * wv;
    Scalar s, c, dd;
    detail::expCoefficients(y, s, c, dd);
    const Scalar hs = Scalar(0.5) * s;
    const Scalar hsu = hs * u;
    const Scalar k = Scalar(-0.125) * uwv * dd * u;
    return DualQuaternion(
        quatFromXyzw(Scalar(hsu * xi[3]), Scalar(hsu * xi[4]), Scalar(hsu * xi[5]), c),
        quatFromXyzw(Scalar(hsu * xi[0] + k * xi[3]), Scalar(hsu * xi[1] + k * xi[4]),
                     Scalar(hsu * xi[2] + k * xi[5]), Scalar(Scalar(-0.5) * hs * uwv)));
  }

  const QuaternionType& real() const { return real_; }
  const QuaternionType& dual() const { return dual_; }

  /// The rotation r (unit by the class invariant).
  const QuaternionType& rotation() const { return real_; }

  /// The translation t = 2 (d * r^*).vec = 2 (r.w d.v - d.w r.v + r.v x d.v).
  Vector3<Scalar> translation() const {
    return Scalar(2) *
           (real_.w() * dual_.vec() - dual_.w() * real_.vec() + real_.vec().cross(dual_.vec()));
  }

  /// 3x3 rotation matrix of r.
  Matrix3<Scalar> rotationMatrix() const { return real_.toRotationMatrix(); }

  /// 4x4 homogeneous matrix [R t; 0 1].
  Matrix4<Scalar> matrix() const {
    Matrix4<Scalar> m = Matrix4<Scalar>::Identity();
    m.template topLeftCorner<3, 3>() = rotationMatrix();
    m.template topRightCorner<3, 1>() = translation();
    return m;
  }

  /// The 8 coefficients [r.x r.y r.z r.w d.x d.y d.z d.w].
  Vector8<Scalar> coeffs() const {
    Vector8<Scalar> c;
    c << real_.coeffs(), dual_.coeffs();
    return c;
  }

  /// Product (composition a_T_b * b_T_c = a_T_c): r1 r2 + eps (r1 d2 + d1 r2).
  DualQuaternion operator*(const DualQuaternion& o) const {
    const QuaternionType r = real_ * o.real_;
    const Vector4<Scalar> d = (real_ * o.dual_).coeffs() + (dual_ * o.real_).coeffs();
    return DualQuaternion(r, quatFromCoeffs(d));
  }

  DualQuaternion& operator*=(const DualQuaternion& o) { return *this = *this * o; }

  /// -q: the same pose, antipodal coefficients.
  DualQuaternion operator-() const { return DualQuaternion(negated(real_), negated(dual_)); }

  /// Quaternion conjugate q^* = r^* + eps d^*; the inverse of a unit dual quaternion.
  DualQuaternion quaternionConjugate() const {
    return DualQuaternion(real_.conjugate(), dual_.conjugate());
  }

  /// Dual conjugate r - eps d.
  DualQuaternion dualConjugate() const { return DualQuaternion(real_, negated(dual_)); }

  /// Combined (quaternion and dual) conjugate r^* - eps d^*; q (1 + eps p) q_bar* moves point p.
  DualQuaternion combinedConjugate() const {
    return DualQuaternion(real_.conjugate(), negated(dual_.conjugate()));
  }

  /// Inverse pose b_T_a of a unit dual quaternion (precondition: the class invariants): q^*.
  DualQuaternion inverse() const { return quaternionConjugate(); }

  /// Point transform p_a = R p_b + t.
  Vector3<Scalar> transformPoint(const Vector3<Scalar>& p) const {
    return real_ * p + translation();
  }

  /// Direction transform R v (no translation).
  Vector3<Scalar> transformVector(const Vector3<Scalar>& v) const { return real_ * v; }

  /// Projection onto the unit dual quaternions (the dual-number normalization q / |q|):
  ///   r' = r / |r|,   d' = d / |r| - r' (r' . d / |r|)
  /// so |r'| = 1 and r' . d' = 0 up to rounding. The projection is applied twice: the first
  /// removes r.d, the second the rounding error of the first (left ~5 eps |d| on its own, since
  /// the dot of a far-from-orthogonal pair is only accurate to eps |d|). Precondition: r != 0.
  DualQuaternion normalized() const {
    using std::sqrt;
    const Scalar inv = Scalar(1) / sqrt(real_.coeffs().squaredNorm());
    const Vector4<Scalar> r = inv * real_.coeffs();
    Vector4<Scalar> d = inv * dual_.coeffs();
    d -= r.dot(d) * r;
    d -= r.dot(d) * r;
    return DualQuaternion(quatFromCoeffs(r), quatFromCoeffs(d));
  }

  void normalize() { *this = normalized(); }

  /// The same pose in another scalar type (To must be constructible from Scalar).
  template <typename To>
  DualQuaternion<To> cast() const {
    return DualQuaternion<To>(quatCast<To>(real_), quatCast<To>(dual_));
  }

  /// |q - o| <= prec * min(|q|, |o|) on the 8 coefficients (value parts for Jets); with
  /// DqSign::kEither, q may also match -o.
  bool isApprox(const DualQuaternion& o, Real prec = Eigen::NumTraits<Real>::dummy_precision(),
                DqSign sign = DqSign::kExact) const {
    using std::min;
    using std::sqrt;
    Real d_minus = 0, d_plus = 0, n_a = 0, n_b = 0;
    const Vector8<Scalar> a = coeffs(), b = o.coeffs();
    for (int i = 0; i < 8; ++i) {
      const Real ai = realValue(a[i]), bi = realValue(b[i]);
      d_minus += (ai - bi) * (ai - bi);
      d_plus += (ai + bi) * (ai + bi);
      n_a += ai * ai;
      n_b += bi * bi;
    }
    const Real bound = prec * prec * min(n_a, n_b);
    return d_minus <= bound || (sign == DqSign::kEither && d_plus <= bound);
  }

  /// Logarithm: the twist xi = [v; omega] with exp(xi) = q, |omega| <= pi, the same for q and -q
  /// (folded to r.w >= 0; at r.w == 0 exactly, th = pi, the sign of r.v is kept, as quatLog).
  ///   omega = 2k r.v,  v = 2k d.v - 2 k^3 d.w D r.v,   k = (th/2)/sin(th/2) = atan2OverX(|r.v|^2,
  ///   r.w)
  /// with D = D(k^2 |r.v|^2) as in exp (S = 1/k, C = r.w on the unit sphere). No acos, no
  /// 1/sin(th) without a series.
  /// Precondition: the class invariants (unit dual quaternion).
  Vector6<Scalar> log() const {
    // Scalar code on purpose (see exp).
    const bool flip = real_.w() < Scalar(0);
    const Scalar rx = flip ? Scalar(-real_.x()) : real_.x();
    const Scalar ry = flip ? Scalar(-real_.y()) : real_.y();
    const Scalar rz = flip ? Scalar(-real_.z()) : real_.z();
    const Scalar rw = flip ? Scalar(-real_.w()) : real_.w();
    const Scalar dx = flip ? Scalar(-dual_.x()) : dual_.x();
    const Scalar dy = flip ? Scalar(-dual_.y()) : dual_.y();
    const Scalar dz = flip ? Scalar(-dual_.z()) : dual_.z();
    const Scalar dw = flip ? Scalar(-dual_.w()) : dual_.w();
    const Scalar n2 = rx * rx + ry * ry + rz * rz;
    // k = atan2(|r.v|, r.w) / |r.v| = (th/2) / sin(th/2) and D as in exp, from the half angle
    // a = th/2 (y0 = a^2): the series and threshold of atan2OverX (dq/scalar.h) for small
    // angles, else a = atan2(x, r.w) with x = |r.v| and D = (sinc a - cos a) / a^2 written as
    // (x - r.w a) / (|r| a^3), a function of a alone also off the unit sphere (like the
    // series), so Jets agree across the switch. The two divisions after atan2 run in parallel.
    Scalar k, dd;
    if (rw > Scalar(0) && n2 < Scalar(kAtanSeriesMaxRatio2<Scalar>) * rw * rw) {
      k = detail::estrin(Scalar(n2 / (rw * rw)), detail::kAtanOverXSeriesAs<Real>) / rw;
      dd = detail::estrin(Scalar(k * k * n2), kSincMinusCosOverX2SeriesAs<Real>);  // a^2 < 0.01
    } else {
      using std::atan2;
      using std::sqrt;
      const Scalar x = sqrt(n2);
      const Scalar a = atan2(x, rw);
      k = a / x;
      const Scalar y0 = a * a;
      if (y0 < Scalar(kSincMinusCosSeriesMaxX2<Scalar>)) {
        dd = detail::estrin(y0, kSincMinusCosOverX2SeriesAs<Real>);
      } else {
        dd = (x - rw * a) / (sqrt(n2 + rw * rw) * y0 * a);
      }
    }
    const Scalar two_k = Scalar(2) * k;
    const Scalar m = two_k * k * k * dw * dd;
    Vector6<Scalar> xi;
    xi << two_k * dx - m * rx, two_k * dy - m * ry, two_k * dz - m * rz, two_k * rx, two_k * ry,
        two_k * rz;
    return xi;
  }

  /// q^t = exp(t log q): the screw motion scaled by t (shortest way, |angle| <= pi at t = 1).
  DualQuaternion pow(const Scalar& t) const { return exp(Vector6<Scalar>(t * log())); }

  /// Adjoint matrix of the pose on twists [v; omega]: Ad = [R, [t]x R; 0, R], so that
  /// q exp(xi) q^-1 = exp(Ad xi).
  Matrix6<Scalar> adjoint() const {
    const Matrix3<Scalar> R = rotationMatrix();
    Matrix6<Scalar> ad;
    ad.template topLeftCorner<3, 3>() = R;
    ad.template topRightCorner<3, 3>() = hat(translation()) * R;
    ad.template bottomLeftCorner<3, 3>().setZero();
    ad.template bottomRightCorner<3, 3>() = R;
    return ad;
  }

  /// Ad(q) xi without forming the matrix: [R v + t x (R omega); R omega].
  Vector6<Scalar> adjointTimes(const Vector6<Scalar>& xi) const {
    const Vector3<Scalar> w = real_ * Vector3<Scalar>(xi.template tail<3>());
    Vector6<Scalar> out;
    out.template head<3>() =
        real_ * Vector3<Scalar>(xi.template head<3>()) + translation().cross(w);
    out.template tail<3>() = w;
    return out;
  }

 private:
  static QuaternionType zeroQuat() {
    return quatFromXyzw(Scalar(0), Scalar(0), Scalar(0), Scalar(0));
  }

  QuaternionType real_;
  QuaternionType dual_;
};

using DualQuaterniond = DualQuaternion<double>;
using DualQuaternionf = DualQuaternion<float>;

/// exp of a twist [v; omega] given as any 6-vector expression (see DualQuaternion::exp).
template <typename Derived>
DualQuaternion<typename Derived::Scalar> dqExp(const Eigen::MatrixBase<Derived>& xi) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 6);
  return DualQuaternion<typename Derived::Scalar>::exp(Vector6<typename Derived::Scalar>(xi));
}

/// log of a unit dual quaternion (see DualQuaternion::log).
template <typename Scalar>
Vector6<Scalar> dqLog(const DualQuaternion<Scalar>& q) {
  return q.log();
}

}  // namespace dqpose::dq
