// Interpolating cumulative B-splines: control points such that the curve passes exactly
// through given keyframes at given times (`dqpose interp --method bspline`).
//
// Knots (interpolationKnots), N >= 2 keyframes at strictly increasing times t_0 < ... < t_{N-1},
// order k, h_i = t_{i+1} - t_i:
//   even k: breakpoints AT the keyframes, b = t_0 .. t_{N-1}             (N - 1 segments);
//   odd k:  breakpoints BETWEEN them, b = t_0 - h_0/2, (t_0+t_1)/2, ..., (t_{N-2}+t_{N-1})/2,
//           t_{N-1} + h_{N-2}/2                                          (N segments, each keyframe
//           mid-segment, so the curve covers [t_0 - h_0/2, t_{N-1} + h_{N-2}/2]);
//   plus k - 1 knots beyond each end, spaced like the end segment (no clamping). Equally spaced
//   times (relative spread <= 1e-6) give a UNIFORM knot vector (the fast matrix basis).
// Control points: n = N + 2m with m = (k - 1) / 2 (integer division) end conditions per end.
// End conditions ("natural" type): the first m and last m steps between control points repeat,
// as a zero second divided difference over the Greville abscissae
// xi_c = (tau_{c+1} + ... + tau_{c+k-1}) / (k-1), h'_j = xi_{j+1} - xi_j:
//   e_j = c_j (D_{j+1} / h'_{j+1} - D_j / h'_j) = 0,  c_j = (h'_j + h'_{j+1}) / 2,
//   for j = 0 .. m-1 and j = n-m-2 .. n-3, where D_j = p_{j+1} - p_j in R^3 and
//   D_j = log(R_j^-1 R_{j+1}) (body frame of R_j) on SO3.
// For uniform cubics in R^3 this is exactly the natural spline (zero acceleration at t_0, t_{N-1});
// for every k and every knot spacing it keeps linear motion and constant-velocity rotation about a
// fixed axis exact (linear precision), so keyframes up to (nearly) pi apart at constant speed
// need control-point steps no larger than the keyframe steps (uniform times).
// k = 2 has no end condition: the control points are the keyframes (piecewise geodesic).
//
// R^3 (solveInterpolatingPositions): the banded square system (m condition rows, N collocation
// rows B_{s+j}(t_i), m condition rows), bandwidth <= k, solved by banded LU with partial
// pivoting plus one step of iterative refinement: O(N k^2).
//
// Lie groups (solveInterpolatingSpline<Group>, interpolateSpline<Group>: one Newton solve for
// every group of dq/lie/): Newton's method on the n residuals
//   r_i = log(Q_i^-1 X(t_i)),  dr_i / d delta_c = Jr^-1(r_i) J_c(t_i)  (keyframes)
//   e_j = c_j (d_{j+1} / h'_{j+1} - d_j / h'_j),  d d_j / d delta_j = -Jl^-1(d_j),
//   d d_j / d delta_{j+1} = Jr^-1(d_j)  (end conditions, d_j = log(X_j^-1 X_{j+1}))
// (control points perturbed on the right, J_c the value Jacobians of dq/spline/segment.h): a
// square system with block bandwidth <= k, solved by banded LU with partial pivoting
// (dq/linalg/banded_lu.h); backtracking on the squared residual sum.
// SO3: residuals in R^3 [rad], one banded 3n x 3n system per iteration.
// SE3 (coupled, screw motion): residuals in R^6 = [v; omega]. Every 6x6 block of the Newton
// matrix has the dual form [A B; 0 A] (rows [v; omega], columns [dv; dw]; dq/lie/se3.h), so the
// 6n system splits exactly into two solves with ONE banded 3n x 3n matrix A (the rotational
// system, as on SO3):
//   A dw = -r_omega,   A dv = -r_v - B dw
// (a linear solve over dual numbers): one factorization of the SO3 band size per iteration.
// Start: X_c = the keyframe geodesic (slerp on SO3, the ScLERP screw path on SE3, extrapolated
// beyond the ends) at xi_c, exact for constant-velocity (constant-twist) motion, so Newton
// converges quadratically from a close start. It stops when every keyframe and end-condition
// residual is <= tolerance [rad] (default 100 eps: 2.2e-14 rad) and, on SE3, every linear part
// <= tolerance * max(1, max_i |t_i|) [m] (the translation is carried by the dual part, whose
// rounding is relative to the translation's magnitude).
// Preconditions: consecutive keyframes less than pi apart (the curve takes the short way), and
// a motion whose interpolant needs no control-point step >= pi (cumulative splines use
// principal logarithms). Keyframe signs are irrelevant (q and -q).
#pragma once

#include <algorithm>
#include <cassert>
#include <cmath>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dq/dual_quaternion.h"
#include "dq/lie/se3.h"
#include "dq/lie/so3.h"
#include "dq/linalg/banded_lu.h"
#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/cumulative_spline.h"
#include "dq/spline/pose_spline.h"
#include "dq/spline/position_spline.h"
#include "dq/spline/segment.h"

namespace dqpose::dq {

namespace detail {

inline void checkKeyframeTimes(std::span<const double> times, std::size_t expected,
                               const char* what) {
  if (times.size() != expected)
    throw std::invalid_argument(std::string(what) + ": times and keyframes differ in count");
  if (times.size() < 2)
    throw std::invalid_argument(std::string(what) + ": need at least 2 keyframes");
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]))
      throw std::invalid_argument(std::string(what) + ": non-finite time");
    if (i > 0 && !(times[i] > times[i - 1]))
      throw std::invalid_argument(std::string(what) + ": times must increase strictly (index " +
                                  std::to_string(i) + ")");
  }
}

/// Row layout and bandwidth of the square interpolation system (scalar rows in R^3, 3x3 block
/// rows on SO3): end-condition coefficients and each keyframe's segment.
struct InterpolationLayout {
  int n = 0;                 // control points = rows
  int m = 0;                 // end conditions per end
  std::vector<int> segment;  // per keyframe
  std::vector<double> a;  // end condition j: e_j = b_j D_{j+1} - a_j D_j (see the header comment)
  std::vector<double> b;
  int kl = 0;
  int ku = 0;
  /// Rows: [0, m) start conditions j = row; [m, m+N) keyframe row - m; [m+N, n) end conditions
  /// j = n - m - 2 + (row - m - N).
  int conditionIndex(int row, int num_keyframes) const {
    return row < m ? row : n - m - 2 + (row - m - num_keyframes);
  }
};

inline InterpolationLayout interpolationLayout(const KnotVector& knots,
                                               std::span<const double> times) {
  InterpolationLayout L;
  const int k = knots.order();
  const int num = static_cast<int>(times.size());
  L.n = knots.numControlPoints();
  L.m = (k - 1) / 2;
  if (L.n != num + 2 * L.m)
    throw std::invalid_argument(
        "interpolation: the knot vector needs N + 2 * ((order - 1) / 2) control points");
  std::vector<double> xi(static_cast<std::size_t>(L.n));
  for (int c = 0; c < L.n; ++c) {
    double sum = 0.0;
    for (int l = c + 1; l <= c + k - 1; ++l) sum += knots.knot(l);
    xi[static_cast<std::size_t>(c)] = sum / static_cast<double>(k - 1);
  }
  // Condition j: e_j = c_j (D_{j+1} / h'_{j+1} - D_j / h'_j), c_j = (h'_j + h'_{j+1}) / 2.
  const int num_cond = std::max(L.n - 2, 0);
  L.a.assign(static_cast<std::size_t>(num_cond), 1.0);
  L.b.assign(static_cast<std::size_t>(num_cond), 1.0);
  for (int j = 0; j < num_cond; ++j) {
    const double h0 = xi[static_cast<std::size_t>(j + 1)] - xi[static_cast<std::size_t>(j)];
    const double h1 = xi[static_cast<std::size_t>(j + 2)] - xi[static_cast<std::size_t>(j + 1)];
    const double c = 0.5 * (h0 + h1);
    L.a[static_cast<std::size_t>(j)] = c / h0;
    L.b[static_cast<std::size_t>(j)] = c / h1;
  }
  L.segment.resize(times.size());
  auto band = [&](int row, int first, int count) {
    L.kl = std::max(L.kl, row - first);
    L.ku = std::max(L.ku, first + count - 1 - row);
  };
  for (int row = 0; row < L.m; ++row) band(row, row, 3);
  for (int i = 0; i < num; ++i) {
    const int s = knots.segment(times[static_cast<std::size_t>(i)]);
    L.segment[static_cast<std::size_t>(i)] = s;
    band(L.m + i, s, k);
  }
  for (int row = L.m + num; row < L.n; ++row) band(row, L.conditionIndex(row, num), 3);
  return L;
}

}  // namespace detail

/// End conditions per end of an interpolating spline of this order: (order - 1) / 2.
inline int interpolationEndConditions(int order) { return (order - 1) / 2; }

/// Knot vector for interpolating keyframes at `times` with a spline of the given order (see the
/// header comment): breakpoints at the keyframes (even order) or between them (odd order),
/// extended beyond the ends; uniform when the times are equally spaced (relative spread of the
/// steps <= 1e-6). Needs >= 2 strictly increasing finite times and order in [2, 8]; throws
/// std::invalid_argument otherwise. numControlPoints() == N + 2 *
/// interpolationEndConditions(order).
inline KnotVector interpolationKnots(int order, std::span<const double> times) {
  detail::checkKeyframeTimes(times, times.size(), "interpolationKnots");
  if (order < kMinSplineOrder || order > kMaxSplineOrder)
    throw std::invalid_argument("interpolationKnots: order must be in [2, 8]");
  const int num = static_cast<int>(times.size());
  const int n = num + 2 * interpolationEndConditions(order);
  const bool odd = order % 2 == 1;
  const double mean_step = (times.back() - times.front()) / static_cast<double>(num - 1);
  double spread = 0.0;
  for (int i = 0; i + 1 < num; ++i)
    spread = std::max(spread, std::abs(times[i + 1] - times[i] - mean_step));
  if (spread <= 1e-6 * mean_step) {
    const double t_min = odd ? times.front() - 0.5 * mean_step : times.front();
    return KnotVector::uniform(order, t_min, mean_step, n);
  }
  std::vector<double> b;  // breakpoints
  if (odd) {
    b.push_back(times[0] - 0.5 * (times[1] - times[0]));
    for (int i = 0; i + 1 < num; ++i) b.push_back(0.5 * (times[i] + times[i + 1]));
    b.push_back(times[num - 1] + 0.5 * (times[num - 1] - times[num - 2]));
  } else {
    b.assign(times.begin(), times.end());
  }
  const int segments = static_cast<int>(b.size()) - 1;
  std::vector<double> knots(static_cast<std::size_t>(n + order));
  const double h_first = b[1] - b[0];
  const double h_last = b[segments] - b[segments - 1];
  for (int i = 0; i < order - 1; ++i)
    knots[static_cast<std::size_t>(i)] = b[0] - (order - 1 - i) * h_first;
  for (int i = 0; i <= segments; ++i)
    knots[static_cast<std::size_t>(order - 1 + i)] = b[static_cast<std::size_t>(i)];
  for (int i = 1; i <= order - 1; ++i)
    knots[static_cast<std::size_t>(order - 1 + segments + i)] =
        b[static_cast<std::size_t>(segments)] + i * h_last;
  return KnotVector::nonUniform(order, std::move(knots));
}

/// Control points of the R^3 spline on `knots` through positions[i] at times[i] with the
/// end conditions of the header comment. Needs knots.numControlPoints() == N + 2 m
/// (interpolationKnots gives that); throws std::invalid_argument, or std::runtime_error for a
/// singular system.
template <typename Scalar>
std::vector<Vector3<Scalar>> solveInterpolatingPositions(
    const KnotVector& knots, std::span<const double> times,
    std::span<const Vector3<Scalar>> positions) {
  detail::checkKeyframeTimes(times, positions.size(), "solveInterpolatingPositions");
  const detail::InterpolationLayout L = detail::interpolationLayout(knots, times);
  const int num = static_cast<int>(times.size());
  const int n = L.n;
  const int k = knots.order();
  // Sparse rows (first column, coefficients), kept for the refinement step.
  std::vector<int> first(static_cast<std::size_t>(n));
  std::vector<double> coeff(static_cast<std::size_t>(n) * k, 0.0);
  for (int row = 0; row < n; ++row) {
    double* c = coeff.data() + static_cast<std::size_t>(row) * k;
    if (row >= L.m && row < L.m + num) continue;
    const int j = L.conditionIndex(row, num);
    first[static_cast<std::size_t>(row)] = j;
    const double aj = L.a[static_cast<std::size_t>(j)], bj = L.b[static_cast<std::size_t>(j)];
    c[0] = aj;
    c[1] = -aj - bj;
    c[2] = bj;
  }
  detail::dispatchSplineOrder(k, [&](auto kc) {
    constexpr int K = decltype(kc)::value;
    for (int i = 0; i < num; ++i) {
      const int s = L.segment[static_cast<std::size_t>(i)];
      const std::array<double, K> w =
          basisFromCumulative<K>(knots.template basis<K>(s, times[i], 0).value);
      first[static_cast<std::size_t>(L.m + i)] = s;
      for (int j = 0; j < K; ++j) coeff[static_cast<std::size_t>((L.m + i) * K + j)] = w[j];
    }
    return 0;
  });
  BandedLu<Scalar> lu(n, L.kl, L.ku);
  for (int row = 0; row < n; ++row)
    for (int j = 0; j < k; ++j) {
      const double c = coeff[static_cast<std::size_t>(row * k + j)];
      if (c != 0.0) lu.at(row, first[static_cast<std::size_t>(row)] + j) = Scalar(c);
    }
  if (!lu.factor()) throw std::runtime_error("solveInterpolatingPositions: singular system");
  auto rhs = [&](int row, int a) {
    return (row >= L.m && row < L.m + num)
               ? Scalar(positions[static_cast<std::size_t>(row - L.m)][a])
               : Scalar(0);
  };
  std::vector<Scalar> x(static_cast<std::size_t>(3 * n));
  for (int row = 0; row < n; ++row)
    for (int a = 0; a < 3; ++a) x[static_cast<std::size_t>(3 * row + a)] = rhs(row, a);
  lu.solve(x.data(), 3);
  // One step of iterative refinement: x += A^-1 (b - A x).
  std::vector<Scalar> r(static_cast<std::size_t>(3 * n));
  for (int row = 0; row < n; ++row) {
    const int f = first[static_cast<std::size_t>(row)];
    for (int a = 0; a < 3; ++a) {
      Scalar acc = rhs(row, a);
      for (int j = 0; j < k; ++j) {
        const double c = coeff[static_cast<std::size_t>(row * k + j)];
        if (c != 0.0) acc -= Scalar(c) * x[static_cast<std::size_t>(3 * (f + j) + a)];
      }
      r[static_cast<std::size_t>(3 * row + a)] = acc;
    }
  }
  lu.solve(r.data(), 3);
  std::vector<Vector3<Scalar>> ctrl(static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c)
    for (int a = 0; a < 3; ++a)
      ctrl[static_cast<std::size_t>(c)][a] =
          x[static_cast<std::size_t>(3 * c + a)] + r[static_cast<std::size_t>(3 * c + a)];
  return ctrl;
}

/// Options of the SO3 interpolation solve.
struct InterpolationOptions {
  int max_iterations = 30;
  /// Stop when every keyframe residual |log(Q_i^-1 R(t_i))| and end-condition residual is
  /// <= tolerance [rad]; <= 0 means 100 eps of the Scalar (2.2e-14 for double). The
  /// dual-quaternion solve applies it to the angular parts [rad] and, times
  /// max(1, max_i |t_i|), to the linear parts [m] of its 6-vector residuals.
  double tolerance = 0.0;
};

/// Outcome of an interpolation solve.
struct InterpolationReport {
  int iterations = 0;      // Newton iterations (SO3, SE3)
  bool converged = false;  // every rotation (SE3: and translation) residual <= tolerance
  double max_rotation_error =
      0.0;  // max_i |log(Q_i^-1 R(t_i))| [rad] (and end conditions; SE3: omega parts)
  double max_position_error =
      0.0;  // max_i |p(t_i) - p_i| [m] (pose / position / dual-quaternion interpolation)
};

namespace detail {

/// The residual rows' Jr^-1(r_i) J_c products: Eigen's 3x3 product on SO3, the dual-form
/// product on SE3. (Each is what that group's solve used before the two were merged; the
/// written-out Group::mul rounds differently in the last bit on SO3, and the interpolation's
/// outputs are regression-tested bit for bit.)
template <typename Group>
typename Group::Matrix residualJacobianProduct(const typename Group::Matrix& jr_inv,
                                               const typename Group::Matrix& j) {
  if constexpr (Group::kDof == 3) {
    return typename Group::Matrix(jr_inv * j);
  } else {
    return Group::mul(jr_inv, j);
  }
}

/// The Newton solve of the header comment on a group of dq/lie/ (So3Group, Se3Group), order K.
/// The keyframes q are used as given (the SE3 front end normalizes them first).
template <typename Group, int K>
std::vector<typename Group::Element> solveControlPointsK(const KnotVector& knots,
                                                         std::span<const double> times,
                                                         std::span<const typename Group::Element> q,
                                                         const InterpolationOptions& opt,
                                                         InterpolationReport* report) {
  using Scalar = typename Group::Scalar;
  using Element = typename Group::Element;
  using Tangent = typename Group::Tangent;
  using Matrix = typename Group::Matrix;
  // SE3 twists [v; omega] carry a linear part: it gets its own (translation-scaled) tolerance,
  // and the Newton system its dual split (header comment).
  constexpr bool kLinear = Group::kDof == 6;
  const InterpolationLayout L = interpolationLayout(knots, times);
  const int num = static_cast<int>(times.size());
  const int n = L.n;
  std::vector<std::array<double, K>> lambda(
      static_cast<std::size_t>(num));  // cumulative basis values
  for (int i = 0; i < num; ++i)
    lambda[static_cast<std::size_t>(i)] = knots.template basis<K>(L.segment[i], times[i], 0).value;
  auto basisAt = [&](int i) {
    CumulativeBasis<K> b;
    b.value = lambda[static_cast<std::size_t>(i)];
    return b;
  };
  std::vector<Vector3<Scalar>> q_t;  // SE3: keyframe translations
  double t_scale = 1.0;
  if constexpr (kLinear) {
    q_t.resize(static_cast<std::size_t>(num));
    for (int i = 0; i < num; ++i) {
      q_t[i] = q[i].translation();
      t_scale = std::max(t_scale, static_cast<double>(realValue(q_t[i].norm())));
    }
  }
  const double tol =
      opt.tolerance > 0.0 ? opt.tolerance : 100.0 * static_cast<double>(epsilon<Scalar>());
  const double tol_v = tol * t_scale;
  const double inv_scale2 = 1.0 / (t_scale * t_scale);

  // Start: the keyframe geodesic (SO3: slerp; SE3: the screw path) at the Greville abscissae,
  // extrapolated beyond the ends.
  std::vector<Element> ctrl(static_cast<std::size_t>(n));
  {
    int seg = 0;
    for (int c = 0; c < n; ++c) {
      double xi = 0.0;
      for (int l = c + 1; l <= c + K - 1; ++l) xi += knots.knot(l);
      xi /= static_cast<double>(K - 1);
      while (seg + 2 < num && times[static_cast<std::size_t>(seg + 1)] <= xi) ++seg;
      const double f = (xi - times[seg]) / (times[seg + 1] - times[seg]);
      const Tangent step = Group::log(Group::between(q[seg], q[seg + 1]));
      ctrl[static_cast<std::size_t>(c)] =
          Group::plus(q[seg], Tangent(Scalar(f) * step)).normalized();
    }
  }

  struct State {
    double cost = 0.0;
    double max_w = 0.0;    // max |r_omega| over all rows [rad]
    double max_v = 0.0;    // SE3: max |r_v| over all rows [m]
    double max_pos = 0.0;  // SE3: max_i |p(t_i) - p_i| [m]
    bool converged(double tw, double tv) const { return max_w <= tw && max_v <= tv; }
  };
  std::vector<Tangent> d(static_cast<std::size_t>(n - 1));
  std::vector<Tangent> res(static_cast<std::size_t>(n));  // per row
  auto segmentIncrements = [&](int s) {
    std::array<Tangent, K - 1> ds;
    for (int j = 0; j < K - 1; ++j) ds[j] = d[static_cast<std::size_t>(s + j)];
    return ds;
  };
  // Increments and residuals of all rows for control points c.
  auto residuals = [&](const std::vector<Element>& c) {
    for (int i = 0; i + 1 < n; ++i) d[i] = Group::log(Group::between(c[i], c[i + 1]));
    State st;
    double mw = 0.0, mv = 0.0, mp = 0.0;
    for (int row = 0; row < n; ++row) {
      if (row >= L.m && row < L.m + num) {
        const int i = row - L.m;
        const int s = L.segment[i];
        const auto [value, velocity, acceleration] =
            segmentEvaluate<Group, K>(c[s], segmentIncrements(s), basisAt(i), 0);
        res[row] = Group::log(Group::between(q[i], value));
        if constexpr (kLinear) {
          mp = std::max(
              mp, static_cast<double>(realValue((value.translation() - q_t[i]).squaredNorm())));
        }
      } else {
        const int j = L.conditionIndex(row, num);
        res[row] = Scalar(L.b[j]) * d[j + 1] - Scalar(L.a[j]) * d[j];
      }
      if constexpr (kLinear) {
        const double v2 = static_cast<double>(realValue(res[row].template head<3>().squaredNorm()));
        const double w2 = static_cast<double>(realValue(res[row].template tail<3>().squaredNorm()));
        st.cost += w2 + v2 * inv_scale2;
        mw = std::max(mw, w2);
        mv = std::max(mv, v2);
      } else {
        const double w2 = static_cast<double>(realValue(res[row].squaredNorm()));
        st.cost += w2;
        mw = std::max(mw, w2);
      }
    }
    st.max_w = std::sqrt(mw);
    st.max_v = std::sqrt(mv);
    st.max_pos = std::sqrt(mp);
    return st;
  };

  // A (the 3x3 angular blocks; on SE3 the shared diagonal blocks of [A B; 0 A]) in a banded LU;
  // SE3: B (the top-right blocks) per block row, count[row] 3x3 blocks for block columns
  // first[row] ... (every block is written once per iteration, so B needs no zeroing: it is
  // left uninitialized, the largest allocation after A).
  BandedLu<Scalar> lu(3 * n, 3 * L.kl + 2, 3 * L.ku + 2);
  std::unique_ptr<Matrix3<Scalar>[]> bblk;
  std::vector<int> first, count;
  if constexpr (kLinear) {
    bblk.reset(new Matrix3<Scalar>[static_cast<std::size_t>(n) * K]);
    first.assign(static_cast<std::size_t>(n), 0);
    count.assign(static_cast<std::size_t>(n), 0);
  }
  auto putBlock = [&](int row, int col, const Matrix& block) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) lu.at(3 * row + a, 3 * col + b) = block(a, b);
    if constexpr (kLinear)
      bblk[static_cast<std::size_t>(row) * K + (col - first[row])] =
          block.template topRightCorner<3, 3>();
  };
  // Jr^-1(d_j), Jl^-1(d_j) of the current increments, each used by up to K keyframe rows; rows
  // visit increments in nearly increasing order, so a window of K + 2 slots (slot j mod (K + 2))
  // computes each once per iteration.
  struct IncrementInverses {
    int index = -1;
    Matrix jr, jl;
  };
  std::array<IncrementInverses, K + 2> inc_cache;
  auto incrementInverses = [&](int j) -> const IncrementInverses& {
    IncrementInverses& e = inc_cache[static_cast<std::size_t>(j % (K + 2))];
    if (e.index != j) {
      Group::jacobianInverses(d[static_cast<std::size_t>(j)], &e.jr, &e.jl);
      e.index = j;
    }
    return e;
  };
  std::vector<Scalar> step_w(static_cast<std::size_t>(3 * n)), step_v;
  if constexpr (kLinear) step_v.resize(static_cast<std::size_t>(3 * n));
  std::vector<Element> trial(ctrl.size());
  State cur = residuals(ctrl);
  int iter = 0;
  for (; iter < opt.max_iterations && !cur.converged(tol, tol_v); ++iter) {
    // Jacobian at the current control points (d and res are current). The band starts zero
    // (constructor); each block is assigned once, the fill-in entries must be zero again.
    if (iter > 0) lu.setZero();
    for (auto& e : inc_cache) e.index = -1;  // the increments changed
    for (int row = 0; row < n; ++row) {
      if (row >= L.m && row < L.m + num) {
        const int i = row - L.m;
        const int s = L.segment[i];
        if constexpr (kLinear) {
          first[row] = s;
          count[row] = K;
        }
        // Increment Jacobians of the value (the generic backward sweep), chained to the control
        // points (value only, as chainToControlPoints) with the cached inverses:
        //   J_c = D_c Jr^-1(d_c) - D_{c+1} Jl^-1(d_{c+1})  (+ the direct term for c = 0).
        IncrementJacobians<Group, K> jd;
        segmentIncrementJacobians<Group, K>(ctrl[s], segmentIncrements(s), basisAt(i), 0, &jd);
        std::array<Matrix, K> jp;
        jp[0] = jd.value_first;
        for (int j = 0; j + 1 < K; ++j) {
          const IncrementInverses& e = incrementInverses(s + j);
          jp[j + 1] = Group::mul(jd.value[j], e.jr);
          jp[j] -= Group::mul(jd.value[j], e.jl);
        }
        const Matrix jr_inv = Group::rightJacobianInverse(res[row]);
        for (int j = 0; j < K; ++j)
          putBlock(row, s + j, residualJacobianProduct<Group>(jr_inv, jp[j]));
      } else {
        const int j = L.conditionIndex(row, num);
        if constexpr (kLinear) {
          first[row] = j;
          count[row] = 3;
        }
        // e_j = b_j d_{j+1} - a_j d_j with d_j = log(X_j^-1 X_{j+1}).
        const Scalar aj(L.a[j]), bj(L.b[j]);
        const Matrix jr0 = Group::rightJacobianInverse(d[j]),
                     jl0 = Group::leftJacobianInverse(d[j]);
        const Matrix jr1 = Group::rightJacobianInverse(d[j + 1]),
                     jl1 = Group::leftJacobianInverse(d[j + 1]);
        putBlock(row, j, aj * jl0);
        putBlock(row, j + 1, Matrix(-bj * jl1 - aj * jr0));
        putBlock(row, j + 2, bj * jr1);
      }
      for (int a = 0; a < 3; ++a) {
        if constexpr (kLinear) {
          step_v[static_cast<std::size_t>(3 * row + a)] = -res[row][a];
          step_w[static_cast<std::size_t>(3 * row + a)] = -res[row][3 + a];
        } else {
          step_w[static_cast<std::size_t>(3 * row + a)] = -res[row][a];
        }
      }
    }
    if (!lu.factor()) break;
    lu.solve(step_w.data(), 1);  // A dw = -r_omega
    if constexpr (kLinear) {
      for (int row = 0; row < n; ++row) {  // A dv = -r_v - B dw
        for (int j = 0; j < count[row]; ++j) {
          const int col = first[row] + j;
          const Matrix3<Scalar>& B = bblk[static_cast<std::size_t>(row) * K + j];
          for (int a = 0; a < 3; ++a)
            step_v[static_cast<std::size_t>(3 * row + a)] -=
                B(a, 0) * step_w[static_cast<std::size_t>(3 * col)] +
                B(a, 1) * step_w[static_cast<std::size_t>(3 * col + 1)] +
                B(a, 2) * step_w[static_cast<std::size_t>(3 * col + 2)];
        }
      }
      lu.solve(step_v.data(), 1);
    }
    // Backtracking on the (translation-scaled) squared residual sum.
    bool accepted = false;
    Scalar alpha(1);
    for (int ls = 0; ls < 12 && !accepted; ++ls, alpha *= Scalar(0.5)) {
      for (int c = 0; c < n; ++c) {
        const std::size_t o = static_cast<std::size_t>(3 * c);
        Tangent delta;
        if constexpr (kLinear) {
          delta << step_v[o], step_v[o + 1], step_v[o + 2], step_w[o], step_w[o + 1], step_w[o + 2];
        } else {
          delta << step_w[o], step_w[o + 1], step_w[o + 2];
        }
        trial[c] = Group::plus(ctrl[c], Tangent(alpha * delta)).normalized();
      }
      const State st = residuals(trial);
      if (st.cost < cur.cost || st.converged(tol, tol_v)) {
        std::swap(ctrl, trial);
        cur = st;
        accepted = true;
      }
    }
    if (!accepted) {
      cur = residuals(ctrl);
      ++iter;
      break;
    }
  }
  if (report != nullptr) {
    report->iterations = iter;
    report->converged = cur.converged(tol, tol_v);
    report->max_rotation_error = cur.max_w;
    if constexpr (kLinear) report->max_position_error = cur.max_pos;
  }
  return ctrl;
}

/// solveControlPointsK at the knots' order (checked times, as solveInterpolatingSpline passes
/// them).
template <typename Group>
std::vector<typename Group::Element> solveControlPoints(
    const KnotVector& knots, std::span<const double> times,
    std::span<const typename Group::Element> keyframes, const InterpolationOptions& options,
    InterpolationReport* report) {
  return dispatchSplineOrder(knots.order(), [&](auto kc) {
    constexpr int K = decltype(kc)::value;
    return solveControlPointsK<Group, K>(knots, times, keyframes, options, report);
  });
}

}  // namespace detail

/// Control points of the spline of `Group` on `knots` through keyframes[i] (any signs) at
/// times[i] with the end conditions of the header comment (Newton, banded; on SE3 the dual
/// split). On SE3 the keyframes are first projected onto the unit dual quaternions (the log
/// residual and the translation 2 d r^* assume it, and a rotation integrated in floating point
/// drifts off by many ulp), so slightly non-unit input is fine; SO3's log is norm-free and takes
/// the keyframes as given. Needs knots.numControlPoints() == N + 2m (interpolationKnots gives
/// that); report (optional) gets iterations, convergence, the max angular residual and on SE3
/// the max keyframe position error. Never throws for non-convergence: check report->converged.
/// The result is not sign-aligned (DualQuaternionSpline aligns it).
template <typename Group>
std::vector<typename Group::Element> solveInterpolatingSpline(
    const KnotVector& knots, std::span<const double> times,
    std::span<const typename Group::Element> keyframes, const InterpolationOptions& options = {},
    InterpolationReport* report = nullptr) {
  detail::checkKeyframeTimes(times, keyframes.size(), "solveInterpolatingSpline");
  if constexpr (Group::kDof == 6) {
    std::vector<typename Group::Element> unit(keyframes.begin(), keyframes.end());
    for (typename Group::Element& x : unit) x.normalize();
    return detail::solveControlPoints<Group>(
        knots, times, std::span<const typename Group::Element>(unit), options, report);
  } else {
    return detail::solveControlPoints<Group>(knots, times, keyframes, options, report);
  }
}

/// The spline of `Group` (SplineOn: RotationSpline on SO3, DualQuaternionSpline on SE3) of the
/// given order through keyframes[i] at times[i] (N >= 2, strictly increasing times): the knots
/// of interpolationKnots, the control points of solveInterpolatingSpline. Throws
/// std::invalid_argument on bad input; check report->converged.
template <typename Group>
SplineOn<Group> interpolateSpline(int order, std::span<const double> times,
                                  std::span<const typename Group::Element> keyframes,
                                  const InterpolationOptions& options = {},
                                  InterpolationReport* report = nullptr) {
  KnotVector knots = interpolationKnots(order, times);
  std::vector<typename Group::Element> ctrl =
      solveInterpolatingSpline<Group>(knots, times, keyframes, options, report);
  return SplineOn<Group>(std::move(knots), std::move(ctrl));
}

/// Position spline of the given order through positions[i] at times[i] (N >= 2).
template <typename Scalar>
PositionSpline<Scalar> interpolatePositions(int order, std::span<const double> times,
                                            std::span<const Vector3<Scalar>> positions,
                                            InterpolationReport* report = nullptr) {
  KnotVector knots = interpolationKnots(order, times);
  std::vector<Vector3<Scalar>> ctrl = solveInterpolatingPositions<Scalar>(knots, times, positions);
  PositionSpline<Scalar> spline(std::move(knots), std::move(ctrl));
  if (report != nullptr) {
    double mx = 0.0;
    for (std::size_t i = 0; i < times.size(); ++i)
      mx = std::max(
          mx, static_cast<double>(realValue((spline.position(times[i]) - positions[i]).norm())));
    report->max_position_error = mx;
  }
  return spline;
}

/// Split pose spline (R3 x SO3) of the given order through the world_T_body keyframes
/// (rotations[i], positions[i]) at times[i] (N >= 2).
template <typename Scalar>
PoseSpline<Scalar> interpolatePoses(int order, std::span<const double> times,
                                    std::span<const Quaternion<Scalar>> rotations,
                                    std::span<const Vector3<Scalar>> positions,
                                    const InterpolationOptions& options = {},
                                    InterpolationReport* report = nullptr) {
  const KnotVector knots = interpolationKnots(order, times);
  std::vector<Quaternion<Scalar>> rot =
      solveInterpolatingSpline<So3Group<Scalar>>(knots, times, rotations, options, report);
  std::vector<Vector3<Scalar>> pos = solveInterpolatingPositions<Scalar>(knots, times, positions);
  PoseSpline<Scalar> spline(knots, std::move(rot), std::move(pos));
  if (report != nullptr) {
    double mx = 0.0;
    for (std::size_t i = 0; i < times.size(); ++i)
      mx = std::max(mx, static_cast<double>(realValue(
                            (spline.positionSpline().position(times[i]) - positions[i]).norm())));
    report->max_position_error = mx;
  }
  return spline;
}

}  // namespace dqpose::dq
