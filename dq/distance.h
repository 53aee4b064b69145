// Distances between rotations given as unit quaternions; all are invariant under q -> -q.
//
// With d = |q0 - q1| and s = |q0 + q1| (unit inputs: d = 2 sin(theta/4), s = 2 cos(theta/4) for
// the aligned pair, d^2 + s^2 = 4), theta the angle of the rotation q0^-1 q1:
//   geodesicAngle            theta = 4 atan2(min(d, s), max(d, s))           in [0, pi]
//   chordalDistance          min(d, s) = 2 sin(theta/4)                       in [0, sqrt 2]
//   rotationChordalDistance  ||R0 - R1||_F = 2 sqrt(2) sin(theta/2) = sqrt(2) d s   in [0, 2 sqrt
//   2]
// Differences of nearly equal quaternions are exact in floating point, so these are accurate
// to a few ulp at every angle (no acos, no 1 - cos cancellation); see Hartley et al.,
// "Rotation Averaging", IJCV 2013, for the metrics.
// Jets: theta and the chordal distances are |.|-like at q0 = +-q1 (a cone), so their
// derivative is undefined there (NaN); use a squared distance or quatLog in residuals.
#pragma once

#include "dq/quaternion.h"

namespace dqpose::dq {

/// Angle [rad] of the rotation q0^-1 q1, in [0, pi]: 4 atan2(min(d, s), max(d, s)).
/// Preconditions: q0, q1 unit (an error of k ulp in a norm gives ~k ulp of angle).
template <typename Scalar>
Scalar geodesicAngle(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1) {
  using std::atan2;
  using std::sqrt;
  const Scalar d = sqrt((q0.coeffs() - q1.coeffs()).squaredNorm());
  const Scalar s = sqrt((q0.coeffs() + q1.coeffs()).squaredNorm());
  return d < s ? Scalar(4) * atan2(d, s) : Scalar(4) * atan2(s, d);
}

/// Chordal quaternion distance min(|q0 - q1|, |q0 + q1|) = 2 sin(theta/4).
template <typename Scalar>
Scalar chordalDistance(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1) {
  using std::sqrt;
  const Scalar d2 = (q0.coeffs() - q1.coeffs()).squaredNorm();
  const Scalar s2 = (q0.coeffs() + q1.coeffs()).squaredNorm();
  return sqrt(d2 < s2 ? d2 : s2);
}

/// Chordal (Frobenius) distance of the rotation matrices, ||R(q0) - R(q1)||_F
/// = 2 sqrt(2) sin(theta/2) = sqrt(2) |q0 - q1| |q0 + q1|, without forming the matrices.
template <typename Scalar>
Scalar rotationChordalDistance(const Quaternion<Scalar>& q0, const Quaternion<Scalar>& q1) {
  using std::sqrt;
  const Scalar d2 = (q0.coeffs() - q1.coeffs()).squaredNorm();
  const Scalar s2 = (q0.coeffs() + q1.coeffs()).squaredNorm();
  return sqrt(Scalar(2) * d2 * s2);
}

/// ||R0 - R1||_F for two rotation matrices.
template <typename Scalar>
Scalar rotationChordalDistance(const Matrix3<Scalar>& R0, const Matrix3<Scalar>& R1) {
  using std::sqrt;
  return sqrt((R0 - R1).squaredNorm());
}

}  // namespace dqpose::dq
