// SLERP (Shoemake 1985): constant-speed interpolation along the great arc between two unit
// quaternions, its (constant) angular velocity, and the keyframe tangents shared by the
// cubic rotation curves (squad.h, bezier.h).
//
//   slerp(q0, q1, t) = q0 (q0^-1 q1)^t = [sin((1-t) a) q0 + sin(t a) q1] / sin(a)
//
// a is the angle between q0 and q1 as 4-vectors (half the rotation angle theta). The sign of
// q1 is chosen by `path` (nlerp.h): Path::kShortest (default) takes q0 . q1 >= 0 (theta <= pi),
// Path::kLong the other sign (theta >= pi).
//
// How it is evaluated, and why (measured in tests/dq/test_nlerp_slerp.cpp and bench_dq_rotation):
// - With d = q1 - q0, s = q1 + q0 and beta = a/2 (|d| = 2 sin beta, |s| = 2 cos beta), the point
//   is the midpoint s/|s| turned by m = (1 - 2t) beta towards q0 or q1:
//     slerp = cos(m) s/|s| - sin(m) d/|d|,   beta = asin(|d|/2).
//   The chord |d| of nearby quaternions is exact in floating point, so beta is good to ~1 ulp at
//   every angle (acos(q0 . q1) has error ~ eps / a), and a first-order factor removes the
//   inputs' own ulp-level norm error from beta.
// - On the shortest path |m| <= beta <= pi/4, so sin m and cos m come from short series (no
//   range reduction): asin is the only libm call. Three sines and an acos (Eigen) or atan2 +
//   sincos cost more; the "two sines" form sin((1-t)a) q0 + sin(t a) q1 (insensitive to an error
//   in a, 2.3 eps) measured 1.0-1.15x Eigen's time here, this form 0.7-0.8x at 3.2 eps.
// - |d|^2 < kSlerpSeriesMaxChord2: beta/|d| from asin's series (no sqrt of |d|^2 ~ 0), so
//   q0 == q1 is exact and Jets are smooth there. Long arcs (Path::kLong) and t outside [0, 1]
//   use the two-sines form with libm.
// Measured: <= 3.2 eps rotation-angle error for theta in [1e-12, pi - 1e-6] (Eigen's
// Quaternion::slerp: 2.4), |result| within 2 eps of 1.
//
// Angular velocity (q' = 1/2 q omega_body = 1/2 omega_world q): constant along a slerp,
//   omega_body = log(q0^-1 q1) / dt,  omega_world = R(q0) omega_body = log(q1 q0^-1) / dt,
// both from the exact chord: vec(q0^* q1) = vec(q0^* c) for c = q1 - q0 or q1 + q0, whichever is
// shorter, so tiny (and, on the long path, nearly full-turn) rotations keep their relative
// accuracy. Angular acceleration: 0.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <span>
#include <vector>

#include "dq/detail/keyframe_tangents.h"
#include "dq/exp_log.h"
#include "dq/nlerp.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

/// A rotation and its first two time derivatives, as every rotation curve here reports them.
/// Conventions: q' = 1/2 q (0, omega_body) = 1/2 (0, omega_world) q, omega_world = R(q) omega_body,
/// alpha_* = d omega_* / dt, alpha_world = R(q) alpha_body. Units: rad/s and rad/s^2.
template <typename Scalar>
struct RotationState {
  Quaternion<Scalar> q;
  Vector3<Scalar> omega_body;
  Vector3<Scalar> omega_world;
  Vector3<Scalar> alpha_body;
  Vector3<Scalar> alpha_world;
};

/// The RotationState of a curve at q whose body angular velocity and acceleration per unit of
/// its parameter u are w and a, for u = t / dt: omega = w / dt, alpha = a / dt^2, and R(q) of each.
template <typename Scalar>
RotationState<Scalar> rotationStateFromUnitRates(const Quaternion<Scalar>& q,
                                                 const Vector3<Scalar>& w, const Vector3<Scalar>& a,
                                                 const Scalar& dt) {
  RotationState<Scalar> s;
  s.q = q;
  const Scalar inv_dt = Scalar(1) / dt;
  s.omega_body = w * inv_dt;
  s.alpha_body = a * (inv_dt * inv_dt);
  s.omega_world = s.q * s.omega_body;
  s.alpha_world = s.q * s.alpha_body;
  return s;
}

/// Below this |q1 - q0|^2 (a < 0.01 rad, theta < 0.02 rad) slerp uses series for the angle (no
/// sqrt, no division by |q1 - q0| ~ 0; Jets smooth and exact at q0 == q1). Above it the closed
/// form is accurate for every angle; the threshold only keeps the Jet derivatives of the closed
/// form (which cancel like eps / a^2) better than ~1e-11.
template <typename Scalar>
constexpr RealOf<Scalar> kSlerpSeriesMaxChord2 = RealOf<Scalar>(1e-4);

/// asin(x)/x = sum_k c_k (x^2)^k, c_k = binom(2k, k) / (4^k (2k + 1)) (first 12 terms).
inline constexpr std::array<long double, 12> kAsinOverXSeries = [] {
  std::array<long double, 12> c{};
  long double binom_over_4k = 1.0L;  // binom(2k, k) / 4^k
  for (int k = 0; k < 12; ++k) {
    if (k > 0)
      binom_over_4k *= static_cast<long double>(2 * k - 1) / static_cast<long double>(2 * k);
    c[k] = binom_over_4k / static_cast<long double>(2 * k + 1);
  }
  return c;
}();

/// The first 5 terms of asin(x)/x and of sin(x)/x: truncation < 1e-20 relative for
/// x^2 <= kSlerpSeriesMaxChord2 / 4 and x^2 <= 1.1 kSlerpSeriesMaxChord2 (the slerp series branch).
inline constexpr std::array<long double, 5> kSlerpAsinOverXSeries = {
    kAsinOverXSeries[0], kAsinOverXSeries[1], kAsinOverXSeries[2], kAsinOverXSeries[3],
    kAsinOverXSeries[4]};
inline constexpr std::array<long double, 5> kSlerpSincSeries = {
    kSincSeries[0], kSincSeries[1], kSincSeries[2], kSincSeries[3], kSincSeries[4]};

/// The slerp kernel for |m| <= pi/4: (sin(m)/m - 1)/m^2 and (cos(m) - 1)/m^2 as series in m^2
/// (the tails of kSincSeries / kCosSeries; truncation < 3e-18 relative at m = pi/4). Evaluated
/// as 1 + m^2 tail(m^2) so only the small correction carries the polynomial's rounding.
inline constexpr std::array<long double, 8> kSlerpSincTailSeries = {
    kSincSeries[1], kSincSeries[2], kSincSeries[3], kSincSeries[4],
    kSincSeries[5], kSincSeries[6], kSincSeries[7], kSincSeries[8]};
inline constexpr std::array<long double, 8> kSlerpCosTailSeries = {
    kCosSeries[1], kCosSeries[2], kCosSeries[3], kCosSeries[4],
    kCosSeries[5], kCosSeries[6], kCosSeries[7], kCosSeries[8]};

namespace detail {

/// What every evaluation on one arc shares: the endpoints a, b (b already sign-chosen), the
/// chord d = b - a, and the 4D angle in the form the branch needs.
template <typename Scalar>
struct Arc {
  Vector4<Scalar> a, b, d;
  Vector4<Scalar> chord;   // the shorter of d = b - a and b + a (exact for nearby / opposite a, b)
  bool series = false;     // |d|^2 < kSlerpSeriesMaxChord2
  bool antipodal = false;  // b == -a exactly: the half-turn plane is undefined (see arcPoint)
  Scalar angle2;           // series: angle^2
  Scalar angle;            // closed form: the 4D angle in (0, pi]
  Scalar inv_sinc;         // series: angle / sin(angle)
  Scalar inv_sin;          // closed form: 1 / sin(angle)
};

template <typename Scalar>
Arc<Scalar> makeArc(const Vector4<Scalar>& a, const Vector4<Scalar>& b) {
  using std::acos;
  using std::asin;
  using std::sqrt;
  Arc<Scalar> arc;
  arc.a = a;
  arc.b = b;
  arc.d = b - a;
  arc.chord = arc.d;
  const Scalar d2 = arc.d.squaredNorm();
  if (d2 < Scalar(kSlerpSeriesMaxChord2<Scalar>)) {
    // angle = 2 asin(|d|/2): angle^2 = d2 (asin(x)/x)^2 with x^2 = d2/4.
    const Scalar k = horner(Scalar(Scalar(0.25) * d2), kSlerpAsinOverXSeries);
    arc.series = true;
    arc.angle2 = d2 * k * k;
    arc.inv_sinc = Scalar(1) / horner(arc.angle2, kSlerpSincSeries);
    return arc;
  }
  const Scalar s2 = (b + a).squaredNorm();
  const Scalar nd = sqrt(d2);
  if (!(s2 > Scalar(0))) {
    arc.antipodal = true;
    arc.angle = Scalar(kPi<Scalar>);
    return arc;
  }
  const Scalar ns = sqrt(s2);
  if (d2 <= s2) {
    arc.angle = Scalar(2) * asin(Scalar(0.5) * nd);
  } else {
    arc.chord = b + a;
    const Scalar half_ns = Scalar(0.5) * ns;
    arc.angle = Scalar(2) * acos(half_ns < Scalar(1) ? half_ns : Scalar(1));
  }
  arc.inv_sin = Scalar(2) / (nd * ns);
  return arc;
}

/// The point at parameter t on the arc: w0 a + w1 b with w0 = sin((1-t) angle)/sin(angle),
/// w1 = sin(t angle)/sin(angle). For b == -a exactly (only reachable with Path::kLong or a
/// raw arc) the plane is undefined; it turns about the body x axis: cos(pi t) a + sin(pi t) a*i.
template <typename Scalar>
Vector4<Scalar> arcPoint(const Arc<Scalar>& arc, const Scalar& t) {
  using std::cos;
  using std::sin;
  const Scalar t1 = Scalar(1) - t;
  if (arc.series) {
    // |t| <= 1: (t angle)^2 <= angle2; extrapolation far past the ends uses sincFromSquared.
    const Scalar x0 = t1 * t1 * arc.angle2, x1 = t * t * arc.angle2;
    const Scalar lim(RealOf<Scalar>(1.1) * kSlerpSeriesMaxChord2<Scalar>);
    const Scalar w0 =
        t1 * (x0 < lim ? horner(x0, kSlerpSincSeries) : sincFromSquared(x0)) * arc.inv_sinc;
    const Scalar w1 =
        t * (x1 < lim ? horner(x1, kSlerpSincSeries) : sincFromSquared(x1)) * arc.inv_sinc;
    return w0 * arc.a + w1 * arc.b;
  }
  if (arc.antipodal) {
    const Quaternion<Scalar> qa = quatFromCoeffs(arc.a);
    const Quaternion<Scalar> e = qa * quatFromXyzw(Scalar(1), Scalar(0), Scalar(0), Scalar(0));
    const Scalar ang = Scalar(kPi<Scalar>) * t;
    return cos(ang) * arc.a + sin(ang) * e.coeffs();
  }
  const Scalar w0 = sin(t1 * arc.angle) * arc.inv_sin;
  const Scalar w1 = sin(t * arc.angle) * arc.inv_sin;
  return w0 * arc.a + w1 * arc.b;
}

/// Rotation vector of a^-1 b (body frame) along this arc, |result| = 2 angle (> pi for arcs
/// longer than a quarter circle): 2 angle vec(a^* b) / |vec(a^* b)| (closed form; the series
/// branch uses |vec| = sin(angle), smooth for Jets at a == b). vec(a^* b) = vec(a^* c) for
/// c = b - a or c = b + a (vec(a^* a) = 0): the shorter one is exact in floating point.
/// Normalizing by |vec| rather than sin(angle) keeps |result| = 2 angle exactly when the inputs
/// are off unit norm by an ulp (then |c| and sin(angle) differ at second order).
template <typename Scalar>
Vector3<Scalar> arcRotationVector(const Arc<Scalar>& arc, bool world) {
  using std::sqrt;
  if (arc.antipodal) {
    const Vector3<Scalar> x(Scalar(2) * Scalar(kPi<Scalar>), Scalar(0), Scalar(0));
    return world ? Vector3<Scalar>(quatFromCoeffs(arc.a) * x) : x;
  }
  const Vector3<Scalar> av = arc.a.template head<3>();
  const Vector3<Scalar> cv = arc.chord.template head<3>();
  // body: vec(a^* c) = a_w c_v - c_w a_v - a_v x c_v;  world: vec(c a^*) = a_w c_v - c_w a_v + a_v
  // x c_v
  const Vector3<Scalar> v =
      arc.a[3] * cv - arc.chord[3] * av + (world ? av.cross(cv) : cv.cross(av));
  if (arc.series) return Scalar(Scalar(2) * arc.inv_sinc) * v;
  return (Scalar(2) * arc.angle / sqrt(v.squaredNorm())) * v;
}

template <typename Scalar>
Vector3<Scalar> arcRotationVectorBody(const Arc<Scalar>& arc) {
  return arcRotationVector(arc, false);
}
template <typename Scalar>
Vector3<Scalar> arcRotationVectorWorld(const Arc<Scalar>& arc) {
  return arcRotationVector(arc, true);
}

/// arcPoint through a full Arc, out of line: the series branch and b == -a.
template <typename Scalar>
[[gnu::noinline]] Vector4<Scalar> arcPointSlow(const Vector4<Scalar>& a, const Vector4<Scalar>& b,
                                               const Scalar& t) {
  return arcPoint(makeArc(a, b), t);
}

/// The point at parameter t on the arc from a to b as given (the hot path of slerp), and
/// optionally the arc's rotation vectors (body, world; see arcRotationVector). With
/// d = b - a, s = b + a (orthogonal for |a| = |b|) and beta = angle/2 (|d| = 2 sin beta,
/// |s| = 2 cos beta) the arc point is the midpoint s/|s| turned by m = (1 - 2t) beta:
///   P = cos(m) s/|s| - sin(m) d/|d|,   beta = asin(|d|/2 c),  c = 1.5 - (|d|^2 + |s|^2)/8
/// (c ~ 1/sqrt((|a|^2 + |b|^2)/2) removes the inputs' ulp-level norm error from beta). For
/// quarter arcs (a . b >= 0) and t in [0, 1], |m| <= beta <= pi/4, so sin m and cos m come from
/// short series (kSlerpSincTailSeries, kSlerpCosTailSeries) and asin is the only libm call.
/// With k = beta/|d|: sin(m)/|d| = (1 - 2t) k sinc(m) and m^2 = (1 - 2t)^2 k^2 |d|^2, so for tiny
/// |d|^2 (< kSlerpSeriesMaxChord2) k comes from asin's series and no sqrt(|d|^2) is taken
/// (Jets are smooth at a == b). Returns false (and computes nothing) for longer arcs and
/// extrapolated t: those go through arcPoint / makeArc.
template <typename Scalar>
[[gnu::always_inline]] inline bool arcPointFast(const Vector4<Scalar>& a, const Vector4<Scalar>& b,
                                                const Scalar& t, Vector4<Scalar>* point,
                                                Vector3<Scalar>* rotvec_body,
                                                Vector3<Scalar>* rotvec_world) {
  using std::asin;
  using std::sqrt;
  const Vector4<Scalar> d = b - a;
  const Vector4<Scalar> s = b + a;
  const Scalar d2 = d.squaredNorm();
  const Scalar s2 = s.squaredNorm();
  const Scalar u = Scalar(1) - Scalar(2) * t;  // m = u beta
  if (!(d2 <= s2 && u * u <= Scalar(1))) return false;
  const Scalar c = Scalar(1.5) - Scalar(0.125) * (d2 + s2);
  const Scalar ns = sqrt(s2);
  Scalar m2, g;  // m^2 and m / |d|
  Scalar k(0);   // 2 angle / sin(angle) = 4 beta / sin(2 beta), for the rotation vectors
  if (d2 < Scalar(kSlerpSeriesMaxChord2<Scalar>)) {
    const Scalar beta_over_nd =
        Scalar(0.5) * c * horner(Scalar(Scalar(0.25) * d2 * c * c), kSlerpAsinOverXSeries);
    g = u * beta_over_nd;
    m2 = g * g * d2;
    if (rotvec_body != nullptr || rotvec_world != nullptr) {
      k = Scalar(2) /
          horner(Scalar(Scalar(4) * beta_over_nd * beta_over_nd * d2), kSlerpSincSeries);
    }
  } else {
    const Scalar nd = sqrt(d2);
    const Scalar beta = asin(Scalar(0.5) * nd * c);
    const Scalar m = u * beta;
    m2 = m * m;
    g = m / nd;
    if (rotvec_body != nullptr || rotvec_world != nullptr) k = Scalar(8) * beta / (nd * ns);
  }
  if (point != nullptr) {
    const Scalar cos_m = Scalar(1) + m2 * horner(m2, kSlerpCosTailSeries);
    const Scalar sinc_m = Scalar(1) + m2 * horner(m2, kSlerpSincTailSeries);
    *point = (cos_m / ns) * s - (g * sinc_m) * d;
  }
  if (rotvec_body != nullptr || rotvec_world != nullptr) {
    // vec(a^* d) and vec(d a^*) (d, not b: exact for nearby a, b), |vec| = sin(angle).
    const Vector3<Scalar> av = a.template head<3>();
    const Vector3<Scalar> dv = d.template head<3>();
    const Vector3<Scalar> common = a[3] * dv - d[3] * av;
    const Vector3<Scalar> cross = av.cross(dv);
    if (rotvec_body != nullptr) *rotvec_body = k * (common - cross);
    if (rotvec_world != nullptr) *rotvec_world = k * (common + cross);
  }
  return true;
}

/// The point at parameter t on the arc from a to b as given: arcPointFast where it applies,
/// else arcPoint (out of line).
template <typename Scalar>
[[gnu::always_inline]] inline Vector4<Scalar> arcPointDirect(const Vector4<Scalar>& a,
                                                             const Vector4<Scalar>& b,
                                                             const Scalar& t) {
  Vector4<Scalar> p;
  if (arcPointFast<Scalar>(a, b, t, &p, nullptr, nullptr)) return p;
  return arcPointSlow(a, b, t);
}

/// The arc's rotation vectors (body: log(a^-1 b), world: log(b a^-1)); either pointer may be null.
template <typename Scalar>
void arcRotationVectors(const Vector4<Scalar>& a, const Vector4<Scalar>& b, Vector3<Scalar>* body,
                        Vector3<Scalar>* world) {
  if (arcPointFast<Scalar>(a, b, Scalar(0.5), nullptr, body, world)) return;
  const Arc<Scalar> arc = makeArc(a, b);
  if (body != nullptr) *body = arcRotationVectorBody(arc);
  if (world != nullptr) *world = arcRotationVectorWorld(arc);
}

/// Slerp along the great arc from a to b as given (no sign choice), t in R.
template <typename Scalar>
Quaternion<Scalar> slerpArc(const Quaternion<Scalar>& a, const Quaternion<Scalar>& b,
                            const Scalar& t) {
  if (isExactly(t, RealOf<Scalar>(0))) return a;
  if (isExactly(t, RealOf<Scalar>(1))) return b;
  return quatFromCoeffs(arcPointDirect(a.coeffs(), b.coeffs(), t));
}

/// Rotation vector of a^-1 b (body frame of a) for the arc from a to b as given: the
/// shortest rotation when a . b >= 0, else the long one (|result| in (pi, 2 pi)).
/// Accurate for nearby a, b (uses b - a), smooth for Jets at a == b.
template <typename Scalar>
Vector3<Scalar> arcLog(const Quaternion<Scalar>& a, const Quaternion<Scalar>& b) {
  Vector3<Scalar> v;
  arcRotationVectors<Scalar>(a.coeffs(), b.coeffs(), &v, nullptr);
  return v;
}

}  // namespace detail

/// SLERP of unit quaternions along `path` (see the file comment for the formula and the
/// evaluation). t is normally in [0, 1]; other t extrapolate along the same great circle.
/// At t == 0 and t == 1 (plain values) it returns q0 and s q1 exactly, s = +-1 the sign `path`
/// chose. Path::kLong with q1 == +-q0 (a full turn, axis undefined) turns about body x.
/// Preconditions: q0, q1 unit.
template <typename Scalar>
Quaternion<Scalar> slerp(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1,
                         const Scalar& t, Path path = Path::kShortest) {
  const Vector4<Scalar> b = detail::pathSign(q0, q1, path) * q1.coeffs();
  if (detail::isExactly(t, RealOf<Scalar>(0))) return q0;
  if (detail::isExactly(t, RealOf<Scalar>(1))) return quatFromCoeffs(b);
  return quatFromCoeffs(detail::arcPointDirect(q0.coeffs(), b, t));
}

/// Body angular velocity of slerp(q0, q1, t/dt) [rad/s], constant in t: log(q0^-1 s q1) / dt,
/// with |log| = theta <= pi (kShortest) or 2 pi - theta (kLong). dt > 0 is the segment's duration.
template <typename Scalar>
Vector3<Scalar> slerpAngularVelocityBody(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1,
                                         const Scalar& dt, Path path = Path::kShortest) {
  const Vector4<Scalar> b = detail::pathSign(q0, q1, path) * q1.coeffs();
  Vector3<Scalar> v;
  detail::arcRotationVectors<Scalar>(q0.coeffs(), b, &v, nullptr);
  return v / dt;
}

/// World angular velocity of the slerp [rad/s], constant: R(q0) omega_body = log(s q1 q0^-1) / dt.
template <typename Scalar>
Vector3<Scalar> slerpAngularVelocityWorld(const Quaternion<Scalar>& q0,
                                          const Quaternion<Scalar>& q1, const Scalar& dt,
                                          Path path = Path::kShortest) {
  const Vector4<Scalar> b = detail::pathSign(q0, q1, path) * q1.coeffs();
  Vector3<Scalar> v;
  detail::arcRotationVectors<Scalar>(q0.coeffs(), b, nullptr, &v);
  return v / dt;
}

/// Body angular acceleration of a slerp: zero (constant angular velocity).
template <typename Scalar>
Vector3<Scalar> slerpAngularAccelerationBody(const Quaternion<Scalar>&, const Quaternion<Scalar>&,
                                             const Scalar&, Path = Path::kShortest) {
  return Vector3<Scalar>::Zero();
}

/// World angular acceleration of a slerp: zero.
template <typename Scalar>
Vector3<Scalar> slerpAngularAccelerationWorld(const Quaternion<Scalar>&, const Quaternion<Scalar>&,
                                              const Scalar&, Path = Path::kShortest) {
  return Vector3<Scalar>::Zero();
}

/// Value and derivatives of the slerp segment at normalized parameter u in [0, 1], for a
/// segment lasting dt seconds: q = slerp(q0, q1, u), omega constant, alpha = 0.
template <typename Scalar>
RotationState<Scalar> slerpState(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1,
                                 const Scalar& u, const Scalar& dt, Path path = Path::kShortest) {
  const Vector4<Scalar> b = detail::pathSign(q0, q1, path) * q1.coeffs();
  RotationState<Scalar> s;
  Vector4<Scalar> p;
  if (!detail::arcPointFast<Scalar>(q0.coeffs(), b, u, &p, &s.omega_body, &s.omega_world)) {
    const detail::Arc<Scalar> arc = detail::makeArc(q0.coeffs(), b);
    p = detail::arcPoint(arc, u);
    s.omega_body = detail::arcRotationVectorBody(arc);
    s.omega_world = detail::arcRotationVectorWorld(arc);
  }
  if (detail::isExactly(u, RealOf<Scalar>(0))) {
    s.q = q0;
  } else if (detail::isExactly(u, RealOf<Scalar>(1))) {
    s.q = quatFromCoeffs(b);
  } else {
    s.q = quatFromCoeffs(p);
  }
  s.omega_body /= dt;
  s.omega_world /= dt;
  s.alpha_body.setZero();
  s.alpha_world.setZero();
  return s;
}

/// Keyframe tangents for C1 rotation curves: the body angular velocity [rad/s] at each key,
/// the derivative at t_i of the "parabola" through three keys on the group (non-uniform
/// Catmull-Rom / Bessel tangent), in the body frame of key i:
///   v_- = log(q_{i-1}^-1 q_i) / h_{i-1},  v_+ = log(q_i^-1 q_{i+1}) / h_i,  h_i = t_{i+1} - t_i
///   w_i = (h_i v_- + h_{i-1} v_+) / (h_{i-1} + h_i)           (interior keys)
///   w_0 = v_+ of the first segment, w_{n-1} = v_- of the last (chord ends).
/// Exact for constant-rate rotations; reduces to (v_- + v_+)/2 for uniform spacing; reach-limited
/// next to intervals more than 3x shorter (detail/keyframe_tangents.h: a key 1 ns after another
/// cannot spin its neighbouring segments round). Logs are
/// the shortest rotation between neighbours (so the sign of each key does not matter).
/// Preconditions: keys.size() == times.size() >= 2, times strictly increasing.
template <typename Scalar>
std::vector<Vector3<Scalar>> keyframeAngularVelocities(std::span<const Quaternion<Scalar>> keys,
                                                       std::span<const double> times) {
  assert(keys.size() == times.size());
  return detail::besselTangents<Scalar>(times, [&](std::size_t i, const Scalar& h) {
    return slerpAngularVelocityBody(keys[i], keys[i + 1], h);
  });
}

}  // namespace dqpose::dq
