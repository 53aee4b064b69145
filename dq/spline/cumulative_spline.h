// User-facing cumulative B-spline on a Lie group (dq/lie/), holding a knot vector and control
// points; runtime order k = 2 .. 8, dispatched to the compile-time-order segment code of
// dq/spline/segment.h:
//
//   X(t) = X_s prod_{j=1}^{k-1} exp(lambda_j(t) d_{s+j-1}),   d_i = log(X_i^-1 X_{i+1})
//
// with s = knots().segment(t) and lambda the cumulative basis (dq/spline/basis.h). The spline
// caches the n - 1 increments d_i, so evaluation costs no logarithm (setControlPoint refreshes
// the two increments it touches). Outputs are those of SegmentSample (value, body velocity,
// body acceleration); Jacobians: control points perturbed on the right, X_i <- X_i exp(delta_i),
// the value on the right (SegmentJacobians). Outside [tMin, tMax] the end segments are
// extrapolated (see KnotVector::segment).
//
//   RotationSpline<Scalar>        = CumulativeSpline<So3Group<Scalar>>   world_R_body
//   DualQuaternionSpline<Scalar>  = CumulativeSpline<Se3Group<Scalar>, ControlPointSigns::kAligned>
//                                   world_T_body, screw motion between control points
#pragma once

#include <array>
#include <concepts>
#include <stdexcept>
#include <utility>
#include <vector>

#include "dq/lie/se3.h"
#include "dq/lie/so3.h"
#include "dq/spline/basis.h"
#include "dq/spline/segment.h"

namespace dqpose::dq {

/// Whether a spline keeps its control points' signs (X and -X are the same element) as given,
/// or sign-aligns them: X_i replaced by -X_i when it lies in the other hemisphere than X_{i-1}
/// (Group::oppositeSign), so the curve's coefficients are continuous across knots, not only
/// its value.
enum class ControlPointSigns { kAsGiven, kAligned };

/// Control-point Jacobians of a runtime-order spline at one time: entries 0 .. count-1 of the
/// SegmentJacobians arrays belong to control points first_control_point + i (count == order).
template <typename Group>
struct SplineJacobians : SegmentJacobians<Group, kMaxSplineOrder> {
  int first_control_point = 0;
  int count = 0;
};

template <typename Scalar>
using So3SplineJacobians = SplineJacobians<So3Group<Scalar>>;
template <typename Scalar>
using Se3SplineJacobians = SplineJacobians<Se3Group<Scalar>>;

/// Cumulative B-spline on the group (file comment). Invariants: controlPoints().size() ==
/// knots().numControlPoints(); increments() consistent with controlPoints(); with
/// ControlPointSigns::kAligned, consecutive control points in one hemisphere (controlPoint(i)
/// returns the aligned value). Precondition: consecutive control points less than pi apart in
/// rotation.
template <typename Group, ControlPointSigns kSigns = ControlPointSigns::kAsGiven>
class CumulativeSpline {
 public:
  using Scalar = typename Group::Scalar;
  using Element = typename Group::Element;
  using Tangent = typename Group::Tangent;
  using Sample = SegmentSample<Group>;

  CumulativeSpline() = default;
  /// Throws std::invalid_argument if the control point count does not match the knots.
  CumulativeSpline(KnotVector knots, std::vector<Element> control_points)
      : knots_(std::move(knots)), ctrl_(std::move(control_points)) {
    if (static_cast<int>(ctrl_.size()) != knots_.numControlPoints())
      throw std::invalid_argument(
          "CumulativeSpline: control point count does not match the knot vector");
    if constexpr (kSigns == ControlPointSigns::kAligned) {
      for (std::size_t i = 1; i < ctrl_.size(); ++i) alignTo(i, i - 1);
    }
    increments_.resize(ctrl_.empty() ? 0 : ctrl_.size() - 1);
    for (std::size_t i = 0; i + 1 < ctrl_.size(); ++i) updateIncrement(i);
  }

  const KnotVector& knots() const { return knots_; }
  int order() const { return knots_.order(); }
  double tMin() const { return knots_.tMin(); }
  double tMax() const { return knots_.tMax(); }
  int numControlPoints() const { return static_cast<int>(ctrl_.size()); }
  const std::vector<Element>& controlPoints() const { return ctrl_; }
  const Element& controlPoint(int i) const { return ctrl_[static_cast<std::size_t>(i)]; }
  /// d_i = log(X_i^-1 X_{i+1}), i = 0 .. n-2.
  const std::vector<Tangent>& increments() const { return increments_; }

  /// Replaces control point i and refreshes increments i-1 and i. With kAligned, point i is
  /// sign-aligned to its predecessor (for i == 0 to its successor), and if that leaves the
  /// successor in the other hemisphere, it and the following ones are re-aligned (negated: their
  /// values and increments are unchanged).
  void setControlPoint(int i, const Element& x) {
    const auto k = static_cast<std::size_t>(i);
    ctrl_[k] = x;
    if constexpr (kSigns == ControlPointSigns::kAligned) {
      if (k > 0) {
        alignTo(k, k - 1);
        std::size_t j = k + 1;
        while (j < ctrl_.size() && alignTo(j, j - 1)) ++j;
      } else if (ctrl_.size() > 1) {
        alignTo(0, 1);
      }
    }
    if (k > 0) updateIncrement(k - 1);
    if (k + 1 < ctrl_.size()) updateIncrement(k);
  }

  /// Value, body velocity and acceleration at t (derivatives in {0, 1, 2}; the unrequested ones
  /// are zero).
  Sample evaluate(double t, int derivatives = 2) const {
    return evaluateSegment(knots_.segment(t), t, derivatives);
  }
  /// Same, and if jac != nullptr the control-point Jacobians (SplineJacobians).
  Sample evaluate(double t, int derivatives, SplineJacobians<Group>* jac) const {
    return evaluateSegment(knots_.segment(t), t, derivatives, jac);
  }
  /// The value at t: world_R_body(t) on SO3, world_T_body(t) on SE3.
  Element value(double t) const {
    const auto [x, velocity, acceleration] = evaluate(t, 0);
    return x;
  }
  Element rotation(double t) const
    requires std::same_as<Group, So3Group<Scalar>>
  {
    return value(t);
  }
  Element pose(double t) const
    requires std::same_as<Group, Se3Group<Scalar>>
  {
    return value(t);
  }

  /// Evaluates the polynomial piece of segment s at t (t need not lie in the segment: used to
  /// compare the two pieces meeting at a knot).
  Sample evaluateSegment(int s, double t, int derivatives = 2) const {
    return detail::dispatchSplineOrder(order(), [&](auto k) {
      constexpr int K = decltype(k)::value;
      return segmentEvaluate<Group, K>(ctrl_[static_cast<std::size_t>(s)], segmentIncrements<K>(s),
                                       knots_.template basis<K>(s, t, derivatives), derivatives);
    });
  }
  /// Same, with control-point Jacobians if jac != nullptr.
  Sample evaluateSegment(int s, double t, int derivatives, SplineJacobians<Group>* jac) const {
    if (jac == nullptr) return evaluateSegment(s, t, derivatives);
    return detail::dispatchSplineOrder(order(), [&](auto k) {
      constexpr int K = decltype(k)::value;
      SegmentJacobians<Group, K> jk;
      const Sample r =
          segmentEvaluate<Group, K>(ctrl_[static_cast<std::size_t>(s)], segmentIncrements<K>(s),
                                    knots_.template basis<K>(s, t, derivatives), derivatives, &jk);
      jac->first_control_point = s;
      jac->count = K;
      const auto& [value, velocity, acceleration] = jk;
      auto& [to_value, to_velocity, to_acceleration] =
          static_cast<SegmentJacobians<Group, kMaxSplineOrder>&>(*jac);
      for (int i = 0; i < K; ++i) {
        to_value[i] = value[i];
        to_velocity[i] = velocity[i];
        to_acceleration[i] = acceleration[i];
      }
      return r;
    });
  }

 private:
  template <int K>
  std::array<Tangent, K - 1> segmentIncrements(int s) const {
    std::array<Tangent, K - 1> d;
    for (int j = 0; j < K - 1; ++j) d[j] = increments_[static_cast<std::size_t>(s + j)];
    return d;
  }
  /// Negates control point i if it lies in the other hemisphere than control point ref; true if it
  /// did.
  bool alignTo(std::size_t i, std::size_t ref) {
    if (Group::oppositeSign(ctrl_[ref], ctrl_[i])) {
      ctrl_[i] = Group::antipode(ctrl_[i]);
      return true;
    }
    return false;
  }
  void updateIncrement(std::size_t i) {
    increments_[i] = Group::log(Group::between(ctrl_[i], ctrl_[i + 1]));
  }

  KnotVector knots_;
  std::vector<Element> ctrl_;
  std::vector<Tangent> increments_;
};

/// The control-point signs of each group's spline: kept as given on SO3, aligned on SE3.
template <typename Group>
inline constexpr ControlPointSigns kSplineSigns = ControlPointSigns::kAsGiven;
template <typename Scalar>
inline constexpr ControlPointSigns kSplineSigns<Se3Group<Scalar>> = ControlPointSigns::kAligned;

/// The spline class of a group (what interpolateSpline returns).
template <typename Group>
using SplineOn = CumulativeSpline<Group, kSplineSigns<Group>>;

/// Cumulative B-spline on SO3 (unit quaternions; control point signs are irrelevant and kept).
template <typename Scalar>
using RotationSpline = SplineOn<So3Group<Scalar>>;

/// Coupled cumulative B-spline on SE3: unit dual quaternions world_T_body (screw motion between
/// control points), control points sign-aligned (the curve's dual quaternion is continuous
/// across knots). Preconditions: unit dual quaternions, consecutive rotations less than pi apart.
template <typename Scalar>
using DualQuaternionSpline = SplineOn<Se3Group<Scalar>>;

}  // namespace dqpose::dq
