// PoseInterpolator: the one dispatcher over every keyframe interpolation method of
// `dqpose interp` (DESIGN.md), used by the command line, the renderer and the fusion baselines.
//
// Keyframes (t_i, R_i, p_i), i = 0 .. N-1, world_T_body, t_i strictly increasing (double
// seconds relative to any origin; fusion/interp/interp.h uses the log's first timestamp). Segment i
// is [t_i, t_{i+1}], h_i = t_{i+1} - t_i, u = (t - t_i) / h_i in [0, 1]. Methods:
//   kNlerp   R = nlerp(R_i, R_{i+1}, u),  p = (1 - u) p_i + u p_{i+1}                 C0 (nlerp.h)
//   kSlerp   R = R_i (R_i^-1 R_{i+1})^u,   p linear                                   C0 (slerp.h)
//   kSclerp  T = T_i (T_i^-1 T_{i+1})^u  (dual-quaternion screw, coupled)            C0 (sclerp.h)
//   kDlb     T = (1 - u) T_i + u T_{i+1}, dual-number normalized (coupled)           C0 (dlb.h)
//   kSquad   R = SQUAD with non-uniform C1 inner points, p = cubic Hermite           C1 (squad.h,
//   cubic_r3.h) kBezier  R = cumulative-Bernstein cubic Bezier through the keys, p = cubic       C1
//   (bezier.h, cubic_r3.h) kBSpline cumulative B-spline of order k (2..8) whose control points are
//   solved so the
//            curve passes through every keyframe (spline/interpolate.h); coupling kSplit:
//            R3 x SO3 (spline/pose_spline.h), kDualQuaternion: one cumulative spline of unit
//            dual quaternions, screw motion between control points (spline/cumulative_spline.h)
//            C^(k-2)
// (The cubic translation of squad/bezier uses the non-uniform Catmull-Rom tangents of
// cubic_r3.h, the same kind of tangents as the rotation.)
//
// Signs: q and -q are the same rotation and input keys may flip sign between rows. The keys
// are sign-aligned ONCE on construction: key 0 is put on its canonical sign (the first nonzero
// of w, x, y, z positive) and every later key on the side of its predecessor (ties q . q_prev = 0
// go to the canonical sign too). The aligned keys are therefore bit-identical whatever signs the
// input had, and so is every output: sign flips in the input never change the output. Output
// rotations are continuous in sign along the curve (on the side of the segment's first key).
//
// Exactness: evaluate(t_i) returns the aligned key R_i and p_i bit for bit, for every method
// (the curves pass through the keys to rounding; the B-spline to its solve tolerance,
// ~1e-14 rad / m, and the exact key is returned at the key times themselves).
// Outside [tMin, tMax] the pose is clamped to the end keys (the caller decides whether that is
// an error; fusion/interp/interp.h does). A single keyframe gives a constant pose.
//
// Segment lookup: O(1) for keyframes spaced near-uniformly (a guess from the mean spacing,
// then a galloping search from it), O(log N) worst case; a Cursor makes monotone query streams
// O(1) for any spacing.
//
// Derivatives (derivatives = 1): body angular velocity [rad/s] (q' = 1/2 q (0, omega_body)) and
// world linear velocity dp/dt [m/s], analytic for every method, each from its own file (slerp:
// constant per segment; sclerp: R(t) v / h from the constant body twist [v; omega] per unit u;
// nlerp / dlb: the derivative of the normalization, nlerpAligned / dlbVelocities; squad / bezier
// / bspline: their curves' own derivatives).
//
// The interpolator holds the keyframes and one method state, a std::variant over the types
// below (one per method and coupling): what the method precomputes, and its evaluation on one
// keyframe segment. The method names of the command line live in tools/cli_options.cpp.
//
// Every curve is templated on Scalar (float, double, ceres::Jet); times and the segment
// parameter are double, as in basalt's splines.
#pragma once

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "dq/bezier.h"
#include "dq/cubic_r3.h"
#include "dq/dlb.h"
#include "dq/dual_quaternion.h"
#include "dq/hemisphere.h"
#include "dq/nlerp.h"
#include "dq/pose_coupling.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"
#include "dq/sclerp.h"
#include "dq/slerp.h"
#include "dq/spline/cumulative_spline.h"
#include "dq/spline/interpolate.h"
#include "dq/spline/pose_spline.h"
#include "dq/squad.h"

namespace dqpose::dq {

/// The interpolation methods of `dqpose interp --method` (see the file comment).
enum class InterpolationMethod { kNlerp, kSlerp, kSclerp, kDlb, kSquad, kBezier, kBSpline };

/// Every method, in the order of the enum (for tests and tables).
inline constexpr std::array<InterpolationMethod, 7> kInterpolationMethods = {
    InterpolationMethod::kNlerp,  InterpolationMethod::kSlerp, InterpolationMethod::kSclerp,
    InterpolationMethod::kDlb,    InterpolationMethod::kSquad, InterpolationMethod::kBezier,
    InterpolationMethod::kBSpline};

/// Continuity class of the curves a method makes: C^k in time (0 for the per-segment
/// methods, 1 for squad and bezier, order - 2 for the B-spline).
constexpr int interpolationContinuity(InterpolationMethod method, int order = 4) {
  switch (method) {
    case InterpolationMethod::kSquad:
    case InterpolationMethod::kBezier:
      return 1;
    case InterpolationMethod::kBSpline:
      return order - 2;
    default:
      return 0;
  }
}

struct PoseInterpolatorOptions {
  InterpolationMethod method = InterpolationMethod::kSlerp;
  int order = 4;                                 ///< kBSpline only: spline order k in [2, 8]
  PoseCoupling coupling = PoseCoupling::kSplit;  ///< kBSpline only
  InterpolationOptions solve;                    ///< kBSpline only: the control-point solve
};

/// One interpolated pose world_T_body(t); the velocities are zero unless requested.
template <typename Scalar>
struct InterpolatedPose {
  Quaternion<Scalar> rotation;       ///< world_R_body, unit
  Vector3<Scalar> position;          ///< world_p_body [m]
  Vector3<Scalar> angular_velocity;  ///< body frame [rad/s]
  Vector3<Scalar> velocity;          ///< world frame dp/dt [m/s]
};

/// The keyframes as every method state sees them: times, sign-aligned rotations, positions.
template <typename Scalar>
struct PoseKeyframes {
  std::span<const double> times;
  std::span<const Quaternion<Scalar>> rotations;
  std::span<const Vector3<Scalar>> positions;

  DualQuaternion<Scalar> pose(std::size_t i) const {
    return DualQuaternion<Scalar>::fromRotationTranslation(rotations[i], positions[i]);
  }
};

/// Where one evaluation is: keyframe segment s = [t_s, t_{s+1}], t (clamped into the span),
/// u = (t - t_s) / h, h = t_{s+1} - t_s, and whether velocities are wanted.
struct PoseQuery {
  std::size_t segment = 0;
  double t = 0.0;
  double u = 0.0;
  double h = 1.0;
  bool velocities = false;
};

namespace detail {

/// True when q is on its canonical sign: the first nonzero of (w, x, y, z) is positive.
template <typename Scalar>
bool onCanonicalSign(const Quaternion<Scalar>& q) {
  for (const Scalar& c : {q.w(), q.x(), q.y(), q.z()}) {
    if (c > Scalar(0)) return true;
    if (c < Scalar(0)) return false;
  }
  return true;
}

/// The keys with the sign convention of the file comment (independent of the input signs).
template <typename Scalar>
std::vector<Quaternion<Scalar>> alignKeys(std::span<const Quaternion<Scalar>> keys) {
  std::vector<Quaternion<Scalar>> out(keys.begin(), keys.end());
  for (std::size_t i = 0; i < out.size(); ++i) {
    bool flip;
    if (i == 0) {
      flip = !onCanonicalSign(out[0]);
    } else {
      const Scalar dot = out[i].coeffs().dot(out[i - 1].coeffs());
      flip = dot < Scalar(0) || (!(dot > Scalar(0)) && !onCanonicalSign(out[i]));
    }
    if (flip) out[i] = negated(out[i]);
  }
  return out;
}

/// p = (1 - u) p_s + u p_{s+1} and dp/dt = (p_{s+1} - p_s) / h (nlerp, slerp).
template <typename Scalar>
inline void linearPosition(const PoseKeyframes<Scalar>& k, const PoseQuery& x,
                           InterpolatedPose<Scalar>& out) {
  const std::size_t s = x.segment;
  out.position = Scalar(1 - x.u) * k.positions[s] + Scalar(x.u) * k.positions[s + 1];
  if (x.velocities) out.velocity = (k.positions[s + 1] - k.positions[s]) / Scalar(x.h);
}

/// The rotation of a spline sample, on the side of key `key` (continuous in sign along the
/// curve) and renormalized: a product of k - 1 exponentials drifts off unit norm by a few ulp.
template <typename Scalar>
Quaternion<Scalar> splineRotation(const Quaternion<Scalar>& rotation,
                                  const Quaternion<Scalar>& key) {
  using std::sqrt;
  const Vector4<Scalar> c = alignedTo(rotation, key).coeffs();
  return quatFromCoeffs(Vector4<Scalar>(c / sqrt(c.squaredNorm())));
}

/// The spline segment containing t (t inside the spline's range): the hint or its successor
/// (query streams), else near the keyframe segment (interpolation knots put the breakpoints
/// at the keyframes, or midway between them for odd orders), else a binary search.
inline int splineSegment(const KnotVector& kv, double t, int hint, std::size_t key_segment) {
  const int last = kv.numSegments() - 1;
  auto contains = [&](int s) {
    return s >= 0 && s <= last && kv.segmentStart(s) <= t && (t < kv.segmentEnd(s) || s == last);
  };
  const int g = static_cast<int>(key_segment);
  for (int s : {hint, hint + 1, g, g + 1, g - 1}) {
    if (contains(s)) return s;
  }
  return kv.segment(t);
}

}  // namespace detail

/// The method states of PoseInterpolator (file comment). Each evaluates the rotation and
/// position (and with x.velocities the velocities) of keyframe segment x.segment; `out` arrives
/// with zero velocities. The B-spline states also keep the spline segment of the last query.
template <typename Scalar>
struct NlerpMethod {
  void evaluate(const PoseKeyframes<Scalar>& k, const PoseQuery& x, int&,
                InterpolatedPose<Scalar>& out) const {
    const std::size_t s = x.segment;
    out.rotation = nlerpAligned(k.rotations[s], k.rotations[s + 1], x.u, Scalar(x.h),
                                x.velocities ? &out.angular_velocity : nullptr);
    detail::linearPosition(k, x, out);
  }
};

template <typename Scalar>
struct SlerpMethod {
  void evaluate(const PoseKeyframes<Scalar>& k, const PoseQuery& x, int&,
                InterpolatedPose<Scalar>& out) const {
    const std::size_t s = x.segment;
    if (x.velocities) {
      const RotationState<Scalar> st =
          slerpState(k.rotations[s], k.rotations[s + 1], Scalar(x.u), Scalar(x.h));
      out.rotation = st.q;
      out.angular_velocity = st.omega_body;
    } else {
      out.rotation = slerp(k.rotations[s], k.rotations[s + 1], Scalar(x.u));
    }
    detail::linearPosition(k, x, out);
  }
};

template <typename Scalar>
struct SclerpMethod {
  std::vector<ScrewInterpolator<Scalar>> screws;  // one per segment

  explicit SclerpMethod(const PoseKeyframes<Scalar>& k) {
    screws.reserve(k.times.size() - 1);
    for (std::size_t i = 0; i + 1 < k.times.size(); ++i)
      screws.emplace_back(k.pose(i), k.pose(i + 1));
  }
  void evaluate(const PoseKeyframes<Scalar>&, const PoseQuery& x, int&,
                InterpolatedPose<Scalar>& out) const {
    const ScrewInterpolator<Scalar>& screw = screws[x.segment];
    const DualQuaternion<Scalar> q = screw(Scalar(x.u));
    out.rotation = q.rotation();
    out.position = q.translation();
    if (x.velocities) {
      const Vector6<Scalar>& xi = screw.bodyTwist();
      const Scalar h(x.h);
      out.angular_velocity = Vector3<Scalar>(xi.template tail<3>()) / h;
      out.velocity = (q.rotation() * Vector3<Scalar>(xi.template head<3>())) / h;
    }
  }
};

template <typename Scalar>
struct DlbMethod {
  std::vector<DualQuaternion<Scalar>> poses;  // the keys as dual quaternions

  explicit DlbMethod(const PoseKeyframes<Scalar>& k) {
    poses.reserve(k.times.size());
    for (std::size_t i = 0; i < k.times.size(); ++i) poses.push_back(k.pose(i));
  }
  void evaluate(const PoseKeyframes<Scalar>&, const PoseQuery& x, int&,
                InterpolatedPose<Scalar>& out) const {
    const std::size_t s = x.segment;
    const DualQuaternion<Scalar> q = dlb(poses[s], poses[s + 1], Scalar(x.u));
    out.rotation = q.rotation();
    out.position = q.translation();
    if (x.velocities)
      dlbVelocities(poses[s], poses[s + 1], Scalar(x.u), Scalar(x.h), &out.angular_velocity,
                    &out.velocity);
  }
};

/// SQUAD or the cubic Bezier rotation curve (RotationCurve: SquadCurve,
/// CubicBezierQuaternionCurve), each with the C1 cubic translation of cubic_r3.h.
template <typename Scalar, template <typename> class RotationCurve>
struct CubicMethod {
  RotationCurve<Scalar> rotation;
  CubicR3Curve<Scalar> position;

  explicit CubicMethod(const PoseKeyframes<Scalar>& k)
      : rotation(k.rotations, k.times), position(k.positions, k.times) {}
  void evaluate(const PoseKeyframes<Scalar>&, const PoseQuery& x, int&,
                InterpolatedPose<Scalar>& out) const {
    if (x.velocities) {
      const RotationState<Scalar> st = rotation.state(x.segment, Scalar(x.u));
      out.rotation = st.q;
      out.angular_velocity = st.omega_body;
      const R3State<Scalar> p = position.state(x.segment, Scalar(x.u));
      out.position = p.position;
      out.velocity = p.velocity;
    } else {
      out.rotation = rotation.evaluate(x.segment, Scalar(x.u));
      out.position = position.evaluate(x.segment, Scalar(x.u));
    }
  }
};

template <typename Scalar>
using SquadMethod = CubicMethod<Scalar, SquadCurve>;
template <typename Scalar>
using BezierMethod = CubicMethod<Scalar, CubicBezierQuaternionCurve>;

namespace detail {

/// The pose and velocities of spline segment s at t (derivatives 0 or 1): the split R3 x SO3
/// spline's rotation and position samples, or the dual-quaternion spline's pose (normalized)
/// with its body angular velocity and world linear velocity.
template <typename Scalar>
InterpolatedPose<Scalar> splinePose(const PoseSpline<Scalar>& spline, int s, double t,
                                    int derivatives) {
  const So3Sample<Scalar> r = spline.rotationSpline().evaluateSegment(s, t, derivatives);
  const R3Sample<Scalar> p = spline.positionSpline().evaluateSegment(s, t, derivatives);
  return {r.rotation, p.position, r.angular_velocity, p.velocity};
}
template <typename Scalar>
InterpolatedPose<Scalar> splinePose(const DualQuaternionSpline<Scalar>& spline, int s, double t,
                                    int derivatives) {
  const Se3Sample<Scalar> e = spline.evaluateSegment(s, t, derivatives);
  const DualQuaternion<Scalar> pose = e.pose.normalized();
  return {pose.rotation(), pose.translation(), e.twist.template tail<3>(),
          pose.transformVector(Vector3<Scalar>(e.twist.template head<3>()))};
}

}  // namespace detail

/// kBSpline: the interpolating spline (Spline: PoseSpline for kSplit, DualQuaternionSpline for
/// kDualQuaternion), its rotation on the side of the segment's first key and renormalized.
template <typename Scalar, typename Spline>
struct BSplineMethod {
  Spline spline;

  void evaluate(const PoseKeyframes<Scalar>& k, const PoseQuery& x, int& spline_segment,
                InterpolatedPose<Scalar>& out) const {
    spline_segment = detail::splineSegment(spline.knots(), x.t, spline_segment, x.segment);
    out = detail::splinePose(spline, spline_segment, x.t, x.velocities ? 1 : 0);
    out.rotation = detail::splineRotation(out.rotation, k.rotations[x.segment]);
  }
};

template <typename Scalar>
using SplitBSplineMethod = BSplineMethod<Scalar, PoseSpline<Scalar>>;
template <typename Scalar>
using DqBSplineMethod = BSplineMethod<Scalar, DualQuaternionSpline<Scalar>>;

/// Interpolates world_T_body keyframes with one of the methods of the file comment.
/// Invariants: size() >= 1, keyTime() strictly increasing, keyRotation() sign-aligned.
template <typename Scalar>
class PoseInterpolator {
 public:
  /// Where the last query was; pass the same Cursor to successive evaluate() calls so that
  /// monotone query streams find their segment in O(1). Any Cursor works with any query.
  struct Cursor {
    std::size_t segment = 0;
    int spline_segment = 0;
  };

  /// The method states (file comment); std::monostate for a single keyframe (a constant pose).
  using MethodState =
      std::variant<std::monostate, NlerpMethod<Scalar>, SlerpMethod<Scalar>, SclerpMethod<Scalar>,
                   DlbMethod<Scalar>, SquadMethod<Scalar>, BezierMethod<Scalar>,
                   SplitBSplineMethod<Scalar>, DqBSplineMethod<Scalar>>;

  /// Builds the curve (for kBSpline: solves the control points, O(N k^2)).
  /// Preconditions (std::invalid_argument otherwise): equal sizes >= 1, finite strictly
  /// increasing times, unit quaternions (| |q|^2 - 1 | <= 1000 eps), finite positions, order in
  /// [2, 8] for kBSpline.
  /// kBSpline does not throw when its control-point solve stalls: see solveReport().
  PoseInterpolator(std::span<const double> times, std::span<const Quaternion<Scalar>> rotations,
                   std::span<const Vector3<Scalar>> positions,
                   const PoseInterpolatorOptions& options = {})
      : options_(options),
        times_(times.begin(), times.end()),
        positions_(positions.begin(), positions.end()) {
    if (times.size() != rotations.size() || times.size() != positions.size())
      throw std::invalid_argument(
          "PoseInterpolator: times, rotations and positions differ in size");
    if (times.empty()) throw std::invalid_argument("PoseInterpolator: no keyframes");
    for (std::size_t i = 0; i < times.size(); ++i) {
      if (!std::isfinite(times[i]))
        throw std::invalid_argument("PoseInterpolator: non-finite keyframe time");
      if (i > 0 && !(times[i] > times[i - 1]))
        throw std::invalid_argument(
            "PoseInterpolator: keyframe times must increase strictly (index " + std::to_string(i) +
            ")");
    }
    using std::abs;
    const RealOf<Scalar> unit_tolerance = RealOf<Scalar>(1000) * epsilon<Scalar>();
    for (std::size_t i = 0; i < times.size(); ++i) {
      const RealOf<Scalar> n2 = realValue(rotations[i].coeffs().squaredNorm());
      if (!(abs(n2 - RealOf<Scalar>(1)) <= unit_tolerance))
        throw std::invalid_argument("PoseInterpolator: keyframe rotation " + std::to_string(i) +
                                    " is not unit");
      if (!(realValue(positions[i].squaredNorm()) <
            std::numeric_limits<RealOf<Scalar>>::infinity()))
        throw std::invalid_argument("PoseInterpolator: keyframe position " + std::to_string(i) +
                                    " is not finite");
    }
    if (options.method == InterpolationMethod::kBSpline &&
        (options.order < kMinSplineOrder || options.order > kMaxSplineOrder))
      throw std::invalid_argument("PoseInterpolator: B-spline order must be in [2, 8]");
    keys_ = detail::alignKeys(rotations);
    const std::size_t n = times_.size();
    if (n >= 2) inv_mean_step_ = static_cast<double>(n - 1) / (times_.back() - times_.front());
    if (n < 2) return;  // constant pose: nothing to build
    method_ = makeMethod(keyframes());
  }

  const PoseInterpolatorOptions& options() const { return options_; }
  InterpolationMethod method() const { return options_.method; }
  std::size_t size() const { return times_.size(); }
  double tMin() const { return times_.front(); }
  double tMax() const { return times_.back(); }
  double keyTime(std::size_t i) const { return times_[i]; }
  /// Key i after sign alignment (the value returned at keyTime(i)).
  const Quaternion<Scalar>& keyRotation(std::size_t i) const { return keys_[i]; }
  const Vector3<Scalar>& keyPosition(std::size_t i) const { return positions_[i]; }
  /// The method state (std::monostate for a single keyframe).
  const MethodState& methodState() const { return method_; }
  /// The B-spline control-point solve (iterations, convergence, max keyframe residuals);
  /// default-constructed for the other methods.
  const InterpolationReport& solveReport() const { return report_; }
  /// The split B-spline (kBSpline, kSplit, size() >= 2), else nullptr.
  const PoseSpline<Scalar>* bspline() const {
    const auto* m = std::get_if<SplitBSplineMethod<Scalar>>(&method_);
    return m != nullptr ? &m->spline : nullptr;
  }
  /// The dual-quaternion B-spline (kBSpline, kDualQuaternion, size() >= 2), else nullptr.
  const DualQuaternionSpline<Scalar>* dqBspline() const {
    const auto* m = std::get_if<DqBSplineMethod<Scalar>>(&method_);
    return m != nullptr ? &m->spline : nullptr;
  }
  /// The knots of either B-spline (kBSpline, size() >= 2), else nullptr.
  const KnotVector* splineKnots() const {
    if (const PoseSpline<Scalar>* s = bspline()) return &s->knots();
    if (const DualQuaternionSpline<Scalar>* s = dqBspline()) return &s->knots();
    return nullptr;
  }

  /// The segment i in [0, N-2] with t_i <= t < t_{i+1} (t >= t_{N-1}: N-2; t < t_0: 0);
  /// 0 for a single keyframe. Starts at `hint` (O(1) when t is in that segment or the next),
  /// then guesses from the mean spacing and gallops from there.
  std::size_t segment(double t, std::size_t hint = 0) const {
    const std::size_t n = times_.size();
    if (n < 3) return 0;
    const std::size_t last = n - 2;
    const double* tk = times_.data();
    if (hint <= last && tk[hint] <= t) {
      if (t < tk[hint + 1] || hint == last) return hint;
      if (t < tk[hint + 2] || hint + 1 == last) return hint + 1;
    }
    if (!(t > tk[0])) return 0;
    if (t >= tk[last]) return last;
    // Guess, then gallop to a bracket [lo, hi) with tk[lo] <= t < tk[hi], then binary search.
    const double g = (t - tk[0]) * inv_mean_step_;
    std::size_t s = g < static_cast<double>(last) ? static_cast<std::size_t>(g) : last;
    std::size_t lo, hi;
    if (tk[s] <= t) {
      if (t < tk[s + 1]) return s;
      lo = s + 1;
      std::size_t step = 1;
      hi = lo + step;
      while (hi <= last && tk[hi] <= t) {
        lo = hi;
        step *= 2;
        hi = lo + step;
      }
      hi = std::min(hi, last);  // tk[last] > t here
    } else {
      hi = s;
      std::size_t step = 1;
      while (true) {
        lo = hi >= step ? hi - step : 0;
        if (tk[lo] <= t) break;
        hi = lo;
        step *= 2;
      }
    }
    // tk[lo] <= t < tk[hi]: the last index in [lo, hi) with tk[i] <= t.
    return static_cast<std::size_t>(std::upper_bound(tk + lo, tk + hi, t) - tk) - 1;
  }

  /// world_T_body(t) (velocities with derivatives = 1); stateless, thread-safe.
  InterpolatedPose<Scalar> evaluate(double t, int derivatives = 0) const {
    Cursor cursor;
    return evaluate(t, derivatives, cursor);
  }

  /// Same, finding the segment from `cursor` and updating it (see Cursor).
  InterpolatedPose<Scalar> evaluate(double t, int derivatives, Cursor& cursor) const {
    InterpolatedPose<Scalar> out;
    std::visit([&](const auto& m) { out = evaluateWith(m, t, derivatives, cursor); }, method_);
    return out;
  }

  /// Evaluates at every time of `t` in the order given (out.size() == t.size()), with one
  /// Cursor carried along (O(1) per query for increasing times). One dispatch on the method
  /// for the whole span, the loop inside it.
  void evaluate(std::span<const double> t, std::span<InterpolatedPose<Scalar>> out,
                int derivatives = 0) const {
    assert(out.size() == t.size());
    std::visit(
        [&](const auto& m) {
          Cursor cursor;
          for (std::size_t i = 0; i < t.size(); ++i)
            out[i] = evaluateWith(m, t[i], derivatives, cursor);
        },
        method_);
  }

 private:
  /// evaluate(t, derivatives, cursor) with the method state m (method_'s alternative).
  template <typename Method>
  InterpolatedPose<Scalar> evaluateWith(const Method& m, double t, int derivatives,
                                        Cursor& cursor) const {
    assert(!std::isnan(t));
    assert(derivatives == 0 || derivatives == 1);
    InterpolatedPose<Scalar> out;
    out.angular_velocity.setZero();
    out.velocity.setZero();
    if constexpr (std::is_same_v<Method, std::monostate>) {  // a single keyframe
      out.rotation = keys_[0];
      out.position = positions_[0];
      return out;
    } else {
      PoseQuery x;
      x.t = std::clamp(t, times_.front(), times_.back());
      x.segment = segment(x.t, cursor.segment);
      cursor.segment = x.segment;
      const double t0 = times_[x.segment], t1 = times_[x.segment + 1];
      x.h = t1 - t0;
      x.u = (x.t - t0) / x.h;
      x.velocities = derivatives > 0;
      m.evaluate(keyframes(), x, cursor.spline_segment, out);
      // The keys themselves, bit for bit (velocities stay those of the curve).
      if (x.t == t0) {
        out.rotation = keys_[x.segment];
        out.position = positions_[x.segment];
      } else if (x.t == t1) {
        out.rotation = keys_[x.segment + 1];
        out.position = positions_[x.segment + 1];
      }
      return out;
    }
  }

  PoseKeyframes<Scalar> keyframes() const { return {times_, keys_, positions_}; }

  MethodState makeMethod(const PoseKeyframes<Scalar>& k) {
    switch (options_.method) {
      case InterpolationMethod::kNlerp:
        return NlerpMethod<Scalar>{};
      case InterpolationMethod::kSlerp:
        return SlerpMethod<Scalar>{};
      case InterpolationMethod::kSclerp:
        return SclerpMethod<Scalar>(k);
      case InterpolationMethod::kDlb:
        return DlbMethod<Scalar>(k);
      case InterpolationMethod::kSquad:
        return SquadMethod<Scalar>(k);
      case InterpolationMethod::kBezier:
        return BezierMethod<Scalar>(k);
      case InterpolationMethod::kBSpline:
        break;
    }
    if (options_.coupling == PoseCoupling::kDualQuaternion) {
      std::vector<DualQuaternion<Scalar>> poses;
      poses.reserve(k.times.size());
      for (std::size_t i = 0; i < k.times.size(); ++i) poses.push_back(k.pose(i));
      return DqBSplineMethod<Scalar>{interpolateSpline<Se3Group<Scalar>>(
          options_.order, k.times, std::span<const DualQuaternion<Scalar>>(poses), options_.solve,
          &report_)};
    }
    return SplitBSplineMethod<Scalar>{interpolatePoses<Scalar>(
        options_.order, k.times, k.rotations, k.positions, options_.solve, &report_)};
  }

  PoseInterpolatorOptions options_;
  std::vector<double> times_;
  std::vector<Quaternion<Scalar>> keys_;
  std::vector<Vector3<Scalar>> positions_;
  double inv_mean_step_ = 0.0;
  MethodState method_;
  InterpolationReport report_;
};

}  // namespace dqpose::dq
