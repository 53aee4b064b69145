// Interpolating B-splines (dq/spline/interpolate.h): the one Newton solve on {SO3, SE3} (typed:
// exact passage through keyframes, 1e-12 rad and m, for orders 2..8 and uniform / jittered /
// 1e3-ratio spacing with sign flips, constant-velocity motion with steps near pi reproduced
// everywhere, varying motion near pi, two keyframes = the geodesic, 10k keyframes, float,
// options and bad input); the knots, end conditions and R3 solve; the split pose spline; and
// what only the coupled SE3 solve has (R3 / SO3 interpolants as special cases, zero-pitch
// screws, large translations, non-unit keyframes).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "dq/sclerp.h"
#include "dq/slerp.h"
#include "dq/spline/interpolate.h"
#include "spline_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using dq::KnotVector;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using test::GroupTesting;
using test::sampleValue;
using test::sampleVelocity;
using test::Vector6d;

using So3 = dq::So3Group<double>;
using Se3 = dq::Se3Group<double>;

template <typename G>
class SplineInterpolateTest : public ::testing::Test {};

using Groups = ::testing::Types<So3, Se3>;
TYPED_TEST_SUITE(SplineInterpolateTest, Groups, test::GroupNames);

template <typename G>
using Elements = std::vector<typename G::Element>;
template <typename G>
using SplineOf = dq::SplineOn<G>;

template <typename G>
SplineOf<G> interpolate(int k, const std::vector<double>& t, const Elements<G>& x,
                        const dq::InterpolationOptions& options = {},
                        dq::InterpolationReport* report = nullptr) {
  return dq::interpolateSpline<G>(k, t, x, options, report);
}

/// Smooth body velocity (twist [v; omega] on SE3, omega on SO3), the angular part scaled by
/// `speed`.
template <typename G>
typename G::Tangent velocityAt(double t, double speed) {
  const Vector3d w(std::sin(1.3 * t), 0.7 * std::cos(0.9 * t + 1.0), 0.5 + 0.4 * std::sin(2.1 * t));
  const Vector3d v(1.0 + 0.5 * std::sin(0.8 * t), 0.3 * std::cos(1.7 * t), 0.2 * std::sin(0.5 * t));
  if constexpr (G::kDof == 3) {
    return speed * w;
  } else {
    return test::twist(v, speed * w);
  }
}

/// Keyframes of the motion dX/dt = X velocityAt(t)^, integrated finely (midpoint rule).
template <typename G>
Elements<G> integrate(const std::vector<double>& times, double speed) {
  const Quaterniond q0 = dq::quatFromXyzw(0.1, -0.3, 0.2, 0.9).normalized();
  typename G::Element x;
  if constexpr (G::kDof == 3) {
    x = q0;
  } else {
    x = DualQuaterniond::fromRotationTranslation(q0, Vector3d(0.5, -1.0, 2.0));
  }
  Elements<G> out;
  double t = times.front();
  for (double target : times) {
    while (t < target) {
      const double h = std::min(2e-4, target - t);
      x = G::compose(x, G::exp(typename G::Tangent(h * velocityAt<G>(t + 0.5 * h, speed))))
              .normalized();
      t += h;
    }
    out.push_back(x);
  }
  return out;
}

enum class Spacing { kUniform, kJitter, kWild };

std::vector<double> keyframeTimes(int n, Spacing spacing, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t{0.25};
  for (int i = 1; i < n; ++i) {
    double h = 0.05;
    if (spacing == Spacing::kJitter) h = 0.05 * (0.6 + 0.8 * u(rng));
    if (spacing == Spacing::kWild) h = (u(rng) < 0.5) ? 5e-4 : 0.5;  // ratio 1e3
    t.push_back(t.back() + h);
  }
  return t;
}

template <typename G>
Elements<G> withSignFlips(Elements<G> x) {
  for (std::size_t i = 0; i < x.size(); ++i)
    if (i % 3 == 1) x[i] = G::antipode(x[i]);
  return x;
}

struct KeyframeErrors {
  double rotation = 0.0;  // rad
  double position = 0.0;  // m (SE3)
};

template <typename G>
KeyframeErrors keyframeErrors(const SplineOf<G>& s, const std::vector<double>& t,
                              const Elements<G>& x) {
  KeyframeErrors e;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const typename G::Element p = s.value(t[i]);
    if constexpr (G::kDof == 3) {
      e.rotation = std::max(e.rotation, static_cast<double>(test::angleBetween(p, x[i])));
    } else {
      e.rotation =
          std::max(e.rotation, static_cast<double>(test::angleBetween(p.real(), x[i].real())));
      e.position = std::max(e.position, (p.translation() - x[i].translation()).norm());
    }
  }
  return e;
}

// ---------------------------------------------------------------------------------------

TYPED_TEST(SplineInterpolateTest, PassesThroughKeyframesWithSignFlips) {
  using G = TypeParam;
  std::mt19937_64 rng(6);
  for (Spacing sp : {Spacing::kUniform, Spacing::kJitter, Spacing::kWild}) {
    const std::vector<double> t = keyframeTimes(80, sp, rng);
    for (double speed : {1.0, 15.0}) {  // up to ~1.4 rad between uniform keyframes
      if (sp == Spacing::kWild && speed > 1.0) continue;  // 0.5 s gaps at 15x would alias
      const Elements<G> x = withSignFlips<G>(integrate<G>(t, speed));
      for (int k = 2; k <= 8; ++k) {
        dq::InterpolationReport report;
        const SplineOf<G> s = interpolate<G>(k, t, x, {}, &report);
        SCOPED_TRACE(testing::Message()
                     << "k=" << k << " spacing " << static_cast<int>(sp) << " speed " << speed);
        EXPECT_EQ(s.order(), k);
        EXPECT_TRUE(s.knots() == dq::interpolationKnots(k, t));
        EXPECT_TRUE(report.converged);
        EXPECT_LE(report.iterations, 8);
        if (k > 2) {
          EXPECT_GE(report.iterations, 1);
        }
        const KeyframeErrors e = keyframeErrors<G>(s, t, x);
        EXPECT_LE(e.rotation, 1e-12);
        EXPECT_LE(e.position, 1e-12);
        EXPECT_LE(report.max_rotation_error, 1e-13);
        if constexpr (G::kDof == 6) {
          EXPECT_LE(report.max_position_error, 1e-12);
          // Both are rounding-level numbers from different evaluation orders: agree to a few
          // ulp of the largest keyframe position.
          double scale = 1.0;
          for (const DualQuaterniond& xi : x) scale = std::max(scale, xi.translation().norm());
          EXPECT_NEAR(report.max_position_error, e.position,
                      8 * std::numeric_limits<double>::epsilon() * scale);
        }
      }
    }
  }
}

/// A constant body velocity with 179 degrees of rotation per keyframe step (and on SE3 a slide;
/// alternating signs): the interpolant is that geodesic (screw) motion itself, everywhere
/// between the keyframes, for every order.
TYPED_TEST(SplineInterpolateTest, ConstantVelocityWithStepsNearPiIsReproducedEverywhere) {
  using G = TypeParam;
  const double step = M_PI - 0.02, dt = 0.1;
  const Vector3d axis = Vector3d(1, 2, -0.5).normalized();
  typename G::Tangent xi;
  xi.template tail<3>() = step * axis;
  if constexpr (G::kDof == 6) xi.template head<3>() = Vector3d(0.7, -0.4, 1.2);
  const Quaterniond r0 = dq::quatFromXyzw(0.3, 0.1, -0.2, 0.9).normalized();
  typename G::Element x0;
  if constexpr (G::kDof == 3) {
    x0 = r0;
  } else {
    x0 = DualQuaterniond::fromRotationTranslation(r0, Vector3d(1, 2, 3));
  }
  std::vector<double> t;
  Elements<G> x;
  for (int i = 0; i < 30; ++i) {
    t.push_back(dt * i);
    const typename G::Element xi_i = G::compose(x0, G::exp(typename G::Tangent(i * xi)));
    x.push_back(i % 2 ? G::antipode(xi_i) : xi_i);
  }
  using L = test::WithScalar<G, long double>;
  for (int k = 2; k <= 8; ++k) {
    dq::InterpolationReport report;
    const SplineOf<G> s = interpolate<G>(k, t, x, {}, &report);
    SCOPED_TRACE(testing::Message() << "k=" << k);
    EXPECT_TRUE(report.converged);
    const KeyframeErrors e = keyframeErrors<G>(s, t, x);
    EXPECT_LE(e.rotation, 1e-12);
    EXPECT_LE(e.position, 1e-12);
    for (int r = 0; r <= 290; ++r) {
      const double tr = 0.01 * r;
      typename L::Element ref;
      if constexpr (G::kDof == 3) {
        ref = L::compose(dq::quatCast<long double>(x0),
                         L::exp(typename L::Tangent(static_cast<long double>(tr / dt) *
                                                    xi.template cast<long double>())));
      } else {
        ref = x0.template cast<long double>() *
              L::exp(typename L::Tangent(static_cast<long double>(tr / dt) *
                                         xi.template cast<long double>()));
      }
      const dq::SegmentSample<G> es = s.evaluate(tr);
      if constexpr (G::kDof == 3) {
        ASSERT_LE(test::angleBetween(dq::quatCast<long double>(sampleValue(es)), ref), 1e-11L)
            << tr;
      } else {
        ASSERT_LE(
            test::poseErrorL(sampleValue(es), test::PoseL{ref.rotationMatrix(), ref.translation()}),
            1e-11)
            << tr;
      }
      ASSERT_LE((sampleVelocity(es) - xi / dt).norm(), 1e-8) << tr;
    }
  }
}

/// Keyframes 170 .. 179 degrees apart with a slowly turning axis and varying speed (and slides).
TYPED_TEST(SplineInterpolateTest, KeyframesNearlyPiApartVaryingMotion) {
  using G = TypeParam;
  std::vector<double> t;
  Elements<G> x;
  typename G::Element p = G::identity();
  for (int i = 0; i < 40; ++i) {
    t.push_back(0.05 * i);
    x.push_back(i % 3 == 2 ? G::antipode(p) : p);
    const double angle = M_PI - 0.02 - 0.15 * (0.5 + 0.5 * std::sin(0.3 * i));
    typename G::Tangent step;
    step.template tail<3>() =
        angle * Vector3d(std::cos(0.05 * i), std::sin(0.05 * i), 0.3).normalized();
    if constexpr (G::kDof == 6)
      step.template head<3>() = Vector3d(0.3 * std::cos(0.2 * i), 0.1, 0.2 * std::sin(0.1 * i));
    p = G::compose(p, G::exp(step));
  }
  for (int k = 2; k <= 6; ++k) {
    dq::InterpolationReport report;
    const SplineOf<G> s = interpolate<G>(k, t, x, {}, &report);
    SCOPED_TRACE(testing::Message() << "k=" << k);
    EXPECT_TRUE(report.converged) << report.max_rotation_error;
    const KeyframeErrors e = keyframeErrors<G>(s, t, x);
    EXPECT_LE(e.rotation, 1e-12);
    EXPECT_LE(e.position, 1e-12);
    // The curve takes the short way: about half the step at the segment middle.
    for (std::size_t i = 0; i + 1 < t.size(); ++i) {
      const typename G::Element mid = s.value(0.5 * (t[i] + t[i + 1]));
      EXPECT_LE(GroupTesting<G>::distance(mid, x[i]), 0.5 * M_PI + 0.2) << i;
      EXPECT_LE(GroupTesting<G>::distance(mid, x[i + 1]), 0.5 * M_PI + 0.2) << i;
    }
  }
}

/// Two keyframes: every order gives the geodesic (SO3: slerp; SE3: ScLERP) between them.
TYPED_TEST(SplineInterpolateTest, TwoKeyframesGiveTheGeodesic) {
  using G = TypeParam;
  std::mt19937_64 rng(7);
  const std::vector<double> t{1.0, 1.5};
  for (int trial = 0; trial < 3; ++trial) {
    const typename G::Element a = GroupTesting<G>::randomElement(rng);
    const typename G::Element b =
        G::compose(a, G::exp(GroupTesting<G>::randomTangent(rng, 2.5, 1.0)));
    const Elements<G> x{a, trial == 1 ? G::antipode(b) : b};
    const typename G::Tangent w = G::log(G::between(a, b)) / 0.5;
    for (int k = 2; k <= 8; ++k) {
      const SplineOf<G> s = interpolate<G>(k, t, x);
      for (double f : {0.0, 0.3, 0.5, 1.0}) {
        typename G::Element ref;
        if constexpr (G::kDof == 3) {
          ref = dq::slerp(a, b, f);
        } else {
          ref = dq::sclerp(a, b, f);
        }
        EXPECT_TRUE(test::sameElement<G>(s.value(1.0 + 0.5 * f), ref, 1e-12)) << k << " " << f;
        EXPECT_LE((sampleVelocity(s.evaluate(1.0 + 0.5 * f)) - w).norm(), 1e-10) << k << " " << f;
      }
    }
  }
}

TYPED_TEST(SplineInterpolateTest, TenThousandKeyframes) {
  using G = TypeParam;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 10000;
  std::vector<double> t(n);
  Elements<G> x(n);
  typename G::Element p = G::identity();
  Vector3d w(0.3, 0.1, 0.0), v(1, 0, 0);
  for (int i = 0; i < n; ++i) {
    t[i] = 0.01 * i + 1e-4 * g(rng);  // 100 Hz with jitter: non-uniform knots
    x[i] = (i % 7 == 3) ? G::antipode(p) : p;
    w = 0.999 * w + 0.05 * Vector3d(g(rng), g(rng), g(rng));
    v = 0.99 * v + 0.01 * Vector3d(g(rng), g(rng), g(rng));
    typename G::Tangent step;
    step.template tail<3>() = 0.01 * w;
    if constexpr (G::kDof == 6) step.template head<3>() = 0.01 * v;
    p = G::compose(p, G::exp(step)).normalized();
  }
  dq::InterpolationReport report;
  const SplineOf<G> s = interpolate<G>(4, t, x, {}, &report);
  EXPECT_FALSE(s.knots().isUniform());
  EXPECT_EQ(s.numControlPoints(), n + 2);
  EXPECT_TRUE(report.converged);
  EXPECT_LE(report.iterations, 5);
  const KeyframeErrors e = keyframeErrors<G>(s, t, x);
  EXPECT_LE(e.rotation, 1e-12);
  EXPECT_LE(e.position, 1e-12);
}

TYPED_TEST(SplineInterpolateTest, FloatSolve) {
  using G = TypeParam;
  using GF = test::WithScalar<G, float>;
  std::mt19937_64 rng(12);
  const std::vector<double> t = keyframeTimes(40, Spacing::kJitter, rng);
  const Elements<G> x = withSignFlips<G>(integrate<G>(t, 3.0));
  Elements<GF> xf;
  for (const auto& p : x) xf.push_back(GroupTesting<G>::template cast<float>(p).normalized());
  dq::InterpolationReport report;
  const SplineOf<GF> s = interpolate<GF>(4, t, xf, {}, &report);
  EXPECT_TRUE(report.converged);
  EXPECT_LE(report.max_rotation_error, 100 * 1.2e-7);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const typename GF::Element p = s.value(t[i]);
    if constexpr (G::kDof == 3) {
      EXPECT_LE(test::angleBetween(p, xf[i]), 2e-5L);
    } else {
      EXPECT_LE(test::angleBetween(p.real(), xf[i].real()), 2e-5L);
      EXPECT_LE((p.translation() - xf[i].translation()).norm(), 2e-5f);
    }
  }
}

TYPED_TEST(SplineInterpolateTest, OptionsReportAndBadInput) {
  using G = TypeParam;
  std::mt19937_64 rng(13);
  const std::vector<double> t = keyframeTimes(30, Spacing::kJitter, rng);
  const Elements<G> x = integrate<G>(t, 20.0);
  dq::InterpolationReport loose, capped;
  dq::InterpolationOptions opt;
  opt.tolerance = 1e-3;
  interpolate<G>(4, t, x, opt, &loose);
  EXPECT_TRUE(loose.converged);
  EXPECT_LE(loose.max_rotation_error, 1e-3);
  EXPECT_GT(loose.max_rotation_error + loose.max_position_error, 0.0);
  opt.tolerance = 0.0;
  opt.max_iterations = 1;
  interpolate<G>(4, t, x, opt, &capped);
  EXPECT_EQ(capped.iterations, 1);
  EXPECT_FALSE(capped.converged) << capped.max_rotation_error;
  // The knot vector must fit the keyframes; times must match and increase.
  const KnotVector wrong = KnotVector::uniform(4, 0.0, 0.1, 5);
  EXPECT_THROW(dq::solveInterpolatingSpline<G>(wrong, t, x), std::invalid_argument);
  EXPECT_THROW(interpolate<G>(4, std::vector<double>{2.0, 1.0}, Elements<G>(2, G::identity())),
               std::invalid_argument);
  EXPECT_THROW(interpolate<G>(4, t, Elements<G>(3, G::identity())), std::invalid_argument);
  EXPECT_THROW(interpolate<G>(9, t, x), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Knots, end conditions and the R3 solve.

std::vector<Vector3d> smoothPositions(const std::vector<double>& times) {
  std::vector<Vector3d> p;
  for (double t : times)
    p.emplace_back(3 * std::sin(0.7 * t), 2 * std::cos(1.1 * t) - 1, 0.5 * t - 1.0);
  return p;
}

double maxPositionError(const dq::PositionSpline<double>& s, const std::vector<double>& t,
                        const std::vector<Vector3d>& p) {
  double e = 0;
  for (std::size_t i = 0; i < t.size(); ++i) e = std::max(e, (s.position(t[i]) - p[i]).norm());
  return e;
}

TEST(InterpolationKnots, Placement) {
  std::mt19937_64 rng(2);
  // Equally spaced times give uniform knots; even order: breakpoints at the keyframes.
  const std::vector<double> t = keyframeTimes(10, Spacing::kUniform, rng);
  const KnotVector k4 = dq::interpolationKnots(4, t);
  EXPECT_TRUE(k4.isUniform());
  EXPECT_EQ(k4.numControlPoints(), 10 + 2);
  EXPECT_NEAR(k4.tMin(), t.front(), 1e-15);
  EXPECT_NEAR(k4.tMax(), t.back(), 1e-14);
  // Odd order: keyframes mid-segment.
  const KnotVector k3 = dq::interpolationKnots(3, t);
  EXPECT_EQ(k3.numControlPoints(), 10 + 2);
  EXPECT_EQ(k3.numSegments(), 10);
  EXPECT_NEAR(k3.tMin(), t.front() - 0.025, 1e-15);
  EXPECT_NEAR(0.5 * (k3.segmentStart(3) + k3.segmentEnd(3)), t[3], 1e-14);
  EXPECT_EQ(dq::interpolationKnots(2, t).numControlPoints(), 10);
  EXPECT_EQ(dq::interpolationKnots(7, t).numControlPoints(), 10 + 6);
  // Jittered times: non-uniform knots exactly at the keyframes.
  const std::vector<double> tj = keyframeTimes(10, Spacing::kJitter, rng);
  const KnotVector j6 = dq::interpolationKnots(6, tj);
  EXPECT_FALSE(j6.isUniform());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(j6.knot(5 + i), tj[i]);
  EXPECT_EQ(j6.numSegments(), 9);
  const KnotVector j5 = dq::interpolationKnots(5, tj);
  for (int i = 1; i < 10; ++i) EXPECT_DOUBLE_EQ(j5.knot(4 + i), 0.5 * (tj[i - 1] + tj[i]));
  // Invalid input.
  EXPECT_THROW(dq::interpolationKnots(4, std::vector<double>{1.0}), std::invalid_argument);
  EXPECT_THROW(dq::interpolationKnots(4, std::vector<double>{1.0, 2.0, 2.0}),
               std::invalid_argument);
  EXPECT_THROW(dq::interpolationKnots(4, std::vector<double>{1.0, std::nan(""), 3.0}),
               std::invalid_argument);
  EXPECT_THROW(dq::interpolationKnots(9, t), std::invalid_argument);
  EXPECT_THROW(dq::interpolationKnots(1, t), std::invalid_argument);
}

TEST(InterpolatePositions, PassThroughKeyframes) {
  std::mt19937_64 rng(3);
  for (Spacing sp : {Spacing::kUniform, Spacing::kJitter, Spacing::kWild}) {
    const std::vector<double> t = keyframeTimes(60, sp, rng);
    const std::vector<Vector3d> p = smoothPositions(t);
    for (int k = 2; k <= 8; ++k) {
      dq::InterpolationReport report;
      const dq::PositionSpline<double> s = dq::interpolatePositions<double>(k, t, p, &report);
      SCOPED_TRACE(testing::Message() << "k=" << k << " spacing " << static_cast<int>(sp));
      EXPECT_EQ(s.order(), k);
      EXPECT_LE(maxPositionError(s, t, p), 1e-12);
      EXPECT_LE(report.max_position_error, 1e-12);
      EXPECT_NEAR(report.max_position_error, maxPositionError(s, t, p), 1e-16);
    }
  }
}

/// Linear precision: linear motion is reproduced exactly everywhere, end conditions included.
TEST(InterpolatePositions, LinearMotionIsReproducedEverywhere) {
  std::mt19937_64 rng(4);
  const Vector3d a(1, 2, -3), b(-0.5, 0.25, 2.0);
  for (Spacing sp : {Spacing::kUniform, Spacing::kJitter, Spacing::kWild}) {
    const std::vector<double> t = keyframeTimes(25, sp, rng);
    std::vector<Vector3d> p;
    for (double x : t) p.push_back(a + b * x);
    for (int k = 2; k <= (sp == Spacing::kWild ? 6 : 8); ++k) {
      const dq::PositionSpline<double> s = dq::interpolatePositions<double>(k, t, p);
      // Between keyframes the error is rounding amplified by the conditioning of the spline:
      // tiny for regular spacing, ~1e-10 for orders 5, 6 with 1e3 spacing ratios (order 7 reaches
      // ~1e-9 there, so the wild case stops at 6).
      const double tol = (sp == Spacing::kWild) ? 1e-9 : 1e-13;
      const double min_gap = (sp == Spacing::kWild) ? 5e-4 : 0.03;
      for (int r = 0; r <= 200; ++r) {
        const double x = t.front() + (t.back() - t.front()) * r / 200.0;
        const dq::R3Sample<double> e = s.evaluate(x);
        ASSERT_LE((e.position - (a + b * x)).norm(), tol) << "k=" << k << " t=" << x;
        ASSERT_LE((e.velocity - b).norm(), 10 * tol / min_gap) << "k=" << k << " t=" << x;
      }
    }
  }
}

/// End conditions: uniform cubic = natural spline (zero acceleration at both ends); in
/// general the first/last m control-point steps repeat (zero second divided difference).
TEST(InterpolatePositions, EndConditions) {
  std::mt19937_64 rng(5);
  const std::vector<double> t = keyframeTimes(12, Spacing::kUniform, rng);
  const std::vector<Vector3d> p = smoothPositions(t);
  const dq::PositionSpline<double> cubic = dq::interpolatePositions<double>(4, t, p);
  const double ascale = cubic.evaluate(t[5]).acceleration.norm() + 1.0;
  EXPECT_LE(cubic.evaluate(t.front()).acceleration.norm(), 1e-11 * ascale);
  EXPECT_LE(cubic.evaluate(t.back()).acceleration.norm(), 1e-11 * ascale);
  EXPECT_GT(cubic.evaluate(t[1]).acceleration.norm(), 1e-3) << "not trivially zero";
  for (int k = 3; k <= 8; ++k) {
    const dq::PositionSpline<double> s = dq::interpolatePositions<double>(k, t, p);
    const auto& c = s.controlPoints();
    const int m = dq::interpolationEndConditions(k), n = static_cast<int>(c.size());
    for (int j = 0; j < m; ++j) {
      EXPECT_LE(((c[j + 2] - c[j + 1]) - (c[j + 1] - c[j])).norm(), 1e-12)
          << "k=" << k << " start " << j;
      const int e = n - 3 - j;
      EXPECT_LE(((c[e + 2] - c[e + 1]) - (c[e + 1] - c[e])).norm(), 1e-12)
          << "k=" << k << " end " << j;
    }
  }
}

TEST(InterpolatePoses, SplitPoseSplineAndTwoKeyframes) {
  std::mt19937_64 rng(7);
  const std::vector<double> t = keyframeTimes(30, Spacing::kJitter, rng);
  const std::vector<Quaterniond> q = withSignFlips<So3>(integrate<So3>(t, 5.0));
  const std::vector<Vector3d> p = smoothPositions(t);
  for (int k = 2; k <= 6; ++k) {
    dq::InterpolationReport report;
    const dq::PoseSpline<double> s = dq::interpolatePoses<double>(k, t, q, p, {}, &report);
    EXPECT_TRUE(report.converged);
    EXPECT_LE(keyframeErrors<So3>(s.rotationSpline(), t, q).rotation, 1e-12) << k;
    EXPECT_LE(maxPositionError(s.positionSpline(), t, p), 1e-12) << k;
    EXPECT_LE(report.max_position_error, 1e-12);
  }
  // Two keyframes: every order gives the geodesic / straight line between them.
  const std::vector<double> t2{1.0, 1.5};
  const std::vector<Quaterniond> q2{test::randomQuat(rng), test::randomQuat(rng)};
  const std::vector<Vector3d> p2{Vector3d(1, 2, 3), Vector3d(-1, 0, 4)};
  for (int k = 2; k <= 8; ++k) {
    const dq::PoseSpline<double> s = dq::interpolatePoses<double>(k, t2, q2, p2);
    for (double f : {0.0, 0.3, 0.5, 1.0}) {
      const dq::PoseSample<double> e = s.evaluate(1.0 + 0.5 * f);
      EXPECT_LE(test::angleBetween(e.rotation, q2[0].slerp(f, q2[1])), 1e-12L) << k << " " << f;
      EXPECT_LE((e.position - (p2[0] + f * (p2[1] - p2[0]))).norm(), 1e-12) << k << " " << f;
    }
  }
  EXPECT_THROW(dq::interpolatePoses<double>(4, t2, q2, std::vector<Vector3d>{p2[0]}),
               std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// SE3 only.

/// Keyframes with one fixed rotation: the coupled interpolant is (R0, the R3 interpolant).
TEST(InterpolateDualQuaternions, PureTranslationsEqualTheR3Interpolant) {
  std::mt19937_64 rng(8);
  const Quaterniond r0 = test::randomQuat(rng);
  for (Spacing sp : {Spacing::kUniform, Spacing::kJitter}) {
    const std::vector<double> t = keyframeTimes(40, sp, rng);
    const std::vector<Vector3d> p = smoothPositions(t);
    std::vector<DualQuaterniond> x;
    for (const Vector3d& pi : p) x.push_back(DualQuaterniond::fromRotationTranslation(r0, pi));
    x = withSignFlips<Se3>(x);
    for (int k = 2; k <= 8; ++k) {
      dq::InterpolationReport report;
      const dq::DualQuaternionSpline<double> s = dq::interpolateSpline<Se3>(k, t, x, {}, &report);
      const dq::PositionSpline<double> ref = dq::interpolatePositions<double>(k, t, p);
      SCOPED_TRACE(testing::Message() << "k=" << k << " spacing " << static_cast<int>(sp));
      EXPECT_TRUE(report.converged);
      for (int r = 0; r <= 100; ++r) {
        const double tr = t.front() + (t.back() - t.front()) * r / 100.0;
        const dq::Se3Sample<double> e = s.evaluate(tr);
        const dq::R3Sample<double> pr = ref.evaluate(tr);
        ASSERT_LE((e.pose.translation() - pr.position).norm(), 1e-12) << tr;
        ASSERT_TRUE(test::sameRotation(e.pose.real(), r0, 1e-14)) << tr;
        ASSERT_LE((e.linearVelocityWorld() - pr.velocity).norm(),
                  1e-9 * std::max(1.0, pr.velocity.norm()))
            << tr;
        ASSERT_LE(e.twist.tail<3>().norm(), 1e-13) << tr;
      }
    }
  }
}

/// Keyframes with zero translation: the coupled interpolant is the SO3 interpolant (and stays at
/// the origin).
TEST(InterpolateDualQuaternions, PureRotationsEqualTheSo3Interpolant) {
  std::mt19937_64 rng(9);
  const std::vector<double> t = keyframeTimes(40, Spacing::kJitter, rng);
  std::vector<Quaterniond> q;
  std::vector<DualQuaterniond> x;
  for (const DualQuaterniond& p : integrate<Se3>(t, 10.0)) {
    q.push_back(p.real());
    x.push_back(DualQuaterniond::fromRotation(p.real()));
  }
  for (int k = 2; k <= 8; ++k) {
    const dq::DualQuaternionSpline<double> s =
        dq::interpolateSpline<Se3>(k, t, withSignFlips<Se3>(x));
    const dq::RotationSpline<double> ref = dq::interpolateSpline<So3>(k, t, q);
    for (int r = 0; r <= 100; ++r) {
      const double tr = t.front() + (t.back() - t.front()) * r / 100.0;
      const dq::Se3Sample<double> e = s.evaluate(tr);
      const dq::So3Sample<double> er = ref.evaluate(tr);
      ASSERT_LE(test::angleBetween(e.pose.real(), er.rotation), 1e-12L) << k << " " << tr;
      ASSERT_EQ(e.pose.translation().norm(), 0.0) << k << " " << tr;
      ASSERT_LE((e.twist.tail<3>() - er.angular_velocity).norm(),
                1e-9 * std::max(1.0, er.angular_velocity.norm()));
    }
  }
}

/// Keyframes rotating about one offset axis with unequal steps (zero pitch): the interpolant
/// keeps the axis fixed and the body origin on its circle.
TEST(InterpolateDualQuaternions, ZeroPitchScrewKeyframesStayOnTheCircle) {
  const Vector3d l = Vector3d(-0.3, 1.0, 0.4).normalized();
  const Vector3d c(1.5, 0.5, -2.0);
  const DualQuaterniond to_c = DualQuaterniond::fromTranslation(c);
  const Vector3d centre = c - c.dot(l) * l;
  std::vector<double> t;
  std::vector<DualQuaterniond> x;
  for (int i = 0; i < 25; ++i) {
    t.push_back(0.1 * i + 0.02 * std::sin(3.0 * i));
    // Steps of 0.35 .. 0.65 rad: the order-6 interpolant's control steps stay below pi (2.5
    // rad; larger keyframe steps with this jitter push them past pi, the solvers' precondition).
    const double angle = 0.5 * i + 0.15 * std::sin(0.7 * i);
    x.push_back(to_c * DualQuaterniond::fromRotation(dq::quatExp(Vector3d(angle * l))) *
                to_c.inverse());
  }
  for (int k = 2; k <= 6; ++k) {
    dq::InterpolationReport report;
    const dq::DualQuaternionSpline<double> s = dq::interpolateSpline<Se3>(k, t, x, {}, &report);
    EXPECT_TRUE(report.converged) << k;
    const KeyframeErrors e = keyframeErrors<Se3>(s, t, x);
    EXPECT_LE(e.rotation, 1e-12) << k;
    EXPECT_LE(e.position, 1e-12) << k;
    for (int r = 0; r <= 200; ++r) {
      const double tr = t.front() + (t.back() - t.front()) * r / 200.0;
      const DualQuaterniond p = s.pose(tr);
      ASSERT_NEAR((p.translation() - centre).norm(), centre.norm(), 1e-12) << k << " " << tr;
      ASSERT_NEAR(p.translation().dot(l), 0.0, 1e-12) << k << " " << tr;
      ASSERT_LE((p.transformPoint(c) - c).norm(), 1e-12) << k << " " << tr;
    }
  }
}

/// Far from the origin (|t| ~ 1e4 m) the translation tolerance scales with |t|: still converged,
/// keyframe errors at the rounding level of the coordinates.
TEST(InterpolateDualQuaternions, LargeTranslations) {
  std::mt19937_64 rng(10);
  const std::vector<double> t = keyframeTimes(50, Spacing::kJitter, rng);
  std::vector<DualQuaterniond> x = integrate<Se3>(t, 5.0);
  const DualQuaterniond far = DualQuaterniond::fromTranslation(Vector3d(1e4, -5e3, 2e3));
  for (auto& p : x) p = far * p;
  for (int k : {3, 4, 5}) {
    dq::InterpolationReport report;
    const dq::DualQuaternionSpline<double> s = dq::interpolateSpline<Se3>(k, t, x, {}, &report);
    EXPECT_TRUE(report.converged) << k;
    const KeyframeErrors e = keyframeErrors<Se3>(s, t, x);
    EXPECT_LE(e.rotation, 1e-12) << k;
    EXPECT_LE(e.position, 100 * test::kEps * 1.2e4) << k;
  }
}

/// Slightly non-unit keyframes (a rotation integrated in floating point drifts) are the poses
/// of their normalizations: the interpolant passes through those.
TEST(InterpolateDualQuaternions, SlightlyNonUnitKeyframesAreNormalized) {
  std::mt19937_64 rng(14);
  const std::vector<double> t = keyframeTimes(30, Spacing::kJitter, rng);
  const std::vector<DualQuaterniond> x = integrate<Se3>(t, 5.0);
  std::vector<DualQuaterniond> scaled;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = 1.0 + (i % 2 ? 1e-7 : -3e-8);
    Quaterniond r = x[i].real(), d = x[i].dual();
    r.coeffs() *= f;
    d.coeffs() *= f;
    scaled.emplace_back(r, d);
  }
  dq::InterpolationReport report;
  const dq::DualQuaternionSpline<double> s = dq::interpolateSpline<Se3>(4, t, scaled, {}, &report);
  EXPECT_TRUE(report.converged);
  const KeyframeErrors e = keyframeErrors<Se3>(s, t, x);
  EXPECT_LE(e.rotation, 1e-12);
  EXPECT_LE(e.position, 1e-12);
}

}  // namespace
