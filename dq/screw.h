// Screw parameters of a rigid motion (Chasles): rotation by theta about a line, plus a
// translation d along that line.
//
// A unit dual quaternion with real part folded to w >= 0 is (Daniilidis 1999, Eq. 11-12)
//   q = cos(th_hat/2) + sin(th_hat/2) l_hat,   th_hat = th + eps d,   l_hat = l + eps m,
//   r = (cos(th/2), sin(th/2) l),
//   d = (-(d/2) sin(th/2), (d/2) cos(th/2) l + sin(th/2) m),
// with l the unit axis direction, m = p x l the moment of the line (p any point on it), and
// d ("pitch" here: the translation along the axis in metres, not per radian). The twist is
// log(q) = [th m + d l; th l]. Translation: t = d l + (I - R) p.
// References: Daniilidis, "Hand-eye calibration using dual quaternions", IJRR 1999;
// Kavan et al., "Geometric skinning with approximate dual quaternion blending", TOG 2008.
#pragma once

#include <cmath>

#include "dq/dual_quaternion.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"

namespace dqpose::dq {

/// Screw parameters (l, th, d, m) of a rigid motion; see the file comment.
template <typename Scalar>
struct Screw {
  Vector3<Scalar> axis;    ///< unit direction l of the screw axis
  Scalar angle;            ///< rotation th about the axis [rad], in [0, pi] from toScrew
  Scalar pitch;            ///< translation d along the axis [m] (t . l)
  Vector3<Scalar> moment;  ///< m = p x l for any point p on the axis

  /// The point of the axis closest to the origin: l x m.
  Vector3<Scalar> point() const { return axis.cross(moment); }
};

/// Screw parameters of the unit dual quaternion q (q and -q give the same screw; th in [0, pi]).
///   th = 2 atan2(|r.v|, |r.w|),  l = r.v / |r.v|,  d = t . l,
///   p = 1/2 (t - d l) + 1/2 cot(th/2) l x t  (closest axis point),  m = p x l.
/// Special cases (th = 0 exactly, r.v = 0): a pure translation gives l = t/|t|, d = |t|, m = 0;
/// the identity gives l = (0, 0, 1), d = 0, m = 0 (documented choice; no NaN). For th -> 0 with
/// a translation off the axis, p moves out as |t_perp| / th: the axis is ill-conditioned
/// there by nature (a near-pure translation is a rotation about a far-away axis).
/// Precondition: the class invariants of DualQuaternion.
template <typename Scalar>
Screw<Scalar> toScrew(const DualQuaternion<Scalar>& q) {
  using std::atan2;
  using std::sqrt;
  const DualQuaternion<Scalar> qf = q.real().w() < Scalar(0) ? -q : q;
  const Vector3<Scalar> t = qf.translation();
  const Vector3<Scalar> rv = qf.real().vec();
  const Scalar n2 = rv.squaredNorm();
  Screw<Scalar> s;
  s.moment.setZero();
  if (n2 == Scalar(0)) {
    s.angle = Scalar(0);
    const Scalar t2 = t.squaredNorm();
    if (t2 == Scalar(0)) {
      s.axis = Vector3<Scalar>::UnitZ();
      s.pitch = Scalar(0);
    } else {
      s.pitch = sqrt(t2);
      s.axis = t / s.pitch;
    }
    return s;
  }
  const Scalar sin_half = sqrt(n2);
  const Scalar cos_half = qf.real().w();
  s.axis = rv / sin_half;
  s.angle = Scalar(2) * atan2(sin_half, cos_half);
  s.pitch = t.dot(s.axis);
  const Vector3<Scalar> p =
      Scalar(0.5) * (t - s.pitch * s.axis + (cos_half / sin_half) * s.axis.cross(t));
  s.moment = p.cross(s.axis);
  return s;
}

/// The unit dual quaternion of the screw s (any th, l unit and l . m = 0 as preconditions):
///   r = (cos(th/2), sin(th/2) l),  d = (-(d/2) sin(th/2), (d/2) cos(th/2) l + sin(th/2) m).
template <typename Scalar>
DualQuaternion<Scalar> fromScrew(const Screw<Scalar>& s) {
  using std::cos;
  using std::sin;
  const Scalar half = Scalar(0.5) * s.angle;
  const Scalar sh = sin(half), ch = cos(half);
  const Scalar half_d = Scalar(0.5) * s.pitch;
  const Vector3<Scalar> rv = sh * s.axis;
  const Vector3<Scalar> dv = (half_d * ch) * s.axis + sh * s.moment;
  return DualQuaternion<Scalar>(quatFromXyzw(rv[0], rv[1], rv[2], ch),
                                quatFromXyzw(dv[0], dv[1], dv[2], Scalar(-half_d * sh)));
}

/// The twist [th m + d l; th l] of the screw s: DualQuaternion::exp(screwTwist(s)) == fromScrew(s).
template <typename Scalar>
Vector6<Scalar> screwTwist(const Screw<Scalar>& s) {
  Vector6<Scalar> xi;
  xi.template head<3>() = s.angle * s.moment + s.pitch * s.axis;
  xi.template tail<3>() = s.angle * s.axis;
  return xi;
}

}  // namespace dqpose::dq
