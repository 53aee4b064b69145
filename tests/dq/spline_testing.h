// Test helpers for the cumulative splines on the groups of dq/lie/ (tests/dq/test_spline_*.cpp):
// control-point random walks, the knot vectors every test uses (uniform, and non-uniform with
// spacing ratios of 1e3), segment evaluation, and the body velocity of a curve from the time
// derivative of its coefficients (independent of exp / log).
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <type_traits>
#include <vector>

#include "dq/spline/basis.h"
#include "dq/spline/segment.h"
#include "lie_testing.h"

namespace dqpose::test {

/// Control points: a random walk with steps of rotation angle in [0, max_angle] (and, on SE3,
/// translation steps up to max_trans per axis), 30 % of them antipodal (the same element).
template <typename G>
std::vector<typename GroupTesting<G>::Element> randomWalk(int n, double max_angle, double max_trans,
                                                          std::mt19937_64& rng) {
  using T = GroupTesting<G>;
  using D = typename DoubleGroupOf<G>::type;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<typename T::Element> x{T::randomElement(rng)};
  for (int i = 1; i < n; ++i)
    x.push_back(D::compose(x.back(), D::exp(T::randomTangent(rng, max_angle, max_trans))));
  for (auto& p : x)
    if (u(rng) < 0.3) p = D::antipode(p);
  return x;
}

/// Calls f(std::integral_constant<int, K>{}) for K = From .. To.
template <int From, int To, typename F>
void forOrders(F&& f) {
  if constexpr (From <= To) {
    f(std::integral_constant<int, From>{});
    forOrders<From + 1, To>(f);
  }
}

/// Knot vectors: uniform, and non-uniform with steps alternating 1e-3 .. 2e-3 and 0.5 .. 1.
inline dq::KnotVector uniformKnots(int k, int n) { return dq::KnotVector::uniform(k, 0.5, 0.2, n); }
inline dq::KnotVector wildKnots(int k, int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t{0.0};
  for (int i = 1; i < n + k; ++i)
    t.push_back(t.back() + (i % 2 ? 1e-3 * (1 + u(rng)) : 0.5 + 0.5 * u(rng)));
  return dq::KnotVector::nonUniform(k, t);
}
inline double minGap(const dq::KnotVector& kv) {
  double g = kv.tMax() - kv.tMin();
  for (int i = 0; i + 1 < kv.numKnots(); ++i)
    if (kv.knot(i + 1) > kv.knot(i)) g = std::min(g, kv.knot(i + 1) - kv.knot(i));
  return g;
}

template <int K, typename E>
std::array<E, K> segmentCtrl(const std::vector<E>& x, int s) {
  std::array<E, K> c;
  for (int j = 0; j < K; ++j) c[j] = x[s + j];
  return c;
}

template <typename G, int K>
dq::SegmentSample<G> evalAt(const dq::KnotVector& kv, const std::array<typename G::Element, K>& c,
                            int s, double t, int derivs = 2,
                            dq::SegmentJacobians<G, K>* jac = nullptr) {
  return dq::segmentEvaluate<G, K>(c, kv.basis<K>(s, t, derivs), derivs, jac);
}

/// The members of a SegmentSample / SegmentJacobians in their order (value, velocity,
/// acceleration).
template <typename Sample>
const auto& sampleValue(const Sample& s) {
  const auto& [v, w, a] = s;
  return v;
}
template <typename Sample>
const auto& sampleVelocity(const Sample& s) {
  const auto& [v, w, a] = s;
  return w;
}
template <typename Sample>
const auto& sampleAcceleration(const Sample& s) {
  const auto& [v, w, a] = s;
  return a;
}

/// Body velocity from the time derivative of the coefficients, independent of exp / log:
/// SO3 omega = 2 vec(q^* q'); SE3 (X^* dX/dt = 1/2 (omega + eps v)) omega = 2 vec(r^* r'),
/// v = 2 vec(r^* d' + d^* r').
template <typename G>
Eigen::VectorXd bodyVelocityFromCoefficientRate(const typename GroupTesting<G>::Element& x,
                                                const Eigen::VectorXd& rate) {
  if constexpr (G::kDof == 3) {
    const Eigen::Quaterniond qd = dq::quatFromCoeffs(Eigen::Vector4d(rate));
    return Eigen::VectorXd(2.0 * (x.conjugate() * qd).vec());
  } else {
    const Eigen::Quaterniond rd = dq::quatFromCoeffs(Eigen::Vector4d(rate.head<4>()));
    const Eigen::Quaterniond dd = dq::quatFromCoeffs(Eigen::Vector4d(rate.tail<4>()));
    const Eigen::Quaterniond a = x.real().conjugate() * rd;
    const Eigen::Vector4d b =
        (x.real().conjugate() * dd).coeffs() + (x.dual().conjugate() * rd).coeffs();
    return Eigen::VectorXd(twist(2.0 * b.head<3>(), 2.0 * a.vec()));
  }
}

/// The tangent error log(a^-1 b) (body frame of a) in double.
template <typename G>
Eigen::VectorXd errorBetween(const typename GroupTesting<G>::Element& a,
                             const typename GroupTesting<G>::Element& b) {
  using D = typename DoubleGroupOf<G>::type;
  return Eigen::VectorXd(D::log(D::between(a, b)));
}

}  // namespace dqpose::test
