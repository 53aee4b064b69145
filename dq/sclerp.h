// Screw linear interpolation (ScLERP, DQ-SLERP) of two poses and its time derivatives.
//
//   sclerp(a, b, t) = a (a^-1 b)^t = a exp(t xi),   xi = log(a^-1 b) = [v; omega]  (body twist)
// The unique constant-twist (screw) motion from a to b: rotation about one fixed line with a
// proportional slide along it. b is first sign-aligned to a (b -> -b when the real parts' dot
// a.r . b.r < 0), so the motion takes the shorter way (|omega| <= pi); b and -b give the same
// result. Left invariant: sclerp(C a, C b, t) = C sclerp(a, b, t).
// Evaluation starts from the nearer endpoint, a exp(t xi) for t <= 1/2 and b exp((t - 1) xi)
// for t > 1/2 (the same curve: a exp(xi) = b), so t = 0 returns a and t = 1 returns the aligned
// b bit for bit, and rounding grows with the distance to the nearer key, not with t.
// Derivatives of the pose q(t) = (R(t), p(t)):
//   body twist  [R^T dp/dt; omega_body] = xi                   (constant)
//   spatial     [dp/dt - omega_w x p; omega_w] = Ad(a) xi       (constant: the fixed screw axis)
//   world       [dp/dt; omega_w] = [R(t) v; R(t) omega]          (varies with t)
//   a body point x: dx_w/dt = R(t) (omega x x + v),  d2x_w/dt2 = R(t) omega x (omega x x + v).
// Precondition: a, b unit dual quaternions with rotations not exactly pi apart (there the
// shortest screw is not unique; the sign of a^-1 b's vector part decides, as in quatLog).
// References: Kavan, Collins, Zara, O'Sullivan, "Geometric skinning with approximate dual
// quaternion blending", TOG 2008, Sec. 3 (ScLERP); Shoemake 1985 (SLERP).
#pragma once

#include <type_traits>

#include "dq/dual_quaternion.h"

namespace dqpose::dq {

/// The screw motion from a to b, precomputed for evaluation at many t in [0, 1] (or beyond).
template <typename Scalar>
class ScrewInterpolator {
 public:
  /// Sign-aligns b to a by the real parts' dot (= (a^-1 b).r.w) and takes xi = log(a^-1 b).
  /// (The sign is applied by a multiply, not a branch: random inputs mispredict it half the time.)
  ScrewInterpolator(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b) : a_(a) {
    const DualQuaternion<Scalar> delta = a.inverse() * b;
    const Scalar sign = delta.real().w() < Scalar(0) ? Scalar(-1) : Scalar(1);
    b_ = scaled(b, sign);
    xi_ = scaled(delta, sign).log();
    quarter_omega2_ = Scalar(0.25) * (xi_[3] * xi_[3] + xi_[4] * xi_[4] + xi_[5] * xi_[5]);
    omega_dot_v_ = xi_[3] * xi_[0] + xi_[4] * xi_[1] + xi_[5] * xi_[2];
  }

  /// q(t) = a exp(t xi) (computed as b exp((t - 1) xi) for t > 1/2); exact at t = 0 and 1.
  DualQuaternion<Scalar> operator()(const Scalar& t) const {
    const bool from_b = t > Scalar(0.5);
    const DualQuaternion<Scalar>& base = from_b ? b_ : a_;
    const Scalar u = from_b ? Scalar(t - Scalar(1)) : t;
    return base * DualQuaternion<Scalar>::expScaled(xi_, u, quarter_omega2_, omega_dot_v_);
  }

  /// The start pose a.
  const DualQuaternion<Scalar>& start() const { return a_; }
  /// The end pose b, sign-aligned to a (the value returned at t = 1).
  const DualQuaternion<Scalar>& end() const { return b_; }

  /// Body twist xi = [v; omega] = log(a^-1 b): q'(t) = q(t) (omega + eps v)/2; constant.
  const Vector6<Scalar>& bodyTwist() const { return xi_; }

  /// Spatial twist Ad(a) xi (constant along the screw): q'(t) q(t)^-1 = (omega_w + eps v_s)/2.
  Vector6<Scalar> spatialTwist() const { return a_.adjointTimes(xi_); }

  /// World twist at t: [dp/dt; omega_w] = [R(t) v; R(t) omega] (origin velocity, angular
  /// velocity, both in world coordinates).
  Vector6<Scalar> worldTwist(const Scalar& t) const {
    const DualQuaternion<Scalar> q = (*this)(t);
    Vector6<Scalar> out;
    out.template head<3>() = q.transformVector(Vector3<Scalar>(xi_.template head<3>()));
    out.template tail<3>() = q.transformVector(Vector3<Scalar>(xi_.template tail<3>()));
    return out;
  }

  /// World velocity of the body point x_body at t: R(t) (omega x x_body + v).
  Vector3<Scalar> velocity(const Scalar& t,
                           const Vector3<Scalar>& x_body = Vector3<Scalar>::Zero()) const {
    return (*this)(t).transformVector(bodyPointVelocity(x_body));
  }

  /// World acceleration of the body point x_body at t: R(t) omega x (omega x x_body + v).
  Vector3<Scalar> acceleration(const Scalar& t,
                               const Vector3<Scalar>& x_body = Vector3<Scalar>::Zero()) const {
    const Vector3<Scalar> w = xi_.template tail<3>();
    return (*this)(t).transformVector(Vector3<Scalar>(w.cross(bodyPointVelocity(x_body))));
  }

 private:
  static DualQuaternion<Scalar> scaled(const DualQuaternion<Scalar>& q, const Scalar& s) {
    Quaternion<Scalar> r = q.real(), d = q.dual();
    r.coeffs() *= s;
    d.coeffs() *= s;
    return DualQuaternion<Scalar>(r, d);
  }

  Vector3<Scalar> bodyPointVelocity(const Vector3<Scalar>& x_body) const {
    const Vector3<Scalar> w = xi_.template tail<3>();
    return w.cross(x_body) + Vector3<Scalar>(xi_.template head<3>());
  }

  DualQuaternion<Scalar> a_;
  DualQuaternion<Scalar> b_;
  Vector6<Scalar> xi_;
  Scalar quarter_omega2_;  // |omega|^2 / 4 of xi_
  Scalar omega_dot_v_;     // omega . v of xi_
};

/// ScLERP a (a^-1 b)^t: the screw motion from a (t = 0) to b (t = 1), shortest way; see the
/// file comment. t outside [0, 1] extrapolates along the same screw.
template <typename Scalar>
DualQuaternion<Scalar> sclerp(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b,
                              const std::type_identity_t<Scalar>& t) {
  return ScrewInterpolator<Scalar>(a, b)(t);
}

/// Constant body twist log(a^-1 b) (b sign-aligned) of sclerp(a, b, .) per unit t.
template <typename Scalar>
Vector6<Scalar> sclerpBodyTwist(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b) {
  return ScrewInterpolator<Scalar>(a, b).bodyTwist();
}

/// World twist [dp/dt; omega_w] of sclerp(a, b, .) at t (per unit t).
template <typename Scalar>
Vector6<Scalar> sclerpWorldTwist(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b,
                                 const std::type_identity_t<Scalar>& t) {
  return ScrewInterpolator<Scalar>(a, b).worldTwist(t);
}

/// Velocity dp/dt of the translation path of sclerp(a, b, .) at t (per unit t).
template <typename Scalar>
Vector3<Scalar> sclerpVelocity(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b,
                               const std::type_identity_t<Scalar>& t) {
  return ScrewInterpolator<Scalar>(a, b).velocity(t);
}

/// Acceleration d2p/dt2 of the translation path of sclerp(a, b, .) at t (per unit t^2).
template <typename Scalar>
Vector3<Scalar> sclerpAcceleration(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b,
                                   const std::type_identity_t<Scalar>& t) {
  return ScrewInterpolator<Scalar>(a, b).acceleration(t);
}

}  // namespace dqpose::dq
