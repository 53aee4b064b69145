// Bézier quaternion curves in the cumulative Bernstein form (Kim, Kim & Shin, "A general
// construction scheme for unit quaternion curves with simple high order derivatives",
// SIGGRAPH 1995, Eq. 11):
//
//   q(t) = q_0 prod_{i=1..n} Exp(betatilde_{i,n}(t) omega_i),   omega_i = log(q_{i-1}^-1 q_i)
//   betatilde_{i,n}(t) = sum_{j=i..n} binom(n, j) t^j (1-t)^(n-j)     (cumulative Bernstein basis)
//
// Exp/log are rotation vectors here (quatExp / full angle); KKS's quaternion exp/log of half
// the vector is the same curve. Each log is taken along the arc from q_{i-1} to q_i as given
// (the principal log on S3), so prod Exp(omega_i) = q_0^-1 q_n exactly in exact arithmetic; pass
// sign-aligned control points (alignSequence) for the shortest curve. q(0) = q_0, q(1) = q_n.
//
// Derivatives via the cumulative form: every factor turns about a fixed axis, so its body
// velocity is betatilde' omega_i and its acceleration betatilde'' omega_i, and for products
// Y_i = Y_{i-1} E_i (body frame):
//   w_{Y_i} = R_{E_i}^T w_{Y_{i-1}} + betatilde_i' omega_i
//   a_{Y_i} = R_{E_i}^T a_{Y_{i-1}} - (betatilde_i' omega_i) x (R_{E_i}^T w_{Y_{i-1}}) +
//   betatilde_i'' omega_i betatilde_{i,n}' = n B_{i-1,n-1},  betatilde_{i,n}'' = n (n-1)
//   (B_{i-2,n-2} - B_{i-1,n-2}).
//
// The piecewise cubic curve through keyframes (CubicBezierQuaternionCurve): segment i from q_i to
// q_{i+1} (duration h_i) has control points
//   b_0 = q_i, b_1 = q_i Exp(w_i h_i / 3), b_2 = q_{i+1} Exp(-w_{i+1} h_i / 3), b_3 = q_{i+1},
// w the keyframe body angular velocities of keyframeAngularVelocities (slerp.h: non-uniform
// Catmull-Rom on the group). A cubic's body velocity is 3 omega_1 at t = 0 and 3 omega_3 at
// t = 1 (per unit t), so both segments meeting at q_i move at w_i [rad/s]: C1 in time.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <span>
#include <vector>

#include "dq/exp_log.h"
#include "dq/hemisphere.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"
#include "dq/slerp.h"

namespace dqpose::dq {

/// Cumulative Bernstein basis of degree n >= 1 at t, and its first two derivatives:
/// value[i] = betatilde_{i,n}(t) for i = 0..n (value[0] = 1), d1[i], d2[i] its derivatives in t.
/// All three arrays hold n + 1 entries; scratch holds 3 (n + 1). betatilde_{i,n}(0) = 0 (i >= 1)
/// and betatilde_{i,n}(1) = 1 exactly.
template <typename Scalar>
void cumulativeBernstein(int n, const Scalar& t, Scalar* value, Scalar* d1, Scalar* d2,
                         Scalar* scratch) {
  assert(n >= 1);
  // Bernstein rows of degree n, n-1 and n-2 by de Casteljau's triangle; entries past a row's
  // degree stay 0.
  Scalar* row = scratch;
  Scalar* row_m1 = scratch + (n + 1);
  Scalar* row_m2 = scratch + 2 * (n + 1);
  const Scalar t1 = Scalar(1) - t;
  for (int j = 0; j <= n; ++j) row[j] = row_m1[j] = row_m2[j] = Scalar(0);
  row[0] = Scalar(1);
  if (n == 1) row_m1[0] = Scalar(1);
  if (n == 2) row_m2[0] = Scalar(1);
  for (int k = 1; k <= n; ++k) {
    for (int j = k; j >= 1; --j) row[j] = t1 * row[j] + t * row[j - 1];
    row[0] = t1 * row[0];
    if (k == n - 1) {
      for (int j = 0; j <= k; ++j) row_m1[j] = row[j];
    }
    if (k == n - 2) {
      for (int j = 0; j <= k; ++j) row_m2[j] = row[j];
    }
  }
  // Suffix sums for the cumulative basis.
  Scalar acc(0);
  for (int i = n; i >= 0; --i) {
    acc = acc + row[i];
    value[i] = acc;
  }
  value[0] = Scalar(1);
  const Scalar fn(n);
  const Scalar fnn(n * (n - 1));
  d1[0] = Scalar(0);
  d2[0] = Scalar(0);
  for (int i = 1; i <= n; ++i) {
    d1[i] = fn * row_m1[i - 1];
    const Scalar lo = (i >= 2) ? row_m2[i - 2] : Scalar(0);
    d2[i] = fnn * (lo - row_m2[i - 1]);
  }
}

namespace detail {

/// q_0 prod Exp(b_i omega_i) and (if wanted) its body velocity / acceleration per unit t.
template <typename Scalar>
Quaternion<Scalar> cumulativeProduct(const Quaternion<Scalar>& q0, const Vector3<Scalar>* omega,
                                     int n, const Scalar* b, const Scalar* b_d1, const Scalar* b_d2,
                                     Vector3<Scalar>* w, Vector3<Scalar>* a) {
  Quaternion<Scalar> y = q0;
  Vector3<Scalar> wy = Vector3<Scalar>::Zero();
  Vector3<Scalar> ay = Vector3<Scalar>::Zero();
  for (int i = 1; i <= n; ++i) {
    const Quaternion<Scalar> e = quatExp(Vector3<Scalar>(b[i] * omega[i - 1]));
    if (w != nullptr) {
      const Quaternion<Scalar> e_inv = e.conjugate();
      const Vector3<Scalar> we = b_d1[i] * omega[i - 1];
      const Vector3<Scalar> r = e_inv * wy;
      if (a != nullptr) ay = Vector3<Scalar>(e_inv * ay) - we.cross(r) + b_d2[i] * omega[i - 1];
      wy = r + we;
    }
    y = y * e;
  }
  if (w != nullptr) *w = wy;
  if (a != nullptr) *a = ay;
  return y;
}

}  // namespace detail

/// A Bézier quaternion curve of fixed degree N >= 1 in cumulative form, with the logs omega_i
/// precomputed. t in [0, 1].
template <typename Scalar, int N>
class BezierQuaternionSegment {
  static_assert(N >= 1, "degree must be >= 1");

 public:
  /// From N + 1 unit control points (omega_i = log(q_{i-1}^-1 q_i) along the arc as given).
  explicit BezierQuaternionSegment(const std::array<Quaternion<Scalar>, N + 1>& control_points)
      : first_(control_points[0]), last_(control_points[N]) {
    for (int i = 1; i <= N; ++i)
      omega_[i - 1] = detail::arcLog(control_points[i - 1], control_points[i]);
  }
  /// From the first control point, the N logs and the last control point (q_0 prod Exp(omega_i)).
  BezierQuaternionSegment(const Quaternion<Scalar>& first,
                          const std::array<Vector3<Scalar>, N>& omega,
                          const Quaternion<Scalar>& last)
      : first_(first), last_(last), omega_(omega) {}

  /// q(t); q_0 at t == 0 and q_N at t == 1 exactly (plain t).
  Quaternion<Scalar> evaluate(const Scalar& t) const {
    if (detail::isExactly(t, RealOf<Scalar>(1))) return last_;
    std::array<Scalar, N + 1> b, d1, d2;
    std::array<Scalar, 3 * (N + 1)> scratch;
    cumulativeBernstein(N, t, b.data(), d1.data(), d2.data(), scratch.data());
    return detail::cumulativeProduct<Scalar>(first_, omega_.data(), N, b.data(), nullptr, nullptr,
                                             nullptr, nullptr);
  }

  /// q(t) with angular velocity [rad/s] and acceleration [rad/s^2] for a curve lasting dt seconds.
  RotationState<Scalar> state(const Scalar& t, const Scalar& dt) const {
    std::array<Scalar, N + 1> b, d1, d2;
    std::array<Scalar, 3 * (N + 1)> scratch;
    cumulativeBernstein(N, t, b.data(), d1.data(), d2.data(), scratch.data());
    Vector3<Scalar> w, a;
    Quaternion<Scalar> q = detail::cumulativeProduct<Scalar>(first_, omega_.data(), N, b.data(),
                                                             d1.data(), d2.data(), &w, &a);
    if (detail::isExactly(t, RealOf<Scalar>(1))) q = last_;
    return rotationStateFromUnitRates(q, w, a, dt);
  }

  const std::array<Vector3<Scalar>, N>& omegas() const { return omega_; }
  const Quaternion<Scalar>& first() const { return first_; }
  const Quaternion<Scalar>& last() const { return last_; }

 private:
  Quaternion<Scalar> first_, last_;
  std::array<Vector3<Scalar>, N> omega_;
};

namespace detail {

/// q_0 prod Exp(betatilde_i(t) omega_i) of a control polygon of any degree n =
/// control_points.size() - 1 >= 1, the logs omega_i computed here, and (if w != nullptr) its
/// body velocity / acceleration per unit t.
template <typename Scalar>
Quaternion<Scalar> controlPolygonProduct(std::span<const Quaternion<Scalar>> control_points,
                                         const Scalar& t, Vector3<Scalar>* w, Vector3<Scalar>* a) {
  const int n = static_cast<int>(control_points.size()) - 1;
  assert(n >= 1);
  std::vector<Scalar> buf(6 * (n + 1));
  std::vector<Vector3<Scalar>> omega(n);
  for (int i = 1; i <= n; ++i) omega[i - 1] = arcLog(control_points[i - 1], control_points[i]);
  Scalar* b = buf.data();
  Scalar* d1 = b + (n + 1);
  Scalar* d2 = b + 2 * (n + 1);
  cumulativeBernstein(n, t, b, d1, d2, b + 3 * (n + 1));
  return cumulativeProduct<Scalar>(control_points[0], omega.data(), n, b,
                                   w != nullptr ? d1 : nullptr, w != nullptr ? d2 : nullptr, w, a);
}

}  // namespace detail

/// Bézier quaternion curve of any degree n = control_points.size() - 1 >= 1 at t in [0, 1]
/// (cumulative form; logs computed on each call). q_0 at t == 0, q_n at t == 1 exactly.
template <typename Scalar>
Quaternion<Scalar> bezierQuaternion(std::span<const Quaternion<Scalar>> control_points,
                                    const Scalar& t) {
  if (detail::isExactly(t, RealOf<Scalar>(1))) return control_points.back();
  return detail::controlPolygonProduct<Scalar>(control_points, t, nullptr, nullptr);
}

/// The same curve with angular velocity and acceleration, for a curve lasting dt seconds.
template <typename Scalar>
RotationState<Scalar> bezierQuaternionState(std::span<const Quaternion<Scalar>> control_points,
                                            const Scalar& t, const Scalar& dt) {
  Vector3<Scalar> w, a;
  Quaternion<Scalar> q = detail::controlPolygonProduct<Scalar>(control_points, t, &w, &a);
  if (detail::isExactly(t, RealOf<Scalar>(1))) q = control_points.back();
  return rotationStateFromUnitRates(q, w, a, dt);
}

/// Piecewise cubic Bézier quaternion curve through keyframes, C1 in time (construction in the
/// file comment). Segment i spans [times[i], times[i+1]], u in [0, 1]. Keys are sign-aligned.
template <typename Scalar>
class CubicBezierQuaternionCurve {
 public:
  /// Preconditions: keys.size() == times.size() >= 2, times strictly increasing, unit keys.
  CubicBezierQuaternionCurve(std::span<const Quaternion<Scalar>> keys,
                             std::span<const double> times)
      : times_(times.begin(), times.end()) {
    assert(keys.size() == times.size() && keys.size() >= 2);
    const std::vector<Quaternion<Scalar>> aligned = alignedSequence(keys);
    const std::vector<Vector3<Scalar>> w =
        keyframeAngularVelocities(std::span<const Quaternion<Scalar>>(aligned), times);
    segments_.reserve(aligned.size() - 1);
    for (std::size_t i = 0; i + 1 < aligned.size(); ++i) {
      const Scalar h3(Scalar(times_[i + 1] - times_[i]) / Scalar(3));
      const Vector3<Scalar> omega1 = h3 * w[i];
      const Vector3<Scalar> omega3 = h3 * w[i + 1];
      const Quaternion<Scalar> b1 = aligned[i] * quatExp(omega1);
      const Quaternion<Scalar> b2 = aligned[i + 1] * quatExp(Vector3<Scalar>(-omega3));
      segments_.emplace_back(aligned[i],
                             std::array<Vector3<Scalar>, 3>{omega1, detail::arcLog(b1, b2), omega3},
                             aligned[i + 1]);
    }
  }

  std::size_t segmentCount() const { return segments_.size(); }
  const BezierQuaternionSegment<Scalar, 3>& segment(std::size_t i) const { return segments_[i]; }
  double duration(std::size_t segment) const { return times_[segment + 1] - times_[segment]; }
  /// The four control points of segment i: b_0, b_0 Exp(omega_1), b_1 Exp(omega_2), b_3.
  std::array<Quaternion<Scalar>, 4> controlPoints(std::size_t i) const {
    const BezierQuaternionSegment<Scalar, 3>& s = segments_[i];
    const Quaternion<Scalar> b1 = s.first() * quatExp(s.omegas()[0]);
    return {s.first(), b1, Quaternion<Scalar>(b1 * quatExp(s.omegas()[1])), s.last()};
  }

  /// Rotation on segment i at u in [0, 1] (exactly the keys at u == 0 and 1).
  Quaternion<Scalar> evaluate(std::size_t segment, const Scalar& u) const {
    return segments_[segment].evaluate(u);
  }
  /// Rotation with angular velocity [rad/s] and acceleration [rad/s^2] on segment i at u.
  RotationState<Scalar> state(std::size_t segment, const Scalar& u) const {
    return segments_[segment].state(u, Scalar(duration(segment)));
  }

 private:
  std::vector<double> times_;
  std::vector<BezierQuaternionSegment<Scalar, 3>> segments_;
};

}  // namespace dqpose::dq
