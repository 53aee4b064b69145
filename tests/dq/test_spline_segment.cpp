// Cumulative B-spline segments on the groups of dq/lie/ (dq/spline/segment.h), typed over
// {SO3, SE3}: body velocity / acceleration recurrences and control-point Jacobians against
// central differences and ceres::Jet autodiff, orders 2-6, uniform and non-uniform knots
// (spacing ratios up to 1e3), invariances, continuity C^(K-2), constant and sign-flipped control
// points, tiny and near-pi increments, order 2 = the geodesic, the overloads, float / Jet
// instantiations; then what only one group has (SO3 world-frame Jacobians; SE3 = SO3 over dual
// numbers, world-frame helpers, screw polygons, pure translations, zero-pitch screws).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dq/sclerp.h"
#include "dq/slerp.h"
#include "dq/spline/r3_segment.h"
#include "dq/spline/segment.h"
#include "spline_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::CumulativeBasis;
using dq::KnotVector;
using Eigen::Vector3d;
using test::diff4;
using test::errorBetween;
using test::evalAt;
using test::GroupTesting;
using test::minGap;
using test::randomWalk;
using test::sampleAcceleration;
using test::sampleValue;
using test::sampleVelocity;
using test::segmentCtrl;
using test::uniformKnots;
using test::wildKnots;

template <typename G>
class SplineSegmentTest : public ::testing::Test {};

using Groups = ::testing::Types<dq::So3Group<double>, dq::Se3Group<double>>;
TYPED_TEST_SUITE(SplineSegmentTest, Groups, test::GroupNames);

template <typename G>
using Ctrl = std::vector<typename GroupTesting<G>::Element>;

/// Calls f(std::integral_constant<int, K>{}) for K = 2 .. 6.
template <typename F>
void forOrders2To6(F&& f) {
  test::forOrders<2, 6>(f);
}

/// check(K, knots, control points) for K = 2 .. 6 on uniform and on non-uniform knots, with 2K + 2
/// control points of a random walk with rotation steps up to max_angle.
template <typename G, typename Check>
void forOrdersAndKnots(unsigned seed, double max_angle, Check&& check) {
  forOrders2To6([&](auto kc) {
    constexpr int K = decltype(kc)::value;
    std::mt19937_64 rng(seed + K);
    const int n = 2 * K + 2;
    check(kc, uniformKnots(K, n), randomWalk<G>(n, max_angle, 1.0, rng));
    check(kc, wildKnots(K, n, rng), randomWalk<G>(n, max_angle, 1.0, rng));
  });
}

Eigen::Matrix<double, Eigen::Dynamic, 1> coefficientsOf(const Eigen::Quaterniond& q) {
  return q.coeffs();
}
Eigen::Matrix<double, Eigen::Dynamic, 1> coefficientsOf(const dq::DualQuaterniond& x) {
  return x.coeffs();
}

// ---------------------------------------------------------------------------------------
// Time derivatives.

template <typename G, int K>
void derivativesAgainstDifferences(const KnotVector& kv, const Ctrl<G>& x, double tol = 1e-8) {
  const double h = 1e-3 * minGap(kv);
  for (int s = 0; s < kv.numSegments(); ++s) {
    const auto c = segmentCtrl<K>(x, s);
    for (double f : {0.0, 0.37, 0.81, 1.0}) {
      const double t = kv.segmentStart(s) + f * (kv.segmentEnd(s) - kv.segmentStart(s));
      const dq::SegmentSample<G> e = evalAt<G, K>(kv, c, s, t);
      const Eigen::VectorXd rate =
          diff4([&](double y) { return coefficientsOf(sampleValue(evalAt<G, K>(kv, c, s, y, 0))); },
                t, h);
      const Eigen::VectorXd w_fd = test::bodyVelocityFromCoefficientRate<G>(sampleValue(e), rate);
      const Eigen::VectorXd a_fd = diff4(
          [&](double y) { return Eigen::VectorXd(sampleVelocity(evalAt<G, K>(kv, c, s, y, 1))); },
          t, h);
      SCOPED_TRACE(testing::Message()
                   << "K=" << K << " s=" << s << " f=" << f << " uniform=" << kv.isUniform());
      EXPECT_LE(test::relativeError(sampleVelocity(e), w_fd), tol);
      if (K >= 3) {
        EXPECT_LE(test::relativeError(sampleAcceleration(e), a_fd), tol);
      } else {
        EXPECT_LE(sampleAcceleration(e).norm(),
                  1e-12 * std::max(1.0, sampleVelocity(e).squaredNorm()));
      }
      const Eigen::VectorXd cv = coefficientsOf(sampleValue(e));
      EXPECT_NEAR(cv.head(4).norm(), 1.0, 1e-14);
    }
  }
}

TYPED_TEST(SplineSegmentTest, VelocityAndAccelerationMatchDifferences) {
  using G = TypeParam;
  forOrdersAndKnots<G>(20, 1.2, [](auto kc, const KnotVector& kv, const Ctrl<G>& x) {
    derivativesAgainstDifferences<G, decltype(kc)::value>(kv, x);
  });
}

// ---------------------------------------------------------------------------------------
// Jacobians.

/// J_i: perturb control i on the right by exp(y e_a), 4th-order differences in y.
template <typename G, int K>
void jacobiansAgainstDifferences(const CumulativeBasis<K>& b,
                                 const std::array<typename G::Element, K>& c,
                                 const std::string& what, double tol = 1e-9) {
  constexpr int n = G::kDof;
  dq::SegmentJacobians<G, K> J;
  const dq::SegmentSample<G> e0 = dq::segmentEvaluate<G, K>(c, b, 2, &J);
  const auto& [jv, jw, ja] = J;
  const double h = 1e-4;
  for (int i = 0; i < K; ++i) {
    for (int a = 0; a < n; ++a) {
      auto at = [&](double y) {
        std::array<typename G::Element, K> cp = c;
        cp[i] = G::compose(c[i], G::exp(typename G::Tangent(y * G::Tangent::Unit(a))));
        const dq::SegmentSample<G> e = dq::segmentEvaluate<G, K>(cp, b, 2);
        Eigen::VectorXd out(3 * n);
        out << errorBetween<G>(sampleValue(e0), sampleValue(e)), sampleVelocity(e),
            sampleAcceleration(e);
        return out;
      };
      const Eigen::VectorXd d = diff4(at, 0.0, h);
      SCOPED_TRACE(testing::Message() << what << " K=" << K << " control " << i << " axis " << a);
      EXPECT_LE(test::relativeError(jv[i].col(a), d.segment(0, n)), tol);
      EXPECT_LE(test::relativeError(jw[i].col(a), d.segment(n, n)), tol);
      EXPECT_LE(test::relativeError(ja[i].col(a), d.segment(2 * n, n)), tol);
    }
  }
}

TYPED_TEST(SplineSegmentTest, JacobiansMatchCentralDifferences) {
  using G = TypeParam;
  forOrders2To6([](auto kc) {
    constexpr int K = decltype(kc)::value;
    std::mt19937_64 rng(40 + K);
    const int n = 2 * K + 1;
    for (int kind = 0; kind < 2; ++kind) {
      const KnotVector kv = kind == 0 ? uniformKnots(K, n) : wildKnots(K, n, rng);
      const Ctrl<G> x = randomWalk<G>(n, 1.2, 1.0, rng);
      for (int s = 0; s < kv.numSegments(); ++s) {
        for (double f : {0.0, 0.6, 1.0}) {
          const double t = kv.segmentStart(s) + f * (kv.segmentEnd(s) - kv.segmentStart(s));
          jacobiansAgainstDifferences<G, K>(kv.basis<K>(s, t), segmentCtrl<K>(x, s),
                                            kind == 0 ? "uniform" : "non-uniform");
        }
      }
    }
  });
}

/// The analytic Jacobians equal ceres::Jet autodiff of the forward formula to ~1e-12: control
/// point i perturbed by a Jet-seeded exp(delta), one control point at a time (one Jet size, six
/// derivative slots, for both groups).
template <typename G, int K>
void jacobiansAgainstJets() {
  using Jet = test::Jet6;
  using GJ = test::WithScalar<G, Jet>;
  using T = GroupTesting<G>;
  constexpr int n = G::kDof;
  std::mt19937_64 rng(60 + K);
  const KnotVector kv = wildKnots(K, 2 * K, rng);
  const Ctrl<G> x = randomWalk<G>(2 * K, 1.5, 1.5, rng);
  for (int s = 0; s < kv.numSegments(); ++s) {
    const double t = kv.segmentStart(s) + 0.3 * (kv.segmentEnd(s) - kv.segmentStart(s));
    const CumulativeBasis<K> b = kv.basis<K>(s, t);
    const auto c = segmentCtrl<K>(x, s);
    dq::SegmentJacobians<G, K> J;
    const dq::SegmentSample<G> e0 = dq::segmentEvaluate<G, K>(c, b, 2, &J);
    const auto& [jv, jw, ja] = J;
    for (int i = 0; i < K; ++i) {
      std::array<typename GJ::Element, K> cj;
      for (int l = 0; l < K; ++l) cj[l] = T::template cast<Jet>(c[l]);
      typename GJ::Tangent delta;
      for (int a = 0; a < n; ++a) delta[a] = Jet(0.0, a);
      cj[i] = GJ::compose(cj[i], GJ::exp(delta));
      const dq::SegmentSample<GJ> ej = dq::segmentEvaluate<GJ, K>(cj, b, 2);
      const typename GJ::Tangent eps =
          GJ::log(GJ::between(T::template cast<Jet>(sampleValue(e0)), sampleValue(ej)));
      Eigen::MatrixXd dv(n, n), dw(n, n), da(n, n);
      for (int r = 0; r < n; ++r) {
        dv.row(r) = eps[r].v.head(n).transpose();
        dw.row(r) = sampleVelocity(ej)[r].v.head(n).transpose();
        da.row(r) = sampleAcceleration(ej)[r].v.head(n).transpose();
      }
      SCOPED_TRACE(testing::Message() << "K=" << K << " s=" << s << " control " << i);
      EXPECT_LE(test::relativeError(jv[i], dv), 1e-12);
      EXPECT_LE(test::relativeError(jw[i], dw), 1e-12);
      EXPECT_LE(test::relativeError(ja[i], da), 1e-12);
      EXPECT_NEAR(sampleVelocity(ej)[0].a, sampleVelocity(e0)[0],
                  1e-12 * std::max(1.0, sampleVelocity(e0).norm()));
    }
  }
}

TYPED_TEST(SplineSegmentTest, JacobiansMatchJetAutodiff) {
  jacobiansAgainstJets<TypeParam, 3>();
  jacobiansAgainstJets<TypeParam, 4>();
}

/// Moving every control point by the same right increment moves the curve by it:
///   sum_i J_value_i = I, sum_i J_velocity_i = ad(w), sum_i J_acceleration_i = ad(a)
/// (X_i C gives X(t) C and w -> Ad(C^-1) w); a left multiplication L X_i moves X(t) to L X(t)
/// with w and a unchanged.
TYPED_TEST(SplineSegmentTest, InvariancesOfValueDerivativesAndJacobians) {
  using G = TypeParam;
  forOrders2To6([](auto kc) {
    constexpr int K = decltype(kc)::value;
    std::mt19937_64 rng(80 + K);
    const KnotVector kv = wildKnots(K, K, rng);
    const auto c = segmentCtrl<K>(randomWalk<G>(K, 2.0, 2.0, rng), 0);
    const double t = kv.segmentStart(0) + 0.45 * (kv.segmentEnd(0) - kv.segmentStart(0));
    dq::SegmentJacobians<G, K> J;
    const dq::SegmentSample<G> e = evalAt<G, K>(kv, c, 0, t, 2, &J);
    const auto& [jv, jw, ja] = J;
    typename G::Matrix sv = G::Matrix::Zero(), sw = G::Matrix::Zero(), sa = G::Matrix::Zero();
    for (int i = 0; i < K; ++i) {
      sv += jv[i];
      sw += jw[i];
      sa += ja[i];
    }
    EXPECT_LE((sv - G::Matrix::Identity()).cwiseAbs().maxCoeff(), 1e-12) << "K=" << K;
    EXPECT_LE(test::relativeError(sw, G::ad(sampleVelocity(e))), 1e-11) << "K=" << K;
    EXPECT_LE(test::relativeError(sa, G::ad(sampleAcceleration(e))), 1e-11) << "K=" << K;

    const typename G::Element L = GroupTesting<G>::randomElement(rng);
    std::array<typename G::Element, K> cl;
    for (int i = 0; i < K; ++i) cl[i] = G::compose(L, c[i]);
    const dq::SegmentSample<G> el = evalAt<G, K>(kv, cl, 0, t);
    EXPECT_LE(errorBetween<G>(G::compose(L, sampleValue(e)), sampleValue(el)).norm(), 1e-13);
    EXPECT_LE(test::relativeError(sampleVelocity(el), sampleVelocity(e)), 1e-12);
    EXPECT_LE(test::relativeError(sampleAcceleration(el), sampleAcceleration(e)), 1e-12);
  });
}

// ---------------------------------------------------------------------------------------
// Continuity and special control points.

/// C^(K-2) at knots: the pieces meeting at a knot agree in value, velocity (K >= 3) and
/// acceleration (K >= 4); their difference grows like h^(K-1) (doubles K-1 times when h doubles).
template <typename G, int K>
void continuityForOrder(const KnotVector& kv, const Ctrl<G>& x) {
  for (int s = 1; s < kv.numSegments(); ++s) {
    const double tau = kv.segmentStart(s);
    const auto cl = segmentCtrl<K>(x, s - 1), cr = segmentCtrl<K>(x, s);
    const dq::SegmentSample<G> l = evalAt<G, K>(kv, cl, s - 1, tau),
                               r = evalAt<G, K>(kv, cr, s, tau);
    SCOPED_TRACE(testing::Message() << "K=" << K << " knot " << s << " uniform=" << kv.isUniform());
    EXPECT_LE(errorBetween<G>(sampleValue(l), sampleValue(r)).norm(), 1e-13);
    const double wscale = std::max(1.0, sampleVelocity(l).norm());
    const double ascale = std::max(1.0, sampleAcceleration(l).norm());
    const double dw = (sampleVelocity(l) - sampleVelocity(r)).norm();
    const double da = (sampleAcceleration(l) - sampleAcceleration(r)).norm();
    if (K >= 3) {
      EXPECT_LE(dw, 1e-12 * wscale);
    } else {
      EXPECT_GT(dw, 1e-3 * wscale) << "K=2: the velocity jumps";
    }
    if (K >= 4) {
      EXPECT_LE(da, 1e-10 * ascale);
    } else if (K == 3) {
      EXPECT_GT(da, 1e-3 * ascale) << "K=3: the acceleration jumps";
    }
    const double len = std::min(kv.segmentEnd(s) - tau, tau - kv.segmentStart(s - 1));
    auto gap = [&](double h) {
      return errorBetween<G>(sampleValue(evalAt<G, K>(kv, cl, s - 1, tau + h, 0)),
                             sampleValue(evalAt<G, K>(kv, cr, s, tau + h, 0)))
          .norm();
    };
    // The smallest h (from 2 % of the shorter piece, doubling) whose gap is well above rounding.
    double h = 0.02 * len;
    while (gap(h) < 1e-9 && h < 10.0) h *= 2;
    const double g1 = gap(h), g2 = gap(2 * h);
    EXPECT_GT(g1, 1e-9) << "the (K-1)-th derivative must jump";
    EXPECT_NEAR(g2 / g1, std::pow(2.0, K - 1), 0.15 * std::pow(2.0, K - 1))
        << "g1=" << g1 << " g2=" << g2;
  }
}

TYPED_TEST(SplineSegmentTest, ContinuityAcrossKnotsIsCkMinus2) {
  using G = TypeParam;
  forOrdersAndKnots<G>(100, 1.0, [](auto kc, const KnotVector& kv, const Ctrl<G>& x) {
    continuityForOrder<G, decltype(kc)::value>(kv, x);
  });
}

TYPED_TEST(SplineSegmentTest, ConstantControlPointsGiveAConstantValue) {
  using G = TypeParam;
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    const typename G::Element Q = GroupTesting<G>::randomElement(rng);
    std::array<typename G::Element, 4> c;
    for (int i = 0; i < 4; ++i) c[i] = (i % 2) ? G::antipode(Q) : Q;  // signs must not matter
    for (double u : {0.0, 0.3, 1.0}) {
      const CumulativeBasis<4> b = dq::uniformCumulativeBasis<4>(u, 5.0);
      dq::SegmentJacobians<G, 4> J;
      const dq::SegmentSample<G> e = dq::segmentEvaluate<G, 4>(c, b, 2, &J);
      const auto& [jv, jw, ja] = J;
      const double scale = GroupTesting<G>::translationScale(Q);
      EXPECT_TRUE(test::sameElement<G>(sampleValue(e), Q, 1e-15 * scale));
      // Exactly zero on SO3 (vec(q^* q) cancels exactly); on SE3 the increments log(Q^-1 Q) carry
      // the rounding of the dual part Q's r . d = 0 (a few eps |t|).
      const double zero_tol = G::kDof == 3 ? 0.0 : 8 * test::kEps * scale;
      EXPECT_LE(sampleVelocity(e).norm(), zero_tol);
      EXPECT_LE(sampleAcceleration(e).norm(), zero_tol);
      // With all increments zero, J_value_i is the plain basis weight B_i and the velocity
      // Jacobians are the weights B'_i.
      const auto w = dq::basisFromCumulative<4>(b.value);
      const auto w1 = dq::basisFromCumulative<4>(b.d1);
      for (int i = 0; i < 4; ++i) {
        EXPECT_LE((jv[i] - w[i] * G::Matrix::Identity()).cwiseAbs().maxCoeff(), 1e-15 * scale);
        EXPECT_LE((jw[i] - w1[i] * G::Matrix::Identity()).cwiseAbs().maxCoeff(), 1e-14 * scale);
      }
    }
  }
}

TYPED_TEST(SplineSegmentTest, ControlPointSignsDoNotMatter) {
  using G = TypeParam;
  std::mt19937_64 rng(6);
  const auto c = segmentCtrl<5>(randomWalk<G>(5, 2.5, 2.0, rng), 0);
  auto flipped = c;
  flipped[1] = G::antipode(flipped[1]);
  flipped[4] = G::antipode(flipped[4]);
  const CumulativeBasis<5> b = dq::uniformCumulativeBasis<5>(0.7, 3.0);
  dq::SegmentJacobians<G, 5> J, Jf;
  const dq::SegmentSample<G> e = dq::segmentEvaluate<G, 5>(c, b, 2, &J);
  const dq::SegmentSample<G> f = dq::segmentEvaluate<G, 5>(flipped, b, 2, &Jf);
  EXPECT_TRUE(test::sameElement<G>(sampleValue(e), sampleValue(f), 1e-14));
  EXPECT_LE((sampleVelocity(e) - sampleVelocity(f)).norm(), 1e-13);
  EXPECT_LE((sampleAcceleration(e) - sampleAcceleration(f)).norm(), 1e-12);
  const auto& [jv, jw, ja] = J;
  const auto& [fv, fw, fa] = Jf;
  for (int i = 0; i < 5; ++i) {
    EXPECT_LE((jv[i] - fv[i]).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LE((ja[i] - fa[i]).cwiseAbs().maxCoeff(), 1e-11);
  }
  // Flipping the first one flips the result's sign only.
  flipped = c;
  flipped[0] = G::antipode(flipped[0]);
  const dq::SegmentSample<G> g = dq::segmentEvaluate<G, 5>(flipped, b, 2);
  EXPECT_LE((coefficientsOf(sampleValue(g)) + coefficientsOf(sampleValue(e))).cwiseAbs().maxCoeff(),
            1e-15);
}

/// Hard increments: zero, tiny (1e-12, 1e-8, sqrt(eps), 1e-4), moderate, near pi (pi - 1e-3),
/// on SE3 each with zero and O(1) translation.
TYPED_TEST(SplineSegmentTest, TinyAndNearPiIncrements) {
  using G = TypeParam;
  using Jet = test::Jet6;
  using GJ = test::WithScalar<G, Jet>;
  std::mt19937_64 rng(8);
  for (double angle : {0.0, 1e-12, 1e-8, std::sqrt(test::kEps), 1e-4, 0.5, M_PI - 1e-3}) {
    for (double trans : {0.0, 1.0}) {
      if (G::kDof == 3 && trans > 0.0) continue;
      std::array<typename G::Element, 4> c;
      c[0] = GroupTesting<G>::randomElement(rng);
      for (int i = 1; i < 4; ++i) {
        const Eigen::VectorXd step = GroupTesting<G>::randomTangent(rng, 1.0, 1.0);
        typename G::Tangent v = step;
        v.template tail<3>() = angle * test::randomUnit(rng);
        if (G::kDof == 6) v.head(G::kDof - 3) = trans * test::randomUnit(rng);
        c[i] = G::compose(c[i - 1], G::exp(v));
      }
      const KnotVector kv = KnotVector::uniform(4, 0.0, 0.1, 4);
      SCOPED_TRACE(testing::Message() << "angle " << angle << " translation " << trans);
      derivativesAgainstDifferences<G, 4>(kv, Ctrl<G>(c.begin(), c.end()));
      for (double u : {0.0, 0.5, 1.0})
        jacobiansAgainstDifferences<G, 4>(dq::uniformCumulativeBasis<4>(u, 10.0), c, "hard");
      // Jets stay finite through every series branch.
      std::array<typename GJ::Element, 4> cj;
      for (int i = 0; i < 4; ++i) cj[i] = GroupTesting<G>::template cast<Jet>(c[i]);
      typename GJ::Tangent delta;
      for (int a = 0; a < G::kDof; ++a) delta[a] = Jet(0.0, a);
      cj[2] = GJ::compose(cj[2], GJ::exp(delta));
      dq::SegmentJacobians<GJ, 4> Jj;
      const dq::SegmentSample<GJ> ej =
          dq::segmentEvaluate<GJ, 4>(cj, dq::uniformCumulativeBasis<4>(0.5, 10.0), 2, &Jj);
      const auto& [jv, jw, ja] = Jj;
      for (int r = 0; r < G::kDof; ++r) {
        EXPECT_TRUE(std::isfinite(sampleAcceleration(ej)[r].a));
        EXPECT_TRUE(sampleAcceleration(ej)[r].v.allFinite());
        for (int i = 0; i < 4; ++i) EXPECT_TRUE(std::isfinite(ja[i](r, r).a));
      }
    }
  }
}

/// Order 2: the curve is the geodesic between the two control points (SO3: slerp; SE3: the
/// ScLERP screw motion), with constant body velocity log(a^-1 b) / dt.
TYPED_TEST(SplineSegmentTest, OrderTwoIsTheGeodesic) {
  using G = TypeParam;
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 10; ++trial) {
    const typename G::Element a = GroupTesting<G>::randomElement(rng);
    const typename G::Element b_raw =
        G::compose(a, G::exp(GroupTesting<G>::randomTangent(rng, 3.0, 1.0)));
    const typename G::Element b = trial % 2 ? G::antipode(b_raw) : b_raw;  // either sign
    const double dt = 0.5;
    const typename G::Tangent w = G::log(G::between(a, b)) / dt;
    for (double u : {0.0, 0.25, 0.5, 0.9, 1.0}) {
      const dq::SegmentSample<G> e =
          dq::segmentEvaluate<G, 2>({a, b}, dq::uniformCumulativeBasis<2>(u, 1 / dt));
      typename G::Element ref;
      if constexpr (G::kDof == 3) {
        ref = dq::slerp(a, b, u);
      } else {
        ref = dq::sclerp(a, b, u);
      }
      EXPECT_TRUE(test::sameElement<G>(sampleValue(e), ref, 1e-14)) << u;
      EXPECT_LE((sampleVelocity(e) - w).norm(), 1e-14 / dt) << u;
      EXPECT_EQ(sampleAcceleration(e).norm(), 0.0);
    }
  }
}

TYPED_TEST(SplineSegmentTest, RequestedOutputsOnlyAndOverloadsAgree) {
  using G = TypeParam;
  std::mt19937_64 rng(10);
  const auto c = segmentCtrl<4>(randomWalk<G>(4, 1.0, 1.0, rng), 0);
  const CumulativeBasis<4> b = dq::uniformCumulativeBasis<4>(0.35, 4.0);
  dq::SegmentJacobians<G, 4> J2, J0, J1;
  const dq::SegmentSample<G> e2 = dq::segmentEvaluate<G, 4>(c, b, 2, &J2);
  const dq::SegmentSample<G> e0 = dq::segmentEvaluate<G, 4>(c, b, 0, &J0);
  const dq::SegmentSample<G> e1 = dq::segmentEvaluate<G, 4>(c, b, 1, &J1);
  const dq::SegmentSample<G> en = dq::segmentEvaluate<G, 4>(c, b, 2);
  EXPECT_EQ(coefficientsOf(sampleValue(e0)), coefficientsOf(sampleValue(e2)));
  EXPECT_EQ(coefficientsOf(sampleValue(en)), coefficientsOf(sampleValue(e2)));
  EXPECT_EQ(sampleAcceleration(en), sampleAcceleration(e2));
  EXPECT_EQ(sampleVelocity(e0).norm(), 0.0);
  EXPECT_EQ(sampleVelocity(e1), sampleVelocity(e2));
  EXPECT_EQ(sampleAcceleration(e1).norm(), 0.0);
  const auto& [v2, w2, a2] = J2;
  const auto& [v0, w0, a0] = J0;
  const auto& [v1, w1, a1] = J1;
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(v0[i], v2[i]);
    EXPECT_EQ(w1[i], w2[i]);
    EXPECT_EQ(w0[i].norm(), 0.0);
    EXPECT_EQ(a1[i].norm(), 0.0);
  }
  // Ceres-style parameter blocks (Group::fromParameters).
  std::array<Eigen::Matrix<double, G::kParameters, 1>, 4> blocks;
  const double* ptrs[4];
  for (int i = 0; i < 4; ++i) {
    blocks[i] = coefficientsOf(c[i]);
    ptrs[i] = blocks[i].data();
  }
  dq::SegmentJacobians<G, 4> Jp;
  const dq::SegmentSample<G> ep = dq::segmentEvaluate<G, 4>(ptrs, b, 2, &Jp);
  EXPECT_EQ(coefficientsOf(sampleValue(ep)), coefficientsOf(sampleValue(e2)));
  EXPECT_EQ(sampleAcceleration(ep), sampleAcceleration(e2));
  EXPECT_EQ(sampleAcceleration(Jp)[3], a2[3]);
  EXPECT_EQ(sampleVelocity(dq::segmentEvaluate<G, 4>(ptrs, b, 1)), sampleVelocity(e1));
  // From precomputed increments.
  const auto d = dq::segmentIncrements<G, 4>(c);
  for (int j = 0; j < 3; ++j)
    EXPECT_LE((Eigen::VectorXd(d[j]) - errorBetween<G>(c[j], c[j + 1])).norm(), 4e-15);
  EXPECT_EQ(sampleAcceleration(dq::segmentEvaluate<G, 4>(c[0], d, b, 2)), sampleAcceleration(e2));
}

TYPED_TEST(SplineSegmentTest, FloatAndJetInstantiationsAgreeWithDouble) {
  using G = TypeParam;
  using Jet = ceres::Jet<double, 2>;
  using GF = test::WithScalar<G, float>;
  using GJ = test::WithScalar<G, Jet>;
  using T = GroupTesting<G>;
  std::mt19937_64 rng(13);
  const auto c = segmentCtrl<4>(randomWalk<G>(4, 1.0, 1.0, rng), 0);
  const CumulativeBasis<4> b = dq::uniformCumulativeBasis<4>(0.42, 5.0);
  dq::SegmentJacobians<G, 4> J;
  const dq::SegmentSample<G> e = dq::segmentEvaluate<G, 4>(c, b, 2, &J);
  std::array<typename GF::Element, 4> cf;
  std::array<typename GJ::Element, 4> cj;
  for (int i = 0; i < 4; ++i) {
    cf[i] = T::template cast<float>(c[i]);
    cj[i] = T::template cast<Jet>(c[i]);
  }
  dq::SegmentJacobians<GF, 4> Jf;
  const dq::SegmentSample<GF> ef = dq::segmentEvaluate<GF, 4>(cf, b, 2, &Jf);
  EXPECT_LE(errorBetween<G>(T::toDouble(sampleValue(ef)), sampleValue(e)).norm(), 2e-6);
  EXPECT_LE(test::relativeError(test::valuesOf(sampleVelocity(ef)), sampleVelocity(e)), 2e-5);
  EXPECT_LE(test::relativeError(test::valuesOf(sampleAcceleration(ef)), sampleAcceleration(e)),
            2e-5);
  for (int i = 0; i < 4; ++i)
    EXPECT_LE(
        test::relativeError(test::valuesOf(sampleAcceleration(Jf)[i]), sampleAcceleration(J)[i]),
        2e-5);
  dq::SegmentJacobians<GJ, 4> Jj;
  const dq::SegmentSample<GJ> ej = dq::segmentEvaluate<GJ, 4>(cj, b, 2, &Jj);
  const double scale = std::max(1.0, sampleAcceleration(e).norm());
  for (int r = 0; r < G::kDof; ++r) {
    EXPECT_NEAR(sampleAcceleration(ej)[r].a, sampleAcceleration(e)[r], 1e-13 * scale);
    EXPECT_EQ(sampleAcceleration(ej)[r].v.norm(), 0.0);
  }
  EXPECT_NEAR(sampleVelocity(Jj)[1](0, 2).a, sampleVelocity(J)[1](0, 2),
              1e-13 * std::max(1.0, sampleVelocity(J)[1].norm()));
}

// ---------------------------------------------------------------------------------------
// SO3 only.

using So3 = dq::So3Group<double>;
using Se3 = dq::Se3Group<double>;
using dq::DualQuaterniond;
using Eigen::Quaterniond;
using test::Vector6d;

TEST(So3Segment, WorldFrameOutputsAndJacobians) {
  std::mt19937_64 rng(12);
  const auto c = segmentCtrl<4>(randomWalk<So3>(4, 1.3, 0.0, rng), 0);
  const CumulativeBasis<4> b = dq::uniformCumulativeBasis<4>(0.6, 2.0);
  dq::So3Jacobians<4, double> J;
  const dq::So3Sample<double> e = dq::segmentEvaluate<So3, 4>(c, b, 2, &J);
  EXPECT_LE((e.angularVelocityWorld() - e.rotation.toRotationMatrix() * e.angular_velocity).norm(),
            1e-14);
  const dq::So3Jacobians<4, double> W = dq::so3JacobiansToWorld<4, double>(e, J);
  for (int i = 0; i < 4; ++i) {
    auto at = [&](const Eigen::VectorXd& d) {
      auto cp = c;
      cp[i] = c[i] * dq::quatExp(Vector3d(d));
      const dq::So3Sample<double> x = dq::segmentEvaluate<So3, 4>(cp, b, 2);
      Eigen::VectorXd out(9);
      out << dq::quatLog(Quaterniond(x.rotation * e.rotation.conjugate())),
          x.angularVelocityWorld(), x.angularAccelerationWorld();
      return out;
    };
    const Eigen::MatrixXd D = test::centralDiff(at, Eigen::VectorXd::Zero(3), 1e-6);
    EXPECT_LE(test::relativeError(W.rotation[i], D.topRows(3)), 1e-8) << i;
    EXPECT_LE(test::relativeError(W.angular_velocity[i], D.middleRows(3, 3)), 1e-8) << i;
    EXPECT_LE(test::relativeError(W.angular_acceleration[i], D.bottomRows(3)), 1e-8) << i;
  }
}

// ---------------------------------------------------------------------------------------
// SE3 only.

/// A unit dual quaternion r + eps d is a unit quaternion over the dual numbers (coefficients
/// r_k + eps d_k); the SO3 exp / log / adjoint / Jacobians extended to dual numbers are the SE3
/// ones (the transfer principle), so the SO3 spline code run on ceres::Jet<double, 1> (a dual
/// number) must give the SE3 pose, twist omega + eps v, and the Jacobians' dual form A + eps B.
template <int K>
void equalsSo3SplineOverDualNumbers(const KnotVector& kv, const std::vector<DualQuaterniond>& x) {
  using Dual = ceres::Jet<double, 1>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  for (int s = 0; s < kv.numSegments(); ++s) {
    const auto c = segmentCtrl<K>(x, s);
    std::array<dq::Quaternion<Dual>, K> cd;
    for (int i = 0; i < K; ++i) {
      cd[i] = dq::quatFromXyzw(Dual(c[i].real().x(), 0), Dual(c[i].real().y(), 0),
                               Dual(c[i].real().z(), 0), Dual(c[i].real().w(), 0));
      for (int a = 0; a < 4; ++a) cd[i].coeffs()[a].v[0] = c[i].dual().coeffs()[a];
    }
    for (double f : {0.0, 0.4, 1.0}) {
      const double t = kv.segmentStart(s) + f * (kv.segmentEnd(s) - kv.segmentStart(s));
      const CumulativeBasis<K> b = kv.basis<K>(s, t);
      dq::So3Jacobians<K, Dual> Jd;
      const dq::So3Sample<Dual> ed = dq::segmentEvaluate<dq::So3Group<Dual>, K>(cd, b, 2, &Jd);
      dq::Se3Jacobians<K, double> J;
      const dq::Se3Sample<double> e = dq::segmentEvaluate<Se3, K>(c, b, 2, &J);
      SCOPED_TRACE(testing::Message() << "K=" << K << " s=" << s << " f=" << f);
      Eigen::Matrix<double, 8, 1> pose;
      for (int a = 0; a < 4; ++a) {
        pose[a] = ed.rotation.coeffs()[a].a;
        pose[4 + a] = ed.rotation.coeffs()[a].v[0];
      }
      const double scale = std::max(1.0, e.pose.translation().norm());
      EXPECT_LE((pose - e.pose.coeffs()).cwiseAbs().maxCoeff(), 1e-14 * scale);
      Vector6d tw, rate;
      for (int a = 0; a < 3; ++a) {
        tw[a] = ed.angular_velocity[a].v[0];
        tw[3 + a] = ed.angular_velocity[a].a;
        rate[a] = ed.angular_acceleration[a].v[0];
        rate[3 + a] = ed.angular_acceleration[a].a;
      }
      EXPECT_LE(test::relativeError(e.twist, tw), 1e-13);
      EXPECT_LE(test::relativeError(e.twist_rate, rate), 1e-13);
      for (int i = 0; i < K; ++i) {
        auto toSix = [](const dq::Matrix3<Dual>& m) {
          Matrix6d out = Matrix6d::Zero();
          for (int r = 0; r < 3; ++r)
            for (int q = 0; q < 3; ++q) {
              out(r, q) = out(r + 3, q + 3) = m(r, q).a;
              out(r, q + 3) = m(r, q).v[0];
            }
          return out;
        };
        EXPECT_LE(test::relativeError(J.pose[i], toSix(Jd.rotation[i])), 1e-13) << i;
        EXPECT_LE(test::relativeError(J.twist[i], toSix(Jd.angular_velocity[i])), 1e-13) << i;
        EXPECT_LE(test::relativeError(J.twist_rate[i], toSix(Jd.angular_acceleration[i])), 1e-12)
            << i;
      }
    }
  }
}

TEST(Se3Segment, EqualsTheSo3SplineOverDualNumbers) {
  std::mt19937_64 rng(2);
  equalsSo3SplineOverDualNumbers<2>(wildKnots(2, 5, rng), randomWalk<Se3>(5, 2.0, 2.0, rng));
  equalsSo3SplineOverDualNumbers<4>(uniformKnots(4, 7), randomWalk<Se3>(7, 2.0, 2.0, rng));
  equalsSo3SplineOverDualNumbers<5>(wildKnots(5, 8, rng), randomWalk<Se3>(8, 1.0, 3.0, rng));
}

TEST(Se3Segment, WorldFrameHelpersMatchDifferences) {
  std::mt19937_64 rng(14);
  const auto c = segmentCtrl<4>(randomWalk<Se3>(4, 1.3, 2.0, rng), 0);
  const KnotVector kv = KnotVector::uniform(4, 0.0, 0.5, 4);
  const double h = 1e-3;
  for (double t : {0.0, 0.17, 0.5}) {
    const dq::Se3Sample<double> e = evalAt<Se3, 4>(kv, c, 0, t);
    auto position = [&](double y) {
      return Eigen::VectorXd(evalAt<Se3, 4>(kv, c, 0, y, 0).pose.translation());
    };
    auto velocity = [&](double y) {
      return Eigen::VectorXd(evalAt<Se3, 4>(kv, c, 0, y, 1).linearVelocityWorld());
    };
    auto omega_w = [&](double y) {
      return Eigen::VectorXd(evalAt<Se3, 4>(kv, c, 0, y, 1).angularVelocityWorld());
    };
    EXPECT_LE(test::relativeError(e.linearVelocityWorld(), diff4(position, t, h)), 1e-9);
    EXPECT_LE(test::relativeError(e.linearAccelerationWorld(), diff4(velocity, t, h)), 1e-9);
    EXPECT_LE(test::relativeError(e.angularAccelerationWorld(), diff4(omega_w, t, h)), 1e-9);
    EXPECT_LE(
        test::relativeError(e.angularVelocityWorld(), e.pose.rotationMatrix() * e.twist.tail<3>()),
        4 * test::kEps);
    EXPECT_LE(test::relativeError(e.linearAccelerationBody(), e.pose.rotationMatrix().transpose() *
                                                                  e.linearAccelerationWorld()),
              16 * test::kEps);
    // Spatial twist: (dX/dt X^-1)^vee = [dp/dt - omega_w x p; omega_w].
    const Vector3d p = e.pose.translation(), ww = e.angularVelocityWorld();
    const Vector6d spatial = test::twist(e.linearVelocityWorld() - ww.cross(p), ww);
    EXPECT_LE(test::relativeError(e.spatialTwist(), spatial), 16 * test::kEps);
  }
}

/// Control points on one screw, X_i = X_0 exp(i xi): with uniform knots the curve is the screw
/// motion X_0 exp(g(t) xi), g(t) = (t - t*_0) / dt (t*_0 the Greville abscissa of X_0), with
/// constant body twist xi / dt and zero rate; with any knots it stays on the screw (twist and rate
/// parallel to xi).
template <int K>
void screwForOrder(const Vector6d& xi, std::mt19937_64& rng) {
  const int n = K + 3;
  const DualQuaterniond x0 = test::randomPose(rng, 3.0);
  std::vector<DualQuaterniond> x;
  for (int i = 0; i < n; ++i) {
    const DualQuaterniond xi_i = x0 * DualQuaterniond::exp(Vector6d(i * xi));
    x.push_back(i % 3 == 1 ? -xi_i : xi_i);  // signs must not matter
  }
  const double dt = 0.25;
  const KnotVector kv = KnotVector::uniform(K, 1.0, dt, n);
  double greville0 = 0.0;
  for (int l = 1; l <= K - 1; ++l) greville0 += kv.knot(l);
  greville0 /= (K - 1);
  const double scale = std::max(1.0, xi.norm()) / dt;
  for (int r = 0; r <= 40; ++r) {
    const double t = kv.tMin() + (kv.tMax() - kv.tMin()) * r / 40.0;
    const int s = kv.segment(t);
    const dq::Se3Sample<double> e = evalAt<Se3, K>(kv, segmentCtrl<K>(x, s), s, t);
    SCOPED_TRACE(testing::Message()
                 << "K=" << K << " t=" << t << " |omega|=" << xi.tail<3>().norm());
    const dq::DualQuaternion<long double> ref =
        x0.cast<long double>() *
        dq::DualQuaternion<long double>::exp(static_cast<long double>((t - greville0) / dt) *
                                             xi.cast<long double>());
    EXPECT_LE(test::poseErrorL(e.pose, test::PoseL{ref.rotationMatrix(), ref.translation()}),
              1e-13);
    EXPECT_LE((e.twist - xi / dt).norm(), 1e-13 * scale);
    EXPECT_LE(e.twist_rate.norm(), 1e-12 * scale);
  }
  // Non-uniform knots: the curve stays on the screw, X(t) = X_s exp((sum_j lambda_j(t)) xi).
  const KnotVector kw = wildKnots(K, n, rng);
  const Vector6d dir = xi.normalized();
  for (int r = 0; r <= 40; ++r) {
    const double t = kw.tMin() + (kw.tMax() - kw.tMin()) * r / 40.0;
    const int s = kw.segment(t);
    const dq::Se3Sample<double> e = evalAt<Se3, K>(kw, segmentCtrl<K>(x, s), s, t);
    double g = s;
    for (int j = 1; j < K; ++j) g += kw.basis<K>(s, t, 0).value[j];
    const dq::DualQuaternion<long double> ref =
        x0.cast<long double>() *
        dq::DualQuaternion<long double>::exp(static_cast<long double>(g) * xi.cast<long double>());
    EXPECT_LE(test::poseErrorL(e.pose, test::PoseL{ref.rotationMatrix(), ref.translation()}),
              1e-13);
    EXPECT_LE((e.twist - e.twist.dot(dir) * dir).norm(), 1e-12 * std::max(1.0, e.twist.norm()));
    EXPECT_LE((e.twist_rate - e.twist_rate.dot(dir) * dir).norm(),
              1e-11 * std::max(1.0, e.twist_rate.norm()));
  }
}

TEST(Se3Segment, ScrewControlPolygonGivesConstantTwistMotion) {
  std::mt19937_64 rng(3);
  for (const Vector6d& xi :
       {test::twist(Vector3d(0.4, -0.3, 1.1), Vector3d(0.2, 0.5, -0.3)),
        test::twist(Vector3d(2.0, 0.0, -1.0), (M_PI - 0.02) * Vector3d(0.6, 0.0, 0.8)),
        test::twist(Vector3d(1.0, 2.0, 3.0), Vector3d::Zero()),
        test::twist(Vector3d(-0.5, 0.2, 0.1), 1e-9 * Vector3d(1, 0, 0))}) {
    forOrders2To6([&](auto kc) { screwForOrder<decltype(kc)::value>(xi, rng); });
  }
}

/// Pure translations (one fixed rotation R0): the curve is (R0, the R3 B-spline of the positions),
/// twist [R0^T velocity; 0], rate [R0^T acceleration; 0].
TEST(Se3Segment, PureTranslationsFollowTheR3Spline) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0.0, 2.0);
  for (int kind = 0; kind < 2; ++kind) {
    const Quaterniond r0 = kind == 0 ? dq::quatIdentity<double>() : test::randomQuat(rng);
    std::array<DualQuaterniond, 5> c;
    std::array<Vector3d, 5> p;
    for (int i = 0; i < 5; ++i) {
      p[i] = Vector3d(g(rng), g(rng), g(rng));
      c[i] = DualQuaterniond::fromRotationTranslation(r0, p[i]);
      if (i == 2) c[i] = -c[i];
    }
    const KnotVector kv = wildKnots(5, 5, rng);
    for (double f : {0.0, 0.3, 0.7, 1.0}) {
      const double t = kv.segmentStart(0) + f * (kv.segmentEnd(0) - kv.segmentStart(0));
      const CumulativeBasis<5> b = kv.basis<5>(0, t);
      const dq::Se3Sample<double> e = dq::segmentEvaluate<Se3, 5>(c, b);
      const dq::R3Sample<double> ref = dq::r3SegmentEvaluate<5, double>(p, b);
      EXPECT_LE((e.pose.translation() - ref.position).norm(), 1e-14 * 10);
      EXPECT_TRUE(test::sameRotation(e.pose.real(), r0, 1e-15));
      EXPECT_LE(test::relativeError(e.linearVelocityWorld(), ref.velocity), 1e-14);
      EXPECT_LE(test::relativeError(e.linearAccelerationWorld(), ref.acceleration), 1e-13);
      EXPECT_EQ(e.twist.tail<3>().norm(), 0.0) << "no rotation at all";
      EXPECT_EQ(e.twist_rate.tail<3>().norm(), 0.0);
    }
  }
}

/// Zero-pitch screws about one offset axis (line through c with direction l), unequal angle
/// steps: the body origin moves on the circle about the axis, the axis points stay fixed.
TEST(Se3Segment, ZeroPitchScrewAboutOffsetAxisFollowsTheCircle) {
  const Vector3d l = Vector3d(-0.3, 1.0, 0.4).normalized();
  const Vector3d cpt(1.5, 0.5, -2.0);
  const DualQuaterniond to_c = DualQuaterniond::fromTranslation(cpt);
  const Vector3d centre = cpt - cpt.dot(l) * l;  // circle centre of the origin's path
  const std::vector<double> angles{0.0, 0.4, 1.7, 2.1, 4.0, 4.3, 6.5, 7.0};
  std::vector<DualQuaterniond> x;
  for (double a : angles)
    x.push_back(to_c * DualQuaterniond::fromRotation(dq::quatExp(Vector3d(a * l))) *
                to_c.inverse());
  const KnotVector kv = KnotVector::uniform(4, 0.0, 0.3, static_cast<int>(x.size()));
  double prev_angle = -1.0;
  for (int r = 0; r <= 100; ++r) {
    const double t = kv.tMin() + (kv.tMax() - kv.tMin()) * r / 100.0;
    const int s = kv.segment(t);
    const dq::Se3Sample<double> e = evalAt<Se3, 4>(kv, segmentCtrl<4>(x, s), s, t);
    const Vector3d p = e.pose.translation();
    EXPECT_NEAR((p - centre).norm(), centre.norm(), 64 * test::kEps) << t;
    EXPECT_NEAR(p.dot(l), 0.0, 64 * test::kEps) << t;
    EXPECT_LE((e.pose.transformPoint(cpt) - cpt).norm(), 64 * test::kEps) << t;
    // The spatial twist of a pure rotation about the line is [c x omega_w; omega_w], omega_w || l.
    const Vector6d sp = e.spatialTwist();
    EXPECT_LE((sp.tail<3>() - sp.tail<3>().dot(l) * l).norm(), 1e-12);
    EXPECT_LE((sp.head<3>() - cpt.cross(Vector3d(sp.tail<3>()))).norm(), 1e-12);
    // The rotation angle about l grows monotonically (the control angles increase).
    const Vector3d u = -centre, v = p - centre;
    double ang = std::atan2(l.dot(u.cross(v)), u.dot(v));
    if (prev_angle >= 0.0)
      while (ang < prev_angle - 1e-12) ang += 2 * M_PI;
    EXPECT_GE(ang, prev_angle - 1e-12);
    prev_angle = ang;
  }
}

}  // namespace
