// The split pose spline R3 x SO3: a rotation spline and a position spline on ONE knot vector
// (the same order and knots), world_T_body(t) with rotation = world_R_body and position =
// world_p_body. Angular velocity / acceleration are in the BODY frame (So3Sample), linear
// velocity / acceleration in the WORLD frame.
#pragma once

#include <stdexcept>
#include <utility>
#include <vector>

#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/cumulative_spline.h"
#include "dq/spline/position_spline.h"

namespace dqpose::dq {

/// A pose world_T_body(t) and its derivatives from the split spline R3 x SO3.
template <typename Scalar>
struct PoseSample {
  Quaternion<Scalar> rotation;           // world_R_body
  Vector3<Scalar> position;              // world_p_body [m]
  Vector3<Scalar> angular_velocity;      // body frame [rad/s]
  Vector3<Scalar> angular_acceleration;  // body frame [rad/s^2]
  Vector3<Scalar> velocity;              // world frame [m/s]
  Vector3<Scalar> acceleration;          // world frame [m/s^2]
};

/// Split pose spline: independent cumulative B-splines for rotation and position on ONE knot
/// vector (the same order and knots).
template <typename Scalar>
class PoseSpline {
 public:
  PoseSpline() = default;
  PoseSpline(const KnotVector& knots, std::vector<Quaternion<Scalar>> rotations,
             std::vector<Vector3<Scalar>> positions)
      : rotation_(knots, std::move(rotations)), position_(knots, std::move(positions)) {}
  /// Throws std::invalid_argument unless both splines have equal knot vectors.
  PoseSpline(RotationSpline<Scalar> rotation, PositionSpline<Scalar> position)
      : rotation_(std::move(rotation)), position_(std::move(position)) {
    if (!(rotation_.knots() == position_.knots()))
      throw std::invalid_argument("PoseSpline: rotation and position splines need the same knots");
  }

  const KnotVector& knots() const { return rotation_.knots(); }
  int order() const { return rotation_.order(); }
  double tMin() const { return rotation_.tMin(); }
  double tMax() const { return rotation_.tMax(); }
  const RotationSpline<Scalar>& rotationSpline() const { return rotation_; }
  const PositionSpline<Scalar>& positionSpline() const { return position_; }
  RotationSpline<Scalar>& rotationSpline() { return rotation_; }
  PositionSpline<Scalar>& positionSpline() { return position_; }

  /// world_T_body(t) with derivatives (derivatives in {0, 1, 2}; unrequested ones zero).
  PoseSample<Scalar> evaluate(double t, int derivatives = 2) const {
    const int s = knots().segment(t);
    const So3Sample<Scalar> r = rotation_.evaluateSegment(s, t, derivatives);
    const R3Sample<Scalar> p = position_.evaluateSegment(s, t, derivatives);
    return {r.rotation, p.position,    r.angular_velocity, r.angular_acceleration,
            p.velocity, p.acceleration};
  }

 private:
  RotationSpline<Scalar> rotation_;
  PositionSpline<Scalar> position_;
};

}  // namespace dqpose::dq
