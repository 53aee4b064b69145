// C1 piecewise cubic curves in R3: the translation companions of the `squad` and `bezier`
// methods of `dqpose interp` (the rotation goes through squad.h / bezier.h with the same kind
// of keyframe tangents).
//
// Segment i from p_i (time t_i) to p_{i+1} (t_{i+1}), h = t_{i+1} - t_i, u = (t - t_i)/h in [0, 1],
// tangents m_i [units/s]:
//   cubic Hermite  p(u) = H00(u) p_i + H10(u) h m_i + H01(u) p_{i+1} + H11(u) h m_{i+1}
//                  H00 = (1 + 2u)(1 - u)^2, H10 = u (1 - u)^2, H01 = u^2 (3 - 2u), H11 = u^2 (u -
//                  1)
//   cubic Bézier   the same curve with P0 = p_i, P1 = p_i + h m_i / 3, P2 = p_{i+1} - h m_{i+1} /
//   3, P3 = p_{i+1}
// velocity = dp/du / h, acceleration = d2p/du2 / h^2. Both forms return the keys exactly at u =
// 0, 1.
//
// Keyframe tangents (keyframeVelocities, detail/keyframe_tangents.h): the derivative at t_i of
// the parabola through three neighbouring keys (non-uniform Catmull-Rom, a.k.a. Bessel tangents),
//   m_i = (h_i d_{i-1} + h_{i-1} d_i) / (h_{i-1} + h_i),   d_i = (p_{i+1} - p_i) / h_i,
// exact for quadratic motion, (p_{i+1} - p_{i-1}) / (2h) for uniform spacing; chord slopes at
// the two ends (m_0 = d_0, m_{n-1} = d_{n-2}), so constant-velocity motion is reproduced exactly.
// Next to an interval more than 3x shorter a tangent is scaled down until its handles stay
// within the adjacent chords' length of the key (the reach limit of detail/keyframe_tangents.h:
// a key 1 ns after another cannot throw the curve hundreds of metres out).
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <span>
#include <vector>

#include "dq/detail/keyframe_tangents.h"
#include "dq/quaternion.h"

namespace dqpose::dq {

/// Position, velocity and acceleration of an R3 curve at one time.
template <typename Scalar>
struct R3State {
  Vector3<Scalar> position;
  Vector3<Scalar> velocity;
  Vector3<Scalar> acceleration;
};

/// Keyframe tangents [units/s] (file comment). Preconditions: points.size() == times.size() >= 2,
/// times strictly increasing.
template <typename Scalar>
std::vector<Vector3<Scalar>> keyframeVelocities(std::span<const Vector3<Scalar>> points,
                                                std::span<const double> times) {
  assert(points.size() == times.size());
  return detail::besselTangents<Scalar>(times, [&](std::size_t i, const Scalar& h) {
    return Vector3<Scalar>((points[i + 1] - points[i]) / h);
  });
}

/// Cubic Hermite segment value at u in [0, 1]; m0, m1 in units per second, dt the duration [s].
template <typename Scalar>
Vector3<Scalar> hermiteCubic(const Vector3<Scalar>& p0, const Vector3<Scalar>& m0,
                             const Vector3<Scalar>& p1, const Vector3<Scalar>& m1, const Scalar& u,
                             const Scalar& dt) {
  const Scalar v = Scalar(1) - u;
  const Scalar h00 = (Scalar(1) + Scalar(2) * u) * v * v;
  const Scalar h10 = u * v * v;
  const Scalar h01 = u * u * (Scalar(3) - Scalar(2) * u);
  const Scalar h11 = u * u * (u - Scalar(1));
  return h00 * p0 + h01 * p1 + (h10 * dt) * m0 + (h11 * dt) * m1;
}

/// Cubic Hermite segment value, velocity and acceleration at u.
template <typename Scalar>
R3State<Scalar> hermiteCubicState(const Vector3<Scalar>& p0, const Vector3<Scalar>& m0,
                                  const Vector3<Scalar>& p1, const Vector3<Scalar>& m1,
                                  const Scalar& u, const Scalar& dt) {
  const Scalar v = Scalar(1) - u;
  const Vector3<Scalar> chord = p1 - p0;
  R3State<Scalar> s;
  s.position = hermiteCubic(p0, m0, p1, m1, u, dt);
  // dp/du = 6u(1-u) (p1 - p0) + (1-u)(1-3u) dt m0 + u(3u-2) dt m1
  s.velocity = (Scalar(6) * u * v / dt) * chord + (v * (Scalar(1) - Scalar(3) * u)) * m0 +
               (u * (Scalar(3) * u - Scalar(2))) * m1;
  // d2p/du2 = (6 - 12u)(p1 - p0) + (6u - 4) dt m0 + (6u - 2) dt m1
  s.acceleration = ((Scalar(6) - Scalar(12) * u) / (dt * dt)) * chord +
                   ((Scalar(6) * u - Scalar(4)) / dt) * m0 +
                   ((Scalar(6) * u - Scalar(2)) / dt) * m1;
  return s;
}

/// Cubic Bézier value at u in [0, 1] from control points P0..P3.
template <typename Scalar>
Vector3<Scalar> bezierCubic(const Vector3<Scalar>& P0, const Vector3<Scalar>& P1,
                            const Vector3<Scalar>& P2, const Vector3<Scalar>& P3, const Scalar& u) {
  const Scalar v = Scalar(1) - u;
  return (v * v * v) * P0 + (Scalar(3) * u * v * v) * P1 + (Scalar(3) * u * u * v) * P2 +
         (u * u * u) * P3;
}

/// Cubic Bézier value, velocity and acceleration at u for a segment lasting dt seconds.
template <typename Scalar>
R3State<Scalar> bezierCubicState(const Vector3<Scalar>& P0, const Vector3<Scalar>& P1,
                                 const Vector3<Scalar>& P2, const Vector3<Scalar>& P3,
                                 const Scalar& u, const Scalar& dt) {
  const Scalar v = Scalar(1) - u;
  R3State<Scalar> s;
  s.position = bezierCubic(P0, P1, P2, P3, u);
  const Vector3<Scalar> d0 = P1 - P0, d1 = P2 - P1, d2 = P3 - P2;
  s.velocity = (Scalar(3) / dt) * ((v * v) * d0 + (Scalar(2) * u * v) * d1 + (u * u) * d2);
  s.acceleration = (Scalar(6) / (dt * dt)) * (v * (d1 - d0) + u * (d2 - d1));
  return s;
}

/// C1 piecewise cubic Hermite curve through keyframes with keyframeVelocities tangents.
/// Segment i spans [times[i], times[i+1]], u in [0, 1].
template <typename Scalar>
class CubicR3Curve {
 public:
  /// Preconditions: points.size() == times.size() >= 2, times strictly increasing.
  CubicR3Curve(std::span<const Vector3<Scalar>> points, std::span<const double> times)
      : points_(points.begin(), points.end()),
        times_(times.begin(), times.end()),
        tangents_(keyframeVelocities(points, times)) {}

  std::size_t segmentCount() const { return points_.size() - 1; }
  double duration(std::size_t segment) const { return times_[segment + 1] - times_[segment]; }
  /// Tangent [units/s] at key i.
  const Vector3<Scalar>& tangent(std::size_t i) const { return tangents_[i]; }

  /// Position on segment i at u in [0, 1] (exactly the keys at u == 0 and 1).
  Vector3<Scalar> evaluate(std::size_t segment, const Scalar& u) const {
    return hermiteCubic(points_[segment], tangents_[segment], points_[segment + 1],
                        tangents_[segment + 1], u, Scalar(duration(segment)));
  }
  /// Position, velocity [units/s] and acceleration [units/s^2] on segment i at u.
  R3State<Scalar> state(std::size_t segment, const Scalar& u) const {
    return hermiteCubicState(points_[segment], tangents_[segment], points_[segment + 1],
                             tangents_[segment + 1], u, Scalar(duration(segment)));
  }
  /// The equivalent cubic Bézier control points of segment i.
  std::array<Vector3<Scalar>, 4> bezierControlPoints(std::size_t segment) const {
    const Scalar h3(duration(segment) / 3.0);
    return {points_[segment], Vector3<Scalar>(points_[segment] + h3 * tangents_[segment]),
            Vector3<Scalar>(points_[segment + 1] - h3 * tangents_[segment + 1]),
            points_[segment + 1]};
  }

 private:
  std::vector<Vector3<Scalar>> points_;
  std::vector<double> times_;
  std::vector<Vector3<Scalar>> tangents_;
};

}  // namespace dqpose::dq
