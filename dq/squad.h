// SQUAD (Shoemake 1987, "Animating rotation with quaternion curves", SIGGRAPH course notes):
// spherical quadrangle interpolation, the spherical analogue of a cubic Bézier segment.
//
//   squad(q_i, q_{i+1}, s_i, s_{i+1}; u) = slerp(slerp(q_i, q_{i+1}, u), slerp(s_i, s_{i+1}, u),
//   2u(1-u)) s_i = q_i exp(-(log(q_i^-1 q_{i+1}) + log(q_i^-1 q_{i-1})) / 4)     (Shoemake's inner
//   points;
//         in rotation vectors: s_i = q_i quatExp(-(phi_+ + phi_-)/4), phi_+- = quatLog(q_i^-1
//         q_{i+-1}))
// Every slerp here runs along the great arc between its arguments as given (no sign flips):
// the keys must be sign-aligned (hemisphere.h); SquadCurve aligns its copy. End keys use
// s_0 = q_0 and s_{n-1} = q_{n-1} (the reflected phantom key q_{-1} = q_0 q_1^-1 q_0 gives the
// same).
//
// Shoemake's points make the curve C1 in u for evenly spaced keys. SquadCurve generalizes them
// to any key times: segment i uses its own outgoing point a_i and incoming point b_{i+1},
//   a_i     = q_i     quatExp((w_i h_i - phi_i) / 2),
//   b_{i+1} = q_{i+1} quatExp((phi_i - w_{i+1} h_i) / 2),    phi_i = log(q_i^-1 q_{i+1}),
// where w are the keyframe tangents of keyframeAngularVelocities (slerp.h). At u = 0 the
// segment's body angular velocity is phi_i + 2 log(q_i^-1 a_i) = w_i h_i (per unit u) and at u = 1
// phi_i - 2 log(q_{i+1}^-1 b_{i+1}) = w_{i+1} h_i, so the curve is C1 in time; for uniform spacing
// a_i = b_i = s_i exactly in exact arithmetic (Shoemake's curve).
//
// Derivatives, analytically (body frame; ' = d/du, then / dt and / dt^2):
//   A = slerp(q_i, q_{i+1}, u) = q_i Exp(u phi_a),  B = slerp(s_i, s_{i+1}, u) = s_i Exp(u phi_b)
//   D = A^-1 B, psi = log D:        w_D = phi_b - R_D^T phi_a,  a_D = w_D x R_D^T phi_a
//   psi' = Jr^-1(psi) w_D,          psi'' = Jr^-1(psi) (a_D - dJr(psi)[psi'] psi')
//   x = h psi, h = 2u(1-u):         x' = h' psi + h psi',  x'' = h'' psi + 2 h' psi' + h psi''
//   q = A Exp(x):                   w = R_E^T phi_a + Jr(x) x'
//                                   a = -(Jr(x) x') x (R_E^T phi_a) + Jr(x) x'' + dJr(x)[x'] x'
// with dJr(x)[v] v = -2 (x.v) c1'(|x|^2) x*v + 2 (x.v) c2'(|x|^2) x*(x*v) + c2(|x|^2) v*(x*v),
// Jr(x) = I - c1 [x] + c2 [x]^2, c1 = (1 - cos)/theta^2, c2 = (theta - sin)/theta^3, ' =
// d/d(theta^2) (jacobianCoefficientDerivatives of dq/scalar.h).
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/hemisphere.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"
#include "dq/slerp.h"

namespace dqpose::dq {

/// The directional derivative of the right Jacobian applied to its direction:
/// (d/ds Jr(x + s v))|_{s=0} v. See the file comment for the formula. Smooth at x = 0.
template <typename Scalar>
Vector3<Scalar> rightJacobianDirectionalTerm(const Vector3<Scalar>& x, const Vector3<Scalar>& v) {
  const Scalar y = x.squaredNorm();
  const Scalar xv2 = Scalar(2) * x.dot(v);
  const Vector3<Scalar> xcv = x.cross(v);
  const JacobianCoefficientDerivatives<Scalar> d = jacobianCoefficientDerivatives(y);
  return -xv2 * d.one_minus_cos * xcv + xv2 * d.x_minus_sin * x.cross(xcv) +
         xMinusSinOverX3(y) * v.cross(xcv);
}

// ---------------------------------------------------------------------------------------

/// Shoemake's inner control point at q from its neighbours:
/// s = q quatExp(-(quatLog(q^-1 q_next) + quatLog(q^-1 q_prev)) / 4). The logs are the shortest
/// rotations, so the neighbours' signs do not matter; s . q > 0.
template <typename Scalar>
Quaternion<Scalar> squadInnerPoint(const Quaternion<Scalar>& q_prev, const Quaternion<Scalar>& q,
                                   const Quaternion<Scalar>& q_next) {
  const Vector3<Scalar> phi_next = slerpAngularVelocityBody(q, q_next, Scalar(1));
  const Vector3<Scalar> phi_prev = slerpAngularVelocityBody(q, q_prev, Scalar(1));
  return q * quatExp(Vector3<Scalar>(Scalar(-0.25) * (phi_next + phi_prev)));
}

/// Shoemake's inner points for a whole key sequence (evenly spaced keys):
/// s_0 = q_0, s_{n-1} = q_{n-1}, s_i = squadInnerPoint(q_{i-1}, q_i, q_{i+1}).
/// Pass sign-aligned keys (alignSequence) and use the same keys in squad().
template <typename Scalar>
std::vector<Quaternion<Scalar>> squadInnerPoints(std::span<const Quaternion<Scalar>> keys) {
  std::vector<Quaternion<Scalar>> s(keys.begin(), keys.end());
  for (std::size_t i = 1; i + 1 < keys.size(); ++i)
    s[i] = squadInnerPoint(keys[i - 1], keys[i], keys[i + 1]);
  return s;
}

/// SQUAD segment value at u in [0, 1]: slerp(slerp(q0, q1, u), slerp(s0, s1, u), 2u(1-u)), each
/// slerp along its great arc as given. Returns q0 at u == 0 and q1 at u == 1 exactly (plain u).
/// Preconditions: unit inputs, q0 . q1 >= 0 (aligned keys), s0 / s1 their inner points.
template <typename Scalar>
Quaternion<Scalar> squad(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1,
                         const Quaternion<Scalar>& s0, const Quaternion<Scalar>& s1,
                         const Scalar& u) {
  if (detail::isExactly(u, RealOf<Scalar>(0))) return q0;
  if (detail::isExactly(u, RealOf<Scalar>(1))) return q1;
  const Quaternion<Scalar> a = detail::slerpArc(q0, q1, u);
  const Quaternion<Scalar> b = detail::slerpArc(s0, s1, u);
  return detail::slerpArc(a, b, Scalar(Scalar(2) * u * (Scalar(1) - u)));
}

/// SQUAD segment value, angular velocity and acceleration (body and world) at u in [0, 1] for a
/// segment lasting dt seconds; analytic (file comment). Same preconditions as squad().
template <typename Scalar>
RotationState<Scalar> squadState(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1,
                                 const Quaternion<Scalar>& s0, const Quaternion<Scalar>& s1,
                                 const Scalar& u, const Scalar& dt) {
  const Vector3<Scalar> phi_a = detail::arcLog(q0, q1);
  const Vector3<Scalar> phi_b = detail::arcLog(s0, s1);
  const Quaternion<Scalar> A = detail::slerpArc(q0, q1, u);
  const Quaternion<Scalar> B = detail::slerpArc(s0, s1, u);
  const Scalar h = Scalar(2) * u * (Scalar(1) - u);
  const Scalar hd = Scalar(2) - Scalar(4) * u;
  const Scalar hdd(-4);

  // D = A^-1 B and psi = log D along the arc from A to B as given (matches slerpArc(A, B, h)).
  const Quaternion<Scalar> D = A.conjugate() * B;
  const Vector3<Scalar> psi = detail::arcLog(A, B);
  const Vector3<Scalar> phi_a_in_D = D.conjugate() * phi_a;  // R_D^T phi_a
  const Vector3<Scalar> w_D = phi_b - phi_a_in_D;
  const Vector3<Scalar> a_D = w_D.cross(phi_a_in_D);
  const Matrix3<Scalar> jr_inv_psi = rightJacobianInverse(psi);
  const Vector3<Scalar> psi_d = jr_inv_psi * w_D;
  const Vector3<Scalar> psi_dd = jr_inv_psi * (a_D - rightJacobianDirectionalTerm(psi, psi_d));

  const Vector3<Scalar> x = h * psi;
  const Vector3<Scalar> x_d = hd * psi + h * psi_d;
  const Vector3<Scalar> x_dd = hdd * psi + Scalar(2) * hd * psi_d + h * psi_dd;
  const Quaternion<Scalar> E = quatExp(x);
  const Matrix3<Scalar> jr_x = rightJacobian(x);
  const Vector3<Scalar> w_E = jr_x * x_d;
  const Vector3<Scalar> a_E = jr_x * x_dd + rightJacobianDirectionalTerm(x, x_d);
  const Vector3<Scalar> phi_a_in_E = E.conjugate() * phi_a;  // R_E^T phi_a

  Quaternion<Scalar> q;
  if (detail::isExactly(u, RealOf<Scalar>(0))) {
    q = q0;
  } else if (detail::isExactly(u, RealOf<Scalar>(1))) {
    q = q1;
  } else {
    q = detail::slerpArc(A, B, h);
  }
  return rotationStateFromUnitRates(q, Vector3<Scalar>(phi_a_in_E + w_E),
                                    Vector3<Scalar>(a_E - w_E.cross(phi_a_in_E)), dt);
}

/// Below this |a_i + b_{i+1}|^2 SquadCurve refuses a segment: its inner points are within
/// 1e-6 rad of opposite, where slerp's plane is undefined and 1 / sin(angle) amplifies rounding.
template <typename Scalar>
constexpr RealOf<Scalar> kSquadMinInnerSum2 = RealOf<Scalar>(1e-12);

/// A C1 SQUAD curve through keyframes at given times (non-uniform generalization of Shoemake's
/// inner points, file comment). Segment i spans [times[i], times[i+1]] with u in [0, 1].
/// The keys are sign-aligned on construction (key(i) may be -keys[i]).
template <typename Scalar>
class SquadCurve {
 public:
  /// Preconditions: keys.size() == times.size() >= 2, times strictly increasing, unit keys.
  /// Throws std::invalid_argument where a segment's inner points a_i, b_{i+1} are opposite
  /// quaternions (|a_i + b_{i+1}|^2 < kSquadMinInnerSum2): keys 180 degrees apart between
  /// tangents that turn back, e.g. q alternating between identity and a half turn. Their
  /// slerp has no plane, and near it the closed form returns non-unit quaternions.
  SquadCurve(std::span<const Quaternion<Scalar>> keys, std::span<const double> times)
      : keys_(alignedSequence(keys)), times_(times.begin(), times.end()) {
    assert(keys.size() == times.size() && keys.size() >= 2);
    const std::vector<Vector3<Scalar>> w =
        keyframeAngularVelocities(std::span<const Quaternion<Scalar>>(keys_), times);
    const std::size_t n = keys_.size();
    outgoing_.resize(n - 1);
    incoming_.resize(n - 1);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const Scalar h(times_[i + 1] - times_[i]);
      const Vector3<Scalar> phi = detail::arcLog(keys_[i], keys_[i + 1]);
      outgoing_[i] = keys_[i] * quatExp(Vector3<Scalar>(Scalar(0.5) * (h * w[i] - phi)));
      incoming_[i] = keys_[i + 1] * quatExp(Vector3<Scalar>(Scalar(0.5) * (phi - h * w[i + 1])));
      if ((outgoing_[i].coeffs() + incoming_[i].coeffs()).squaredNorm() <
          Scalar(kSquadMinInnerSum2<Scalar>)) {
        throw std::invalid_argument(
            "SQUAD is undefined between keyframes " + std::to_string(i) + " and " +
            std::to_string(i + 1) + " (0-based; t = " + std::to_string(times_[i]) + " and " +
            std::to_string(times_[i + 1]) +
            " s): the segment's inner control points are opposite quaternions, so the arc "
            "between them has no direction (keyframes 180 degrees apart, turning back and "
            "forth); slerp and bezier interpolate such keys");
      }
    }
  }

  std::size_t segmentCount() const { return keys_.size() - 1; }
  /// The aligned key i.
  const Quaternion<Scalar>& key(std::size_t i) const { return keys_[i]; }
  /// The inner points of segment i (a_i at its start, b_{i+1} at its end).
  const Quaternion<Scalar>& outgoing(std::size_t segment) const { return outgoing_[segment]; }
  const Quaternion<Scalar>& incoming(std::size_t segment) const { return incoming_[segment]; }
  /// Duration [s] of segment i.
  double duration(std::size_t segment) const { return times_[segment + 1] - times_[segment]; }

  /// Rotation on segment i at u in [0, 1] (key i at u == 0, key i+1 at u == 1, exactly).
  Quaternion<Scalar> evaluate(std::size_t segment, const Scalar& u) const {
    return squad(keys_[segment], keys_[segment + 1], outgoing_[segment], incoming_[segment], u);
  }
  /// Rotation with angular velocity [rad/s] and acceleration [rad/s^2] on segment i at u.
  RotationState<Scalar> state(std::size_t segment, const Scalar& u) const {
    return squadState(keys_[segment], keys_[segment + 1], outgoing_[segment], incoming_[segment], u,
                      Scalar(duration(segment)));
  }

 private:
  std::vector<Quaternion<Scalar>> keys_;
  std::vector<double> times_;
  std::vector<Quaternion<Scalar>> outgoing_, incoming_;
};

}  // namespace dqpose::dq
