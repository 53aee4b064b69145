// Dual-quaternion linear blending (DLB) of weighted poses.
//
//   dlb(q_i, w_i) = c / |c|,   c = sum_i w_i s_i q_i,   s_i = sign(q_pivot.r . q_i.r)  (+1 at 0)
// where |c| is the dual-number norm, i.e. DualQuaternion::normalized(): r/|r| and the dual
// part projected so r . d = 0. The sign alignment makes q and -q blend alike (antipodality).
// DLB is a closed-form, left- and right-invariant approximation of the screw average, smooth in the
// weights, exact for pure translations and for poses sharing one rotation. For two poses,
// a^-1 dlb(a, b, t) = normalize((1 - t) + t a^-1 b) is a dual-number combination of 1 and
// a^-1 b, so DLB moves on ScLERP's screw axis, with angle and slide advancing nonlinearly in t;
// at t = 1/2 it equals sclerp(a, b, 1/2) (the nlerp half-angle is exactly th/4).
// Preconditions: unit dual quaternions; the weighted real sum c.r != 0 (e.g. non-negative
// weights with a positive sum and rotations less than pi apart from the pivot).
// Reference: Kavan, Collins, Zara, O'Sullivan, "Geometric skinning with approximate dual
// quaternion blending", ACM TOG 27(4), 2008 (also "Skinning with dual quaternions", I3D 2007).
#pragma once

#include <cassert>
#include <cstddef>
#include <span>
#include <type_traits>
#include <vector>

#include "dq/dual_quaternion.h"

namespace dqpose::dq {

/// Which input the others are sign-aligned to before summation.
enum class DlbPivot {
  kFirst,     ///< poses[0]
  kHeaviest,  ///< the pose with the largest weight (the first one on ties)
};

/// Weighted DLB of poses (same size as weights); see the file comment.
template <typename Scalar>
DualQuaternion<Scalar> dlb(std::span<const DualQuaternion<Scalar>> poses,
                           std::span<const Scalar> weights, DlbPivot pivot = DlbPivot::kFirst) {
  assert(!poses.empty() && poses.size() == weights.size());
  std::size_t p = 0;
  if (pivot == DlbPivot::kHeaviest) {
    for (std::size_t i = 1; i < weights.size(); ++i) {
      if (weights[i] > weights[p]) p = i;
    }
  }
  const Vector4<Scalar> pivot_r = poses[p].real().coeffs();
  Vector8<Scalar> c = Vector8<Scalar>::Zero();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Scalar w =
        pivot_r.dot(poses[i].real().coeffs()) < Scalar(0) ? Scalar(-weights[i]) : weights[i];
    c += w * poses[i].coeffs();
  }
  return DualQuaternion<Scalar>::fromCoeffs(c).normalized();
}

/// Weighted DLB, std::vector convenience overload.
template <typename Scalar>
DualQuaternion<Scalar> dlb(const std::vector<DualQuaternion<Scalar>>& poses,
                           const std::vector<Scalar>& weights, DlbPivot pivot = DlbPivot::kFirst) {
  return dlb(std::span<const DualQuaternion<Scalar>>(poses), std::span<const Scalar>(weights),
             pivot);
}

/// Two-pose DLB: normalize((1 - t) a + t s b), s = sign(a.r . b.r). Returns a at t = 0 and
/// b (sign-aligned to a) at t = 1 up to the rounding of normalized().
template <typename Scalar>
DualQuaternion<Scalar> dlb(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b,
                           const std::type_identity_t<Scalar>& t) {
  const Scalar wb = a.real().coeffs().dot(b.real().coeffs()) < Scalar(0) ? Scalar(-t) : t;
  const Vector8<Scalar> c = (Scalar(1) - t) * a.coeffs() + wb * b.coeffs();
  return DualQuaternion<Scalar>::fromCoeffs(c).normalized();
}

/// Velocities of the two-pose DLB dlb(a, b, u) for a blend lasting dt seconds: the body angular
/// velocity [rad/s] and the world velocity dp/dt [m/s] of the translation. With
/// c(u) = (1 - u) a + u b (b aligned), n = |c_r|, r = c_r / n, e = c_d / n, d = e - r (r . e) (the
/// normalized pose r + eps d):
///   n' = r . c_r',  r' = (c_r' - r n') / n,  e' = (c_d' - e n') / n,
///   d' = e' - r' (r . e) - r (r' . e + r . e'),
///   omega_body = 2 vec(r^* r') / dt,  dp/dt = 2 vec(d' r^* + d r'^*) / dt   (p = 2 vec(d r^*)).
template <typename Scalar>
inline void dlbVelocities(const DualQuaternion<Scalar>& a, const DualQuaternion<Scalar>& b,
                          const Scalar& u, const Scalar& dt, Vector3<Scalar>* omega_body,
                          Vector3<Scalar>* velocity_world) {
  using std::sqrt;
  const Vector4<Scalar> ar = a.real().coeffs(), ad = a.dual().coeffs();
  const Scalar sign = ar.dot(b.real().coeffs()) < Scalar(0) ? Scalar(-1) : Scalar(1);
  const Vector4<Scalar> br = sign * b.real().coeffs(), bd = sign * b.dual().coeffs();
  const Vector4<Scalar> cr = (Scalar(1) - u) * ar + u * br, cd = (Scalar(1) - u) * ad + u * bd;
  const Vector4<Scalar> dcr = br - ar, dcd = bd - ad;
  const Scalar inv_n = Scalar(1) / sqrt(cr.squaredNorm());
  const Vector4<Scalar> r = cr * inv_n, e = cd * inv_n;
  const Scalar dn = r.dot(dcr);
  const Vector4<Scalar> dr = (dcr - r * dn) * inv_n;
  const Vector4<Scalar> de = (dcd - e * dn) * inv_n;
  const Scalar re = r.dot(e);
  const Vector4<Scalar> d = e - r * re;
  const Vector4<Scalar> dd = de - dr * re - r * (dr.dot(e) + r.dot(de));
  *omega_body = twiceVecConjProduct(r, dr) / dt;
  *velocity_world = (twiceVecProductConj(dd, r) + twiceVecProductConj(d, dr)) / dt;
}

}  // namespace dqpose::dq
