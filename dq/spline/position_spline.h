// Cumulative (= ordinary) B-spline in R^3 of runtime order k = 2 .. 8, holding a knot vector
// and control points, dispatched to the compile-time-order segment code of r3_segment.h:
//   p(t) = p_s + sum_{j=1}^{k-1} lambda_j(t) (p_{s+j} - p_{s+j-1}),   s = knots().segment(t).
// Jacobians w.r.t. the control points are the basis weights (R3SplineJacobians). Outside
// [tMin, tMax] the end segments are extrapolated (see KnotVector::segment).
#pragma once

#include <array>
#include <stdexcept>
#include <utility>
#include <vector>

#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/r3_segment.h"

namespace dqpose::dq {

/// Control-point weights of a runtime-order position spline at one time (J = weight * I3),
/// entries 0 .. count-1 for control points first_control_point + i. See R3Jacobians.
struct R3SplineJacobians {
  int first_control_point = 0;
  int count = 0;
  std::array<double, kMaxSplineOrder> position{};
  std::array<double, kMaxSplineOrder> velocity{};
  std::array<double, kMaxSplineOrder> acceleration{};
};

/// Cumulative (= ordinary) B-spline in R^3.
template <typename Scalar>
class PositionSpline {
 public:
  PositionSpline() = default;
  /// Throws std::invalid_argument if the control point count does not match the knots.
  PositionSpline(KnotVector knots, std::vector<Vector3<Scalar>> control_points)
      : knots_(std::move(knots)), ctrl_(std::move(control_points)) {
    if (static_cast<int>(ctrl_.size()) != knots_.numControlPoints())
      throw std::invalid_argument(
          "PositionSpline: control point count does not match the knot vector");
  }

  const KnotVector& knots() const { return knots_; }
  int order() const { return knots_.order(); }
  double tMin() const { return knots_.tMin(); }
  double tMax() const { return knots_.tMax(); }
  int numControlPoints() const { return static_cast<int>(ctrl_.size()); }
  const std::vector<Vector3<Scalar>>& controlPoints() const { return ctrl_; }
  const Vector3<Scalar>& controlPoint(int i) const { return ctrl_[static_cast<std::size_t>(i)]; }
  void setControlPoint(int i, const Vector3<Scalar>& p) { ctrl_[static_cast<std::size_t>(i)] = p; }

  /// Position, velocity, acceleration at t (derivatives in {0, 1, 2}); jac optional.
  R3Sample<Scalar> evaluate(double t, int derivatives = 2, R3SplineJacobians* jac = nullptr) const {
    return evaluateSegment(knots_.segment(t), t, derivatives, jac);
  }
  Vector3<Scalar> position(double t) const { return evaluate(t, 0).position; }

  /// The polynomial piece of segment s at t.
  R3Sample<Scalar> evaluateSegment(int s, double t, int derivatives = 2,
                                   R3SplineJacobians* jac = nullptr) const {
    return detail::dispatchSplineOrder(order(), [&](auto k) {
      constexpr int K = decltype(k)::value;
      const CumulativeBasis<K> b = knots_.template basis<K>(s, t, derivatives);
      std::array<Vector3<Scalar>, K> c;
      for (int j = 0; j < K; ++j) c[j] = ctrl_[static_cast<std::size_t>(s + j)];
      if (jac == nullptr) return r3SegmentEvaluate<K, Scalar>(c, b, derivatives);
      R3Jacobians<K> jk;
      const R3Sample<Scalar> r = r3SegmentEvaluate<K, Scalar>(c, b, derivatives, &jk);
      *jac = R3SplineJacobians{};
      jac->first_control_point = s;
      jac->count = K;
      for (int i = 0; i < K; ++i) {
        jac->position[i] = jk.position[i];
        jac->velocity[i] = jk.velocity[i];
        jac->acceleration[i] = jk.acceleration[i];
      }
      return r;
    });
  }

 private:
  KnotVector knots_;
  std::vector<Vector3<Scalar>> ctrl_;
};

}  // namespace dqpose::dq
