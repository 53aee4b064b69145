// B-spline knot vectors, segment lookup, the cumulative basis with its time derivatives, and
// the dispatch from a runtime order to the compile-time-order segment code.
//
// Order K (degree K - 1), n control points p_0 .. p_{n-1}, knots tau_0 <= ... <= tau_{n+K-1}.
// The curve is defined on [tau_{K-1}, tau_n]. Segment s (0 <= s <= n - K) is the knot span
// [tau_{s+K-1}, tau_{s+K}); on it only the K control points s .. s+K-1 act, with the
// (non-cumulative) basis B_{s+j}(t), j = 0 .. K-1, and the CUMULATIVE basis
//   lambda_j(t) = sum_{l = j}^{K-1} B_{s+l}(t),   lambda_0 == 1,
// so that a vector-space curve is p(t) = p_s + sum_{j>=1} lambda_j(t) (p_{s+j} - p_{s+j-1}) and a
// Lie-group curve is X(t) = X_s prod_{j>=1} exp(lambda_j(t) log(X_{s+j-1}^-1 X_{s+j}))
// (Kim, Kim, Shin, SIGGRAPH 1995; Sommer, Usenko, Schubert, Demmel, Cremers, CVPR 2020).
//
// Time and basis are always double (basalt convention); the caller keeps any int64-ns origin
// and passes seconds relative to it. Two knot kinds:
//   - uniform: tau_i = t_min + (i - (K-1)) dt. The basis is the matrix form
//     lambda(u) = M~ [1 u u^2 ... u^{K-1}]^T, u = (t - tau_{s+K-1}) / dt (K. Qin, "General matrix
//     representations for B-splines", The Visual Computer 2000; Sommer et al. 2020), M~ the
//     cumulative blending matrix, computed exactly at compile time.
//   - non-uniform: any non-decreasing knots; the K basis functions of the span and their first
//     two derivatives come from the Cox-de Boor recurrence (Piegl & Tiller, The NURBS Book,
//     Algorithm A2.3), then are summed into the cumulative form.
// Outside [t_min, t_max] the first/last segment's polynomial is extrapolated (no assert), so a
// caller a few ulp outside, or a fitter whose time offset moves a sample slightly out, gets a
// smooth value; callers that care check contains(t).
#pragma once

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace dqpose::dq {

/// Smallest and largest spline order the runtime-order classes dispatch to (degree 1 .. 7).
inline constexpr int kMinSplineOrder = 2;
inline constexpr int kMaxSplineOrder = 8;

namespace detail {

/// Calls f(std::integral_constant<int, K>{}) with K = order, for order in [2, 8]; throws
/// std::invalid_argument for any other order.
template <typename F>
decltype(auto) dispatchSplineOrder(int order, F&& f) {
  switch (order) {
    case 2:
      return f(std::integral_constant<int, 2>{});
    case 3:
      return f(std::integral_constant<int, 3>{});
    case 4:
      return f(std::integral_constant<int, 4>{});
    case 5:
      return f(std::integral_constant<int, 5>{});
    case 6:
      return f(std::integral_constant<int, 6>{});
    case 7:
      return f(std::integral_constant<int, 7>{});
    case 8:
      return f(std::integral_constant<int, 8>{});
    default:
      break;
  }
  throw std::invalid_argument("spline order must be in [2, 8]");
}

}  // namespace detail

/// Cumulative basis of one segment at one time, with its first two time derivatives.
/// value[j] = lambda_j(t) = sum_{l>=j} B_{s+l}(t) (value[0] == 1 exactly, d1[0] == d2[0] == 0);
/// d1 in 1/s, d2 in 1/s^2. Entries beyond the requested derivative order are zero.
template <int K>
struct CumulativeBasis {
  static_assert(K >= 2, "spline order must be >= 2");
  std::array<double, K> value{};
  std::array<double, K> d1{};
  std::array<double, K> d2{};
};

/// Non-cumulative basis weights from cumulative ones: B_j = lambda_j - lambda_{j+1} (lambda_K = 0).
template <int K>
std::array<double, K> basisFromCumulative(const std::array<double, K>& lambda) {
  std::array<double, K> b{};
  for (int j = 0; j + 1 < K; ++j) b[j] = lambda[j] - lambda[j + 1];
  b[K - 1] = lambda[K - 1];
  return b;
}

namespace detail {

constexpr std::int64_t binomialInt(int n, int r) {
  if (r < 0 || r > n) return 0;
  std::int64_t c = 1;
  for (int i = 1; i <= r; ++i) c = c * (n - r + i) / i;
  return c;
}

constexpr std::int64_t powInt(std::int64_t x, int e) {
  std::int64_t r = 1;
  for (int i = 0; i < e; ++i) r *= x;
  return r;
}

constexpr std::int64_t factorialInt(int n) {
  std::int64_t f = 1;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

/// Integer numerators of the uniform blending matrix times (K-1)!, rows = control points,
/// columns = powers of u (Qin 2000).
template <int K>
constexpr std::array<std::array<std::int64_t, K>, K> uniformBlendingNumerators(bool cumulative) {
  std::array<std::array<std::int64_t, K>, K> m{};
  for (int i = 0; i < K; ++i) {    // power of u
    for (int j = 0; j < K; ++j) {  // control point
      std::int64_t sum = 0;
      for (int s = j; s < K; ++s) {
        const std::int64_t sign = ((s - j) % 2) ? -1 : 1;
        sum += sign * binomialInt(K, s - j) * powInt(K - s - 1, K - 1 - i);
      }
      m[j][i] = binomialInt(K - 1, K - 1 - i) * sum;
    }
  }
  if (cumulative) {
    for (int j = K - 2; j >= 0; --j)
      for (int i = 0; i < K; ++i) m[j][i] += m[j + 1][i];
  }
  return m;
}

template <int K>
constexpr std::array<std::array<double, K>, K> toDoubleMatrix(
    const std::array<std::array<std::int64_t, K>, K>& m) {
  std::array<std::array<double, K>, K> out{};
  const double f = static_cast<double>(factorialInt(K - 1));
  for (int j = 0; j < K; ++j)
    for (int i = 0; i < K; ++i) out[j][i] = static_cast<double>(m[j][i]) / f;
  return out;
}

}  // namespace detail

/// Uniform blending matrix M (Qin 2000): B_{s+j}(u) = sum_i M[j][i] u^i, u in [0, 1):
///   M[j][i] = C(K-1, K-1-i) / (K-1)! * sum_{l=j}^{K-1} (-1)^{l-j} C(K, l-j) (K-l-1)^{K-1-i}.
/// Computed from integers, so every entry is the correctly rounded rational.
template <int K>
constexpr std::array<std::array<double, K>, K> uniformBlendingMatrix() {
  return detail::toDoubleMatrix<K>(detail::uniformBlendingNumerators<K>(false));
}

/// Cumulative uniform blending matrix M~ (Sommer et al. 2020): M~[j] = sum_{l>=j} M[l],
/// so lambda_j(u) = sum_i M~[j][i] u^i; row 0 is exactly [1 0 ... 0].
template <int K>
constexpr std::array<std::array<double, K>, K> uniformCumulativeBlendingMatrix() {
  return detail::toDoubleMatrix<K>(detail::uniformBlendingNumerators<K>(true));
}

/// Cumulative basis of a uniform spline at normalized time u = (t - segment start) / dt.
///   lambda = M~ [1 u ... u^{K-1}]^T,  d1 = M~ d/du[...] / dt,  d2 = M~ d2/du2[...] / dt^2.
/// derivatives in {0, 1, 2}: how many time derivatives to fill (others stay 0).
/// u outside [0, 1] extrapolates the segment polynomial.
template <int K>
CumulativeBasis<K> uniformCumulativeBasis(double u, double inv_dt, int derivatives = 2) {
  static constexpr std::array<std::array<double, K>, K> kM = uniformCumulativeBlendingMatrix<K>();
  std::array<double, K> p{};  // u^i
  p[0] = 1.0;
  for (int i = 1; i < K; ++i) p[i] = p[i - 1] * u;
  CumulativeBasis<K> b;
  b.value[0] = 1.0;
  for (int j = 1; j < K; ++j) {
    double v = 0.0;
    for (int i = K - 1; i >= 0; --i) v += kM[j][i] * p[i];
    b.value[j] = v;
  }
  if (derivatives >= 1) {
    for (int j = 1; j < K; ++j) {
      double v = 0.0;
      for (int i = K - 1; i >= 1; --i) v += static_cast<double>(i) * kM[j][i] * p[i - 1];
      b.d1[j] = v * inv_dt;
    }
  }
  if (derivatives >= 2) {
    const double inv_dt2 = inv_dt * inv_dt;
    for (int j = 1; j < K; ++j) {
      double v = 0.0;
      for (int i = K - 1; i >= 2; --i) v += static_cast<double>(i * (i - 1)) * kM[j][i] * p[i - 2];
      b.d2[j] = v * inv_dt2;
    }
  }
  return b;
}

/// Cumulative basis of one span of a general (non-uniform) knot vector, by Cox-de Boor
/// (Piegl & Tiller, Algorithm A2.3, degree p = K - 1, up to 2 derivatives).
/// local_knots points at tau_{s+1} and must hold the 2K - 2 knots tau_{s+1} .. tau_{s+2K-2};
/// the span is [local_knots[K-2], local_knots[K-1]) and must have positive length (all
/// divisions are by knot differences that contain it, so repeated knots elsewhere are fine).
/// t outside the span extrapolates the span's polynomial.
template <int K>
CumulativeBasis<K> nonUniformCumulativeBasis(const double* local_knots, double t,
                                             int derivatives = 2) {
  constexpr int p = K - 1;
  // Book indexing: span i with U[i] <= t < U[i+1] uses knots U[i+1-p] .. U[i+p]; with
  // i = p - 1 these are local_knots[0 .. 2p-1].
  const double* U = local_knots;
  constexpr int i = p - 1;
  assert(U[i + 1] > U[i]);
  const int n = std::min(derivatives, p);

  double ndu[K][K];
  double left[K];
  double right[K];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = t - U[i + 1 - j];
    right[j] = U[i + j] - t;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];  // knot difference
      const double temp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  double ders[3][K] = {};
  for (int j = 0; j <= p; ++j) ders[0][j] = ndu[j][p];
  if (n >= 1) {
    double a[2][K];
    for (int r = 0; r <= p; ++r) {
      int s1 = 0, s2 = 1;
      a[0][0] = 1.0;
      for (int k = 1; k <= n; ++k) {
        double d = 0.0;
        const int rk = r - k, pk = p - k;
        if (r >= k) {
          a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
          d = a[s2][0] * ndu[rk][pk];
        }
        const int j1 = (rk >= -1) ? 1 : -rk;
        const int j2 = (r - 1 <= pk) ? k - 1 : p - r;
        for (int j = j1; j <= j2; ++j) {
          a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
          d += a[s2][j] * ndu[rk + j][pk];
        }
        if (r <= pk) {
          a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
          d += a[s2][k] * ndu[r][pk];
        }
        ders[k][r] = d;
        std::swap(s1, s2);
      }
    }
    double f = p;
    for (int k = 1; k <= n; ++k) {
      for (int j = 0; j <= p; ++j) ders[k][j] *= f;
      f *= (p - k);
    }
  }
  CumulativeBasis<K> b;
  double acc0 = 0.0, acc1 = 0.0, acc2 = 0.0;
  for (int j = K - 1; j >= 1; --j) {
    acc0 += ders[0][j];
    acc1 += ders[1][j];
    acc2 += ders[2][j];
    b.value[j] = acc0;
    if (derivatives >= 1) b.d1[j] = acc1;
    if (derivatives >= 2) b.d2[j] = acc2;
  }
  b.value[0] = 1.0;
  return b;
}

/// A B-spline knot vector of runtime order k (2 .. kMaxSplineOrder), uniform or not.
/// Invariants: numKnots() == numControlPoints() + order(); knots non-decreasing;
/// tMin() = tau_{k-1} < tMax() = tau_n; every knot appears at most k times.
/// Segment s covers [segmentStart(s), segmentEnd(s)) and uses control points s .. s+k-1.
class KnotVector {
 public:
  KnotVector() = default;

  /// Uniform knots tau_i = t_min + (i - (order-1)) dt for i = 0 .. n+order-1; the curve is
  /// defined on [t_min, t_min + (n - order + 1) dt]. Throws std::invalid_argument on bad input.
  static KnotVector uniform(int order, double t_min, double dt, int num_control_points) {
    checkOrder(order);
    if (!(dt > 0.0) || !std::isfinite(dt) || !std::isfinite(t_min))
      throw std::invalid_argument("KnotVector::uniform: dt must be finite and > 0");
    if (num_control_points < order)
      throw std::invalid_argument("KnotVector::uniform: need at least `order` control points");
    KnotVector kv;
    kv.order_ = order;
    kv.n_ = num_control_points;
    kv.uniform_ = true;
    kv.t0_ = t_min;
    kv.dt_ = dt;
    kv.inv_dt_ = 1.0 / dt;
    return kv;
  }

  /// General knots (size n + order, non-decreasing, finite, multiplicity <= order,
  /// tau_{order-1} < tau_n). Clamped ends (tau_0 = ... = tau_{order-1}) are allowed.
  /// Throws std::invalid_argument on bad input.
  static KnotVector nonUniform(int order, std::vector<double> knots) {
    checkOrder(order);
    const int m = static_cast<int>(knots.size());
    if (m < 2 * order)
      throw std::invalid_argument("KnotVector::nonUniform: need at least 2*order knots");
    for (int i = 0; i < m; ++i) {
      if (!std::isfinite(knots[i]))
        throw std::invalid_argument("KnotVector::nonUniform: non-finite knot");
      if (i > 0 && knots[i] < knots[i - 1])
        throw std::invalid_argument("KnotVector::nonUniform: knots decrease at index " +
                                    std::to_string(i));
      if (i >= order && knots[i] == knots[i - order])
        throw std::invalid_argument("KnotVector::nonUniform: knot multiplicity > order at index " +
                                    std::to_string(i));
    }
    KnotVector kv;
    kv.order_ = order;
    kv.n_ = m - order;
    kv.uniform_ = false;
    kv.knots_ = std::move(knots);
    if (!(kv.tMax() > kv.tMin()))
      throw std::invalid_argument("KnotVector::nonUniform: empty time range");
    kv.first_segment_ = 0;
    while (kv.segmentEnd(kv.first_segment_) == kv.segmentStart(kv.first_segment_))
      ++kv.first_segment_;
    kv.last_segment_ = kv.numSegments() - 1;
    while (kv.segmentEnd(kv.last_segment_) == kv.segmentStart(kv.last_segment_)) --kv.last_segment_;
    return kv;
  }

  int order() const { return order_; }
  int numControlPoints() const { return n_; }
  int numKnots() const { return n_ + order_; }
  int numSegments() const { return n_ - order_ + 1; }
  bool isUniform() const { return uniform_; }
  /// Knot spacing of a uniform knot vector (0 for non-uniform).
  double uniformSpacing() const { return uniform_ ? dt_ : 0.0; }

  /// Knot tau_i, 0 <= i < numKnots().
  double knot(int i) const {
    assert(i >= 0 && i < numKnots());
    if (uniform_) return t0_ + static_cast<double>(i - (order_ - 1)) * dt_;
    return knots_[static_cast<std::size_t>(i)];
  }
  /// All knots (computed for uniform).
  std::vector<double> knots() const {
    if (!uniform_) return knots_;
    std::vector<double> out(static_cast<std::size_t>(numKnots()));
    for (int i = 0; i < numKnots(); ++i) out[static_cast<std::size_t>(i)] = knot(i);
    return out;
  }

  double tMin() const { return knot(order_ - 1); }
  double tMax() const { return knot(n_); }
  bool contains(double t) const { return t >= tMin() && t <= tMax(); }
  double segmentStart(int s) const { return knot(s + order_ - 1); }
  double segmentEnd(int s) const { return knot(s + order_); }

  /// Segment s with segmentStart(s) <= t < segmentEnd(s); t == tMax() gives the last segment
  /// (u = 1); t outside [tMin, tMax] is clamped to the first / last segment. Zero-length
  /// segments (repeated interior knots) are never returned. O(1) uniform, O(log n) otherwise.
  int segment(double t) const {
    if (uniform_) {
      const int last = numSegments() - 1;
      const double x = std::floor((t - t0_) * inv_dt_);
      if (!(x >= 0.0)) return 0;  // also NaN
      if (x >= static_cast<double>(last)) return last;
      return static_cast<int>(x);
    }
    // s = (index of the first knot among tau_order .. tau_{n-1} that is > t) - order: then
    // tau_{s+order-1} <= t < tau_{s+order}, a span of positive length for t inside the range.
    const auto first = knots_.begin() + order_;
    const auto it = std::upper_bound(first, knots_.begin() + n_, t);
    const int s = static_cast<int>(it - first);
    return std::clamp(s, first_segment_, last_segment_);
  }

  /// Cumulative basis of segment s at time t; K must equal order(). derivatives in {0, 1, 2}.
  template <int K>
  CumulativeBasis<K> basis(int s, double t, int derivatives = 2) const {
    assert(K == order_);
    assert(s >= 0 && s < numSegments());
    if (uniform_) {
      const double u = (t - segmentStart(s)) * inv_dt_;
      return uniformCumulativeBasis<K>(u, inv_dt_, derivatives);
    }
    return nonUniformCumulativeBasis<K>(knots_.data() + s + 1, t, derivatives);
  }

  /// Same order, same number of control points, same knots (and the same representation).
  bool operator==(const KnotVector& other) const = default;

 private:
  static void checkOrder(int order) {
    if (order < kMinSplineOrder || order > kMaxSplineOrder)
      throw std::invalid_argument("spline order must be in [" + std::to_string(kMinSplineOrder) +
                                  ", " + std::to_string(kMaxSplineOrder) + "], got " +
                                  std::to_string(order));
  }

  int order_ = 0;
  int n_ = 0;
  bool uniform_ = true;
  double t0_ = 0.0;
  double dt_ = 1.0;
  double inv_dt_ = 1.0;
  int first_segment_ = 0;  // first / last segment of positive length (non-uniform only)
  int last_segment_ = 0;
  std::vector<double> knots_;
};

}  // namespace dqpose::dq
