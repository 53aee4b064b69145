// PoseInterpolator: the one dispatcher over every keyframe interpolation method of
// `dqpose interp` (DESIGN.md), used by the command line, the renderer and the fusion baselines.
//
// Keyframes (t_i, R_i, p_i), i = 0 .. N-1, world_T_body, t_i strictly increasing (double
// seconds relative to any origin; fusion/interp.h uses the log's first timestamp). Segment i
// is [t_i, t_{i+1}], h_i = t_{i+1} - t_i, u = (t - t_i) / h_i in [0, 1]. Methods:
//   kNlerp   R = nlerp(R_i, R_{i+1}, u),  p = (1 - u) p_i + u p_{i+1}                 C0 (nlerp.h)
//   kSlerp   R = R_i (R_i^-1 R_{i+1})^u,   p linear                                   C0 (slerp.h)
//   kSclerp  T = T_i (T_i^-1 T_{i+1})^u  (dual-quaternion screw, coupled)            C0 (sclerp.h)
//   kDlb     T = (1 - u) T_i + u T_{i+1}, dual-number normalized (coupled)           C0 (dlb.h)
//   kSquad   R = SQUAD with non-uniform C1 inner points, p = cubic Hermite           C1 (squad.h, cubic_r3.h)
//   kBezier  R = cumulative-Bernstein cubic Bezier through the keys, p = cubic       C1 (bezier.h, cubic_r3.h)
//   kBSpline cumulative B-spline of order k (2..8) whose control points are solved so the
//            curve passes through every keyframe; coupling kSplit: R3 x SO3
//            (bspline_interpolate.h), kDualQuaternion: one cumulative spline of unit dual
//            quaternions, screw motion between control points (se3_spline.h)              C^(k-2)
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
// an error; fusion/interp.h does). A single keyframe gives a constant pose.
//
// Segment lookup: O(1) for keyframes spaced near-uniformly (a guess from the mean spacing,
// then a galloping search from it), O(log N) worst case; a Cursor makes monotone query streams
// O(1) for any spacing.
//
// Derivatives (derivatives = 1): body angular velocity [rad/s] (q' = 1/2 q (0, omega_body)) and
// world linear velocity dp/dt [m/s], analytic for every method (slerp: constant per segment;
// sclerp: R(t) v / h from the constant body twist [v; omega] per unit u; nlerp / dlb: the
// derivative of the normalization; squad / bezier / bspline: their curves' own derivatives).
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
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dq/bezier.h"
#include "dq/spline/cumulative_spline.h"
#include "dq/spline/pose_spline.h"
#include "dq/spline/interpolate.h"
#include "dq/cubic_r3.h"
#include "dq/dlb.h"
#include "dq/dual_quaternion.h"
#include "dq/nlerp.h"
#include "dq/quaternion.h"
#include "dq/scalar.h"
#include "dq/sclerp.h"
#include "dq/slerp.h"
#include "dq/squad.h"

namespace dq {

/// The interpolation methods of `dqpose interp --method` (see the file comment).
enum class InterpolationMethod { kNlerp, kSlerp, kSclerp, kDlb, kSquad, kBezier, kBSpline };

/// How the B-spline couples rotation and translation: R3 x SO3, or one spline of unit dual
/// quaternions (screw-coupled).
enum class PoseCoupling { kSplit, kDualQuaternion };

/// Every method, in the order of the enum (for tests and tables).
inline constexpr std::array<InterpolationMethod, 7> kInterpolationMethods = {
    InterpolationMethod::kNlerp, InterpolationMethod::kSlerp,  InterpolationMethod::kSclerp,
    InterpolationMethod::kDlb,   InterpolationMethod::kSquad,  InterpolationMethod::kBezier,
    InterpolationMethod::kBSpline};

/// The command-line name of a method: "nlerp", "slerp", "sclerp", "dlb", "squad", "bezier", "bspline".
constexpr const char* interpolationMethodName(InterpolationMethod method) {
  switch (method) {
    case InterpolationMethod::kNlerp: return "nlerp";
    case InterpolationMethod::kSlerp: return "slerp";
    case InterpolationMethod::kSclerp: return "sclerp";
    case InterpolationMethod::kDlb: return "dlb";
    case InterpolationMethod::kSquad: return "squad";
    case InterpolationMethod::kBezier: return "bezier";
    case InterpolationMethod::kBSpline: return "bspline";
  }
  return "?";
}

/// The method named `name` (interpolationMethodName), nullopt for anything else.
inline std::optional<InterpolationMethod> parseInterpolationMethod(std::string_view name) {
  for (InterpolationMethod m : kInterpolationMethods) {
    if (name == interpolationMethodName(m)) return m;
  }
  return std::nullopt;
}

/// "split" or "dq".
constexpr const char* poseCouplingName(PoseCoupling coupling) {
  return coupling == PoseCoupling::kSplit ? "split" : "dq";
}

/// "split" -> kSplit, "dq" -> kDualQuaternion, nullopt otherwise.
inline std::optional<PoseCoupling> parsePoseCoupling(std::string_view name) {
  if (name == "split") return PoseCoupling::kSplit;
  if (name == "dq") return PoseCoupling::kDualQuaternion;
  return std::nullopt;
}

/// Continuity class of the curves a method makes: C^k in time (0 for the per-segment
/// methods, 1 for squad and bezier, order - 2 for the B-spline).
constexpr int interpolationContinuity(InterpolationMethod method, int order = 4) {
  switch (method) {
    case InterpolationMethod::kSquad:
    case InterpolationMethod::kBezier: return 1;
    case InterpolationMethod::kBSpline: return order - 2;
    default: return 0;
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

namespace pose_interpolator_detail {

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

/// 2 vec(a^* b) for quaternions given as 4-vectors [x y z w] (any norm).
template <typename Scalar>
Vector3<Scalar> twiceVecConjProduct(const Vector4<Scalar>& a, const Vector4<Scalar>& b) {
  const Vector3<Scalar> av = a.template head<3>(), bv = b.template head<3>();
  return Scalar(2) * (a[3] * bv - b[3] * av - av.cross(bv));
}

/// 2 vec(a b^*) for 4-vectors [x y z w].
template <typename Scalar>
Vector3<Scalar> twiceVecProductConj(const Vector4<Scalar>& a, const Vector4<Scalar>& b) {
  const Vector3<Scalar> av = a.template head<3>(), bv = b.template head<3>();
  return Scalar(2) * (b[3] * av - a[3] * bv - av.cross(bv));
}

}  // namespace pose_interpolator_detail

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

  /// Builds the curve (for kBSpline: solves the control points, O(N k^2)).
  /// Preconditions (std::invalid_argument otherwise): equal sizes >= 1, finite strictly
  /// increasing times, unit quaternions (| |q|^2 - 1 | <= 1000 eps), finite positions, order in
  /// [2, 8] for kBSpline.
  /// kBSpline does not throw when its control-point solve stalls: see solveReport().
  PoseInterpolator(std::span<const double> times, std::span<const Quaternion<Scalar>> rotations,
                   std::span<const Vector3<Scalar>> positions, const PoseInterpolatorOptions& options = {})
      : options_(options), times_(times.begin(), times.end()), positions_(positions.begin(), positions.end()) {
    if (times.size() != rotations.size() || times.size() != positions.size())
      throw std::invalid_argument("PoseInterpolator: times, rotations and positions differ in size");
    if (times.empty()) throw std::invalid_argument("PoseInterpolator: no keyframes");
    for (std::size_t i = 0; i < times.size(); ++i) {
      if (!std::isfinite(times[i])) throw std::invalid_argument("PoseInterpolator: non-finite keyframe time");
      if (i > 0 && !(times[i] > times[i - 1]))
        throw std::invalid_argument("PoseInterpolator: keyframe times must increase strictly (index " +
                                    std::to_string(i) + ")");
    }
    using std::abs;
    const RealOf<Scalar> unit_tolerance = RealOf<Scalar>(1000) * epsilon<Scalar>();
    for (std::size_t i = 0; i < times.size(); ++i) {
      const RealOf<Scalar> n2 = realValue(rotations[i].coeffs().squaredNorm());
      if (!(abs(n2 - RealOf<Scalar>(1)) <= unit_tolerance))
        throw std::invalid_argument("PoseInterpolator: keyframe rotation " + std::to_string(i) + " is not unit");
      if (!(realValue(positions[i].squaredNorm()) < std::numeric_limits<RealOf<Scalar>>::infinity()))
        throw std::invalid_argument("PoseInterpolator: keyframe position " + std::to_string(i) + " is not finite");
    }
    if (options.method == InterpolationMethod::kBSpline &&
        (options.order < kMinSplineOrder || options.order > kMaxSplineOrder))
      throw std::invalid_argument("PoseInterpolator: B-spline order must be in [2, 8]");
    keys_ = pose_interpolator_detail::alignKeys(rotations);
    const std::size_t n = times_.size();
    if (n >= 2) inv_mean_step_ = static_cast<double>(n - 1) / (times_.back() - times_.front());
    if (n < 2) return;  // constant pose: nothing to build
    const std::span<const Quaternion<Scalar>> keys(keys_);
    const std::span<const Vector3<Scalar>> points(positions_);
    switch (options_.method) {
      case InterpolationMethod::kNlerp:
      case InterpolationMethod::kSlerp: break;
      case InterpolationMethod::kSclerp:
        screws_.reserve(n - 1);
        for (std::size_t i = 0; i + 1 < n; ++i) screws_.emplace_back(keyPose(i), keyPose(i + 1));
        break;
      case InterpolationMethod::kDlb:
        poses_.reserve(n);
        for (std::size_t i = 0; i < n; ++i) poses_.push_back(keyPose(i));
        break;
      case InterpolationMethod::kSquad:
        squad_.emplace(keys, times);
        cubic_.emplace(points, times);
        break;
      case InterpolationMethod::kBezier:
        bezier_.emplace(keys, times);
        cubic_.emplace(points, times);
        break;
      case InterpolationMethod::kBSpline:
        if (options_.coupling == PoseCoupling::kDualQuaternion) {
          std::vector<DualQuaternion<Scalar>> poses;
          poses.reserve(n);
          for (std::size_t i = 0; i < n; ++i) poses.push_back(keyPose(i));
          dq_spline_.emplace(interpolateDualQuaternions<Scalar>(options_.order, times,
                                                                std::span<const DualQuaternion<Scalar>>(poses),
                                                                options_.solve, &report_));
        } else {
          spline_.emplace(interpolatePoses<Scalar>(options_.order, times, keys, points, options_.solve, &report_));
        }
        break;
    }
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
  /// The B-spline control-point solve (iterations, convergence, max keyframe residuals);
  /// default-constructed for the other methods.
  const InterpolationReport& solveReport() const { return report_; }
  /// The split B-spline (kBSpline, kSplit, size() >= 2), else nullptr.
  const PoseSpline<Scalar>* bspline() const { return spline_ ? &*spline_ : nullptr; }
  /// The dual-quaternion B-spline (kBSpline, kDualQuaternion, size() >= 2), else nullptr.
  const DualQuaternionSpline<Scalar>* dqBspline() const { return dq_spline_ ? &*dq_spline_ : nullptr; }
  /// The knots of either B-spline (kBSpline, size() >= 2), else nullptr.
  const KnotVector* splineKnots() const {
    if (spline_) return &spline_->knots();
    if (dq_spline_) return &dq_spline_->knots();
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
    assert(!std::isnan(t));
    assert(derivatives == 0 || derivatives == 1);
    const bool vel = derivatives > 0;
    InterpolatedPose<Scalar> out;
    out.angular_velocity.setZero();
    out.velocity.setZero();
    const std::size_t n = times_.size();
    if (n == 1) {
      out.rotation = keys_[0];
      out.position = positions_[0];
      return out;
    }
    t = std::clamp(t, times_.front(), times_.back());
    const std::size_t s = segment(t, cursor.segment);
    cursor.segment = s;
    const double t0 = times_[s], t1 = times_[s + 1];
    const double h = t1 - t0;
    const double u = (t - t0) / h;
    const Scalar us(u), hs(h);
    switch (options_.method) {
      case InterpolationMethod::kNlerp: {
        const Vector4<Scalar> a = keys_[s].coeffs(), b = keys_[s + 1].coeffs();
        const Vector4<Scalar> c = Scalar(1 - u) * a + us * b;
        using std::sqrt;
        const Scalar inv_norm = Scalar(1) / sqrt(c.squaredNorm());
        const Vector4<Scalar> r = c * inv_norm;
        out.rotation = quatFromCoeffs(r);
        out.position = Scalar(1 - u) * positions_[s] + us * positions_[s + 1];
        if (vel) {
          // r' = (c' - r (r . c')) / |c|, omega_body = 2 vec(r^* r') / h.
          const Vector4<Scalar> dc = b - a;
          const Vector4<Scalar> dr = (dc - r * r.dot(dc)) * inv_norm;
          out.angular_velocity = pose_interpolator_detail::twiceVecConjProduct(r, dr) / hs;
          out.velocity = (positions_[s + 1] - positions_[s]) / hs;
        }
        break;
      }
      case InterpolationMethod::kSlerp: {
        if (vel) {
          const RotationState<Scalar> st = slerpState(keys_[s], keys_[s + 1], us, hs);
          out.rotation = st.q;
          out.angular_velocity = st.omega_body;
          out.velocity = (positions_[s + 1] - positions_[s]) / hs;
        } else {
          out.rotation = slerp(keys_[s], keys_[s + 1], us);
        }
        out.position = Scalar(1 - u) * positions_[s] + us * positions_[s + 1];
        break;
      }
      case InterpolationMethod::kSclerp: {
        const ScrewInterpolator<Scalar>& screw = screws_[s];
        const DualQuaternion<Scalar> q = screw(us);
        out.rotation = q.rotation();
        out.position = q.translation();
        if (vel) {
          const Vector6<Scalar>& xi = screw.bodyTwist();
          out.angular_velocity = Vector3<Scalar>(xi.template tail<3>()) / hs;
          out.velocity = (q.rotation() * Vector3<Scalar>(xi.template head<3>())) / hs;
        }
        break;
      }
      case InterpolationMethod::kDlb: {
        const DualQuaternion<Scalar> q = dlb(poses_[s], poses_[s + 1], us);
        out.rotation = q.rotation();
        out.position = q.translation();
        if (vel) dlbVelocities(s, us, hs, out);
        break;
      }
      case InterpolationMethod::kSquad: {
        if (vel) {
          const RotationState<Scalar> st = squad_->state(s, us);
          const R3State<Scalar> p = cubic_->state(s, us);
          out.rotation = st.q;
          out.angular_velocity = st.omega_body;
          out.position = p.position;
          out.velocity = p.velocity;
        } else {
          out.rotation = squad_->evaluate(s, us);
          out.position = cubic_->evaluate(s, us);
        }
        break;
      }
      case InterpolationMethod::kBezier: {
        if (vel) {
          const RotationState<Scalar> st = bezier_->state(s, us);
          const R3State<Scalar> p = cubic_->state(s, us);
          out.rotation = st.q;
          out.angular_velocity = st.omega_body;
          out.position = p.position;
          out.velocity = p.velocity;
        } else {
          out.rotation = bezier_->evaluate(s, us);
          out.position = cubic_->evaluate(s, us);
        }
        break;
      }
      case InterpolationMethod::kBSpline: {
        using std::sqrt;
        const int ss = splineSegment(t, cursor.spline_segment, s);
        cursor.spline_segment = ss;
        Vector4<Scalar> c;
        if (dq_spline_) {
          const Se3Sample<Scalar> x = dq_spline_->evaluateSegment(ss, t, derivatives);
          const DualQuaternion<Scalar> pose = x.pose.normalized();
          c = alignedTo(pose.rotation(), keys_[s]).coeffs();
          out.position = pose.translation();
          out.angular_velocity = x.twist.template tail<3>();
          out.velocity = pose.transformVector(Vector3<Scalar>(x.twist.template head<3>()));
        } else {
          const So3Sample<Scalar> r = spline_->rotationSpline().evaluateSegment(ss, t, derivatives);
          const R3Sample<Scalar> p = spline_->positionSpline().evaluateSegment(ss, t, derivatives);
          c = alignedTo(r.rotation, keys_[s]).coeffs();
          out.position = p.position;
          out.angular_velocity = r.angular_velocity;
          out.velocity = p.velocity;
        }
        // A product of k - 1 exponentials drifts off unit norm by a few ulp: renormalize.
        out.rotation = quatFromCoeffs(Vector4<Scalar>(c / sqrt(c.squaredNorm())));
        break;
      }
    }
    // The keys themselves, bit for bit (velocities stay those of the curve).
    if (t == t0) {
      out.rotation = keys_[s];
      out.position = positions_[s];
    } else if (t == t1) {
      out.rotation = keys_[s + 1];
      out.position = positions_[s + 1];
    }
    return out;
  }

  /// Evaluates at every time of `t` in the order given (out.size() == t.size()), with one
  /// Cursor carried along (O(1) per query for increasing times).
  void evaluate(std::span<const double> t, std::span<InterpolatedPose<Scalar>> out, int derivatives = 0) const {
    assert(out.size() == t.size());
    Cursor cursor;
    for (std::size_t i = 0; i < t.size(); ++i) out[i] = evaluate(t[i], derivatives, cursor);
  }

 private:
  DualQuaternion<Scalar> keyPose(std::size_t i) const {
    return DualQuaternion<Scalar>::fromRotationTranslation(keys_[i], positions_[i]);
  }

  /// The spline segment containing t (t inside the spline's range): the hint or its successor
  /// (query streams), else near the keyframe segment (interpolation knots put the breakpoints
  /// at the keyframes, or midway between them for odd orders), else a binary search.
  int splineSegment(double t, int hint, std::size_t key_segment) const {
    const KnotVector& kv = *splineKnots();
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

  /// DLB velocities on segment s at u, duration h. With c(u) = (1 - u) a + u b (b aligned),
  /// n = |c_r|, r = c_r / n, e = c_d / n, d = e - r (r . e) (the normalized pose r + eps d):
  ///   n' = r . c_r',  r' = (c_r' - r n') / n,  e' = (c_d' - e n') / n,
  ///   d' = e' - r' (r . e) - r (r' . e + r . e'),
  ///   omega_body = 2 vec(r^* r') / h,  dp/dt = 2 vec(d' r^* + d r'^*) / h   (p = 2 vec(d r^*)).
  void dlbVelocities(std::size_t s, const Scalar& u, const Scalar& h, InterpolatedPose<Scalar>& out) const {
    using pose_interpolator_detail::twiceVecConjProduct;
    using pose_interpolator_detail::twiceVecProductConj;
    const Vector4<Scalar> ar = poses_[s].real().coeffs(), ad = poses_[s].dual().coeffs();
    const Scalar sign = ar.dot(poses_[s + 1].real().coeffs()) < Scalar(0) ? Scalar(-1) : Scalar(1);
    const Vector4<Scalar> br = sign * poses_[s + 1].real().coeffs(), bd = sign * poses_[s + 1].dual().coeffs();
    const Vector4<Scalar> cr = (Scalar(1) - u) * ar + u * br, cd = (Scalar(1) - u) * ad + u * bd;
    const Vector4<Scalar> dcr = br - ar, dcd = bd - ad;
    using std::sqrt;
    const Scalar inv_n = Scalar(1) / sqrt(cr.squaredNorm());
    const Vector4<Scalar> r = cr * inv_n, e = cd * inv_n;
    const Scalar dn = r.dot(dcr);
    const Vector4<Scalar> dr = (dcr - r * dn) * inv_n;
    const Vector4<Scalar> de = (dcd - e * dn) * inv_n;
    const Scalar re = r.dot(e);
    const Vector4<Scalar> d = e - r * re;
    const Vector4<Scalar> dd = de - dr * re - r * (dr.dot(e) + r.dot(de));
    out.angular_velocity = twiceVecConjProduct(r, dr) / h;
    out.velocity = (twiceVecProductConj(dd, r) + twiceVecProductConj(d, dr)) / h;
  }

  PoseInterpolatorOptions options_;
  std::vector<double> times_;
  std::vector<Quaternion<Scalar>> keys_;
  std::vector<Vector3<Scalar>> positions_;
  double inv_mean_step_ = 0.0;
  std::vector<ScrewInterpolator<Scalar>> screws_;  // kSclerp: one screw per segment
  std::vector<DualQuaternion<Scalar>> poses_;      // kDlb: the keys as dual quaternions
  std::optional<SquadCurve<Scalar>> squad_;
  std::optional<CubicBezierQuaternionCurve<Scalar>> bezier_;
  std::optional<CubicR3Curve<Scalar>> cubic_;  // kSquad, kBezier translation
  std::optional<PoseSpline<Scalar>> spline_;   // kBSpline, kSplit
  std::optional<DualQuaternionSpline<Scalar>> dq_spline_;  // kBSpline, kDualQuaternion
  InterpolationReport report_;
};

}  // namespace dq
