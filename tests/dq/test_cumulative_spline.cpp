// The user-facing spline classes: CumulativeSpline on {SO3, SE3} (RotationSpline,
// DualQuaternionSpline; typed), runtime order 2..8, cached increments, extrapolation, input
// checks, float / Jet; the SE3 spline's sign alignment; PositionSpline and the split PoseSpline.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "ceres/jet.h"
#include "dq/spline/cumulative_spline.h"
#include "dq/spline/pose_spline.h"
#include "dq/spline/position_spline.h"
#include "spline_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::KnotVector;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using test::errorBetween;
using test::GroupTesting;
using test::randomWalk;
using test::sampleAcceleration;
using test::sampleValue;
using test::sampleVelocity;

/// The spline class of a group: RotationSpline on SO3, DualQuaternionSpline on SE3.
template <typename G>
using SplineOf = dq::SplineOn<G>;

template <typename G>
class CumulativeSplineTest : public ::testing::Test {};

using Groups = ::testing::Types<dq::So3Group<double>, dq::Se3Group<double>>;
TYPED_TEST_SUITE(CumulativeSplineTest, Groups, test::GroupNames);

std::vector<Vector3d> randomPoints(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 2.0);
  std::vector<Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(g(rng), g(rng), g(rng));
  return p;
}

KnotVector randomKnots(int k, int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t{-1.0};
  for (int i = 1; i < n + k; ++i) t.push_back(t.back() + 0.01 + u(rng));
  return KnotVector::nonUniform(k, t);
}

/// The class equals the compile-time segment code on the same knots (the aligned control points
/// on SE3; the same elements as given), values and Jacobians.
template <typename G, int K>
void classMatchesSegmentCode(const KnotVector& kv, const std::vector<typename G::Element>& x,
                             std::mt19937_64& rng) {
  const SplineOf<G> spline(kv, x);
  ASSERT_EQ(spline.order(), K);
  ASSERT_EQ(spline.numControlPoints(), static_cast<int>(x.size()));
  for (int i = 0; i < spline.numControlPoints(); ++i)
    EXPECT_TRUE(test::sameElement<G>(spline.controlPoint(i), x[i], 0.0));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int r = 0; r < 12; ++r) {
    const double t = (r == 0)   ? kv.tMin()
                     : (r == 1) ? kv.tMax()
                                : kv.tMin() + u(rng) * (kv.tMax() - kv.tMin());
    const int s = kv.segment(t);
    dq::SegmentJacobians<G, K> J;
    const auto c = test::segmentCtrl<K>(spline.controlPoints(), s);
    const dq::SegmentSample<G> ref = test::evalAt<G, K>(kv, c, s, t, 2, &J);
    dq::SplineJacobians<G> Jc;
    const dq::SegmentSample<G> got = spline.evaluate(t, 2, &Jc);
    SCOPED_TRACE(testing::Message() << "K=" << K << " t=" << t);
    EXPECT_TRUE(test::sameElement<G>(sampleValue(got), sampleValue(ref), 1e-15));
    EXPECT_LE(test::relativeError(sampleVelocity(got), sampleVelocity(ref)), 1e-14);
    EXPECT_LE(test::relativeError(sampleAcceleration(got), sampleAcceleration(ref)), 1e-14);
    EXPECT_EQ(Jc.first_control_point, s);
    EXPECT_EQ(Jc.count, K);
    const dq::SegmentJacobians<G, dq::kMaxSplineOrder>& jc = Jc;
    for (int j = 0; j < K; ++j) {
      EXPECT_LE(test::relativeError(sampleValue(jc)[j], sampleValue(J)[j]), 1e-14);
      EXPECT_LE(test::relativeError(sampleVelocity(jc)[j], sampleVelocity(J)[j]), 1e-14);
      EXPECT_LE(test::relativeError(sampleAcceleration(jc)[j], sampleAcceleration(J)[j]), 1e-14);
    }
    EXPECT_EQ(test::GroupTesting<G>::coefficients(spline.value(t)),
              test::GroupTesting<G>::coefficients(sampleValue(got)));
    const dq::SegmentSample<G> g1 = spline.evaluate(t, 1);
    EXPECT_EQ(sampleVelocity(g1), sampleVelocity(got));
    EXPECT_EQ(sampleAcceleration(g1).norm(), 0.0);
  }
}

TYPED_TEST(CumulativeSplineTest, MatchesSegmentCodeForEveryOrder) {
  using G = TypeParam;
  auto run = [](auto kc) {
    constexpr int K = decltype(kc)::value;
    std::mt19937_64 rng(120 + K);
    const int n = K + 6;
    classMatchesSegmentCode<G, K>(KnotVector::uniform(K, 3.0, 0.25, n),
                                  randomWalk<G>(n, 1.5, 1.0, rng), rng);
    classMatchesSegmentCode<G, K>(randomKnots(K, n, rng), randomWalk<G>(n, 1.5, 1.0, rng), rng);
  };
  test::forOrders<2, 8>(run);
}

TYPED_TEST(CumulativeSplineTest, UniformEqualsNonUniformWithEqualSpacing) {
  using G = TypeParam;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 2; k <= 8; ++k) {
    const KnotVector uni = KnotVector::uniform(k, -0.7, 0.3, k + 6);
    const KnotVector non = KnotVector::nonUniform(k, uni.knots());
    const auto x = randomWalk<G>(k + 6, 1.5, 1.0, rng);
    const SplineOf<G> a(uni, x), b(non, x);
    for (int r = 0; r < 20; ++r) {
      const double t = uni.tMin() + u(rng) * (uni.tMax() - uni.tMin());
      const dq::SegmentSample<G> ea = a.evaluate(t), eb = b.evaluate(t);
      SCOPED_TRACE(testing::Message() << "k=" << k << " t=" << t);
      EXPECT_LE(errorBetween<G>(sampleValue(ea), sampleValue(eb)).norm(), 1e-13);
      EXPECT_LE(test::relativeError(sampleVelocity(ea), sampleVelocity(eb)), 1e-12);
      EXPECT_LE(test::relativeError(sampleAcceleration(ea), sampleAcceleration(eb)), 1e-11);
    }
  }
}

TYPED_TEST(CumulativeSplineTest, SetControlPointRefreshesCachedIncrements) {
  using G = TypeParam;
  std::mt19937_64 rng(2);
  const KnotVector kv = randomKnots(4, 9, rng);
  auto x = randomWalk<G>(9, 1.0, 1.0, rng);
  SplineOf<G> spline(kv, x);
  for (int i : {0, 4, 8}) {
    x[i] = G::compose(x[i], G::exp(GroupTesting<G>::randomTangent(rng, 0.3, 0.3)));
    spline.setControlPoint(i, x[i]);
    const SplineOf<G> fresh(kv, x);
    ASSERT_EQ(spline.increments().size(), 8u);
    for (std::size_t j = 0; j < 8; ++j)
      EXPECT_EQ(spline.increments()[j], fresh.increments()[j]) << i << " " << j;
    for (double t : {kv.tMin(), 0.5 * (kv.tMin() + kv.tMax()), kv.tMax()}) {
      EXPECT_EQ(sampleAcceleration(spline.evaluate(t)), sampleAcceleration(fresh.evaluate(t)));
    }
  }
  EXPECT_TRUE(test::sameElement<G>(spline.controlPoint(4), x[4], 0.0));
  EXPECT_EQ(spline.numControlPoints(), 9);
  for (int j = 0; j < 8; ++j) {
    EXPECT_LE((Eigen::VectorXd(spline.increments()[j]) - errorBetween<G>(x[j], x[j + 1])).norm(),
              1e-14)
        << j;
  }
}

TYPED_TEST(CumulativeSplineTest, OutOfRangeExtrapolatesTheEndSegments) {
  using G = TypeParam;
  std::mt19937_64 rng(3);
  const KnotVector kv = KnotVector::uniform(4, 0.0, 0.5, 8);
  const SplineOf<G> spline(kv, randomWalk<G>(8, 1.0, 1.0, rng));
  const int last = kv.numSegments() - 1;
  for (double t : {kv.tMax() + 1e-9, kv.tMax() + 0.1}) {
    EXPECT_EQ(sampleVelocity(spline.evaluate(t)), sampleVelocity(spline.evaluateSegment(last, t)));
  }
  for (double t : {kv.tMin() - 1e-9, kv.tMin() - 0.2}) {
    EXPECT_EQ(GroupTesting<G>::coefficients(spline.value(t)),
              GroupTesting<G>::coefficients(sampleValue(spline.evaluateSegment(0, t))));
  }
  // Continuous through tMax: a hair beyond equals the value at tMax to rounding.
  EXPECT_LE(errorBetween<G>(spline.value(kv.tMax()), spline.value(kv.tMax() + 1e-12)).norm(),
            1e-11);
  EXPECT_THROW(SplineOf<G>(kv, randomWalk<G>(7, 0.5, 0.5, rng)), std::invalid_argument);
  const SplineOf<G> empty;
  EXPECT_EQ(empty.numControlPoints(), 0);
}

TYPED_TEST(CumulativeSplineTest, FloatAndJetSplines) {
  using G = TypeParam;
  using GF = test::WithScalar<G, float>;
  using GJ = test::WithScalar<G, test::Jet6>;
  std::mt19937_64 rng(18);
  const KnotVector kv = KnotVector::uniform(5, 0.0, 0.5, 8);
  const auto x = randomWalk<G>(8, 1.0, 1.0, rng);
  std::vector<typename GF::Element> xf;
  std::vector<typename GJ::Element> xj;
  for (const auto& p : x) {
    xf.push_back(GroupTesting<G>::template cast<float>(p));
    xj.push_back(GroupTesting<G>::template cast<test::Jet6>(p));
  }
  const SplineOf<G> sd(kv, x);
  const SplineOf<GF> sf(kv, xf);
  const SplineOf<GJ> sj(kv, xj);
  for (double t : {0.1, 1.3, 2.0}) {
    const dq::SegmentSample<G> e = sd.evaluate(t);
    const dq::SegmentSample<GF> ef = sf.evaluate(t);
    EXPECT_LE(errorBetween<G>(GroupTesting<G>::toDouble(sampleValue(ef)), sampleValue(e)).norm(),
              4e-6);
    EXPECT_LE(test::relativeError(test::valuesOf(sampleVelocity(ef)), sampleVelocity(e)), 2e-5);
    const dq::SegmentSample<GJ> ej = sj.evaluate(t);
    for (int r = 0; r < G::kDof; ++r) {
      EXPECT_NEAR(sampleAcceleration(ej)[r].a, sampleAcceleration(e)[r],
                  1e-13 * std::max(1.0, sampleAcceleration(e).norm()));
    }
    dq::SplineJacobians<GF> jf;
    sf.evaluate(t, 2, &jf);
    EXPECT_TRUE(
        sampleAcceleration(static_cast<const dq::SegmentJacobians<GF, dq::kMaxSplineOrder>&>(jf))[2]
            .allFinite());
  }
}

// ---------------------------------------------------------------------------------------
// Signs: RotationSpline keeps them, DualQuaternionSpline aligns them.

using dq::DualQuaterniond;
using Se3 = dq::Se3Group<double>;
using So3 = dq::So3Group<double>;

TEST(RotationSpline, KeepsTheControlPointSignsAsGiven) {
  std::mt19937_64 rng(19);
  auto q = randomWalk<So3>(8, 1.0, 0.0, rng);
  for (std::size_t i = 0; i < q.size(); ++i)
    if (i % 2) q[i] = dq::negated(q[i]);
  dq::RotationSpline<double> spline(KnotVector::uniform(4, 0.0, 1.0, 8), q);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(spline.controlPoint(i).coeffs(), q[i].coeffs()) << i;
  spline.setControlPoint(3, dq::negated(q[3]));
  EXPECT_EQ(spline.controlPoint(3).coeffs(), dq::negated(q[3]).coeffs());
}

/// Aligned control points make the curve's coefficients (not only its pose) continuous.
TEST(DualQuaternionSpline, CoefficientsAreContinuousAcrossKnots) {
  std::mt19937_64 rng(15);
  const int n = 12;
  std::vector<DualQuaterniond> x = randomWalk<Se3>(n, 1.5, 1.0, rng);
  for (int i = 0; i < n; ++i)
    if (i % 2) x[i] = -x[i];  // raw input alternates hemispheres
  const dq::DualQuaternionSpline<double> spline(KnotVector::uniform(4, 0.0, 1.0, n), x);
  for (int i = 1; i < n; ++i) {
    EXPECT_GE(
        spline.controlPoint(i - 1).real().coeffs().dot(spline.controlPoint(i).real().coeffs()), 0.0)
        << i;
  }
  for (int s = 1; s < spline.knots().numSegments(); ++s) {
    const double tau = spline.knots().segmentStart(s);
    const Eigen::Matrix<double, 8, 1> l = spline.evaluateSegment(s - 1, tau, 0).pose.coeffs();
    const Eigen::Matrix<double, 8, 1> r = spline.evaluateSegment(s, tau, 0).pose.coeffs();
    EXPECT_LE((l - r).cwiseAbs().maxCoeff(), 1e-14) << s;
  }
}

TEST(DualQuaternionSpline, SetControlPointRefreshesIncrementsAndAlignment) {
  // Rotations by a_i = 0.5 i about z with translations: stored as given (already aligned).
  const int n = 9;
  std::mt19937_64 rng(16);
  const KnotVector kv = test::wildKnots(4, n, rng);
  std::vector<DualQuaterniond> y;
  for (int i = 0; i < n; ++i)
    y.push_back(DualQuaterniond::fromRotationTranslation(dq::quatExp(Vector3d(0, 0, 0.5 * i)),
                                                         Vector3d(0.1 * i, 1, 0)));
  dq::DualQuaternionSpline<double> spline(kv, y);
  // A new pose given in the other hemisphere of its neighbours: stored negated.
  y[2] = -(y[2] *
           DualQuaterniond::exp(test::twist(Vector3d(0.1, 0.2, 0.3), Vector3d(0.1, -0.2, 0.05))));
  spline.setControlPoint(2, y[2]);
  EXPECT_EQ(spline.controlPoint(2).coeffs(), (-y[2]).coeffs());
  // The first control point is aligned to its successor.
  y[0] = -(y[0] * DualQuaterniond::exp(test::twist(Vector3d(0.3, 0, 0), Vector3d(0, 0.2, 0))));
  spline.setControlPoint(0, y[0]);
  EXPECT_EQ(spline.controlPoint(0).coeffs(), (-y[0]).coeffs());
  // Rotation 0 at index 6 (2.5 rad from X_5, folded 2.78 rad from X_7): aligned to X_5 it lies in
  // the other hemisphere of X_7, so X_7 and then X_8 must be negated.
  y[6] = DualQuaterniond::fromTranslation(Vector3d(0.6, 1, 0));
  const Eigen::Matrix<double, 8, 1> old7 = spline.controlPoint(7).coeffs(),
                                    old8 = spline.controlPoint(8).coeffs();
  spline.setControlPoint(6, y[6]);
  EXPECT_EQ(spline.controlPoint(6).coeffs(), y[6].coeffs());
  EXPECT_EQ(spline.controlPoint(7).coeffs(), -old7);
  EXPECT_EQ(spline.controlPoint(8).coeffs(), -old8);
  // A spline built from the new poses: the same poses, the same increments bit for bit, the same
  // curve.
  const dq::DualQuaternionSpline<double> fresh(kv, y);
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(test::sameDq(spline.controlPoint(i), fresh.controlPoint(i), 0.0)) << i;
    if (i > 0) {
      EXPECT_GE(
          spline.controlPoint(i - 1).real().coeffs().dot(spline.controlPoint(i).real().coeffs()),
          0.0)
          << i;
    }
  }
  for (int i = 0; i + 1 < n; ++i) EXPECT_EQ(spline.increments()[i], fresh.increments()[i]) << i;
  for (int i = 0; i + 1 < n; ++i)
    EXPECT_LE((Eigen::VectorXd(spline.increments()[i]) - errorBetween<Se3>(y[i], y[i + 1])).norm(),
              1e-14)
        << i;
  for (double t : {kv.tMin(), 0.5 * (kv.tMin() + kv.tMax()), kv.tMax()}) {
    const dq::Se3Sample<double> a = spline.evaluate(t), b = fresh.evaluate(t);
    EXPECT_TRUE(test::sameDq(a.pose, b.pose, 0.0));
    EXPECT_EQ(a.twist_rate, b.twist_rate);
  }
  // Re-setting a control point with the other sign changes nothing.
  const std::vector<DualQuaterniond> stored = spline.controlPoints();
  spline.setControlPoint(3, -spline.controlPoint(3));
  for (int i = 0; i < n; ++i) EXPECT_EQ(spline.controlPoint(i).coeffs(), stored[i].coeffs()) << i;
}

// ---------------------------------------------------------------------------------------
// PositionSpline and the split PoseSpline.

template <int K>
void positionAndPoseMatchSegmentCode(const KnotVector& kv, const std::vector<Quaterniond>& q,
                                     const std::vector<Vector3d>& p, std::mt19937_64& rng) {
  const dq::RotationSpline<double> rot(kv, q);
  const dq::PositionSpline<double> pos(kv, p);
  const dq::PoseSpline<double> pose(kv, q, p);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int r = 0; r < 20; ++r) {
    const double t = (r == 0)   ? kv.tMin()
                     : (r == 1) ? kv.tMax()
                                : kv.tMin() + u(rng) * (kv.tMax() - kv.tMin());
    const int s = kv.segment(t);
    const auto pc = test::segmentCtrl<K>(p, s);
    SCOPED_TRACE(testing::Message() << "K=" << K << " t=" << t);
    dq::R3Jacobians<K> Jp;
    const dq::R3Sample<double> pref =
        dq::r3SegmentEvaluate<K, double>(pc, kv.basis<K>(s, t), 2, &Jp);
    dq::R3SplineJacobians Jpc;
    const dq::R3Sample<double> pgot = pos.evaluate(t, 2, &Jpc);
    EXPECT_EQ(pgot.position, pref.position);
    EXPECT_EQ(pgot.acceleration, pref.acceleration);
    EXPECT_EQ(Jpc.first_control_point, s);
    EXPECT_EQ(Jpc.count, K);
    for (int j = 0; j < K; ++j) EXPECT_EQ(Jpc.velocity[j], Jp.velocity[j]);
    EXPECT_EQ(pos.position(t), pref.position);

    const dq::So3Sample<double> got = rot.evaluate(t);
    const dq::PoseSample<double> ps = pose.evaluate(t);
    EXPECT_EQ(ps.rotation.coeffs(), got.rotation.coeffs());
    EXPECT_EQ(ps.angular_velocity, got.angular_velocity);
    EXPECT_EQ(ps.angular_acceleration, got.angular_acceleration);
    EXPECT_EQ(ps.position, pgot.position);
    EXPECT_EQ(ps.velocity, pgot.velocity);
    EXPECT_EQ(ps.acceleration, pgot.acceleration);
  }
}

TEST(PoseSpline, PositionAndPoseSplinesMatchSegmentCode) {
  std::mt19937_64 rng(1);
  auto run = [&](auto kc) {
    constexpr int K = decltype(kc)::value;
    const int n = K + 5;
    const std::vector<Quaterniond> q = randomWalk<So3>(n, 1.0, 0.0, rng);
    const std::vector<Vector3d> p = randomPoints(n, rng);
    positionAndPoseMatchSegmentCode<K>(KnotVector::uniform(K, 3.0, 0.25, n), q, p, rng);
    positionAndPoseMatchSegmentCode<K>(randomKnots(K, n, rng), q, p, rng);
  };
  run(std::integral_constant<int, 2>{});
  run(std::integral_constant<int, 5>{});
}

TEST(PoseSpline, DerivativesMatchDifferences) {
  std::mt19937_64 rng(4);
  const KnotVector kv = randomKnots(5, 10, rng);
  const dq::PoseSpline<double> pose(kv, randomWalk<So3>(10, 1.0, 0.0, rng), randomPoints(10, rng));
  const double h = 1e-6;
  for (double f : {0.1, 0.5, 0.93}) {
    const double t = kv.tMin() + f * (kv.tMax() - kv.tMin());
    const dq::PoseSample<double> e = pose.evaluate(t);
    const dq::PoseSample<double> a = pose.evaluate(t + h), b = pose.evaluate(t - h);
    const Vector3d w_fd = dq::quatLog(Quaterniond(b.rotation.conjugate() * a.rotation)) / (2 * h);
    EXPECT_LE(test::relativeError(e.angular_velocity, w_fd), 1e-7);
    EXPECT_LE(test::relativeError(e.velocity, (a.position - b.position) / (2 * h)), 1e-7);
    EXPECT_LE(test::relativeError(e.acceleration, (a.velocity - b.velocity) / (2 * h)), 1e-7);
    EXPECT_LE(test::relativeError(e.angular_acceleration,
                                  (a.angular_velocity - b.angular_velocity) / (2 * h)),
              1e-7);
  }
  const dq::PoseSample<double> v0 = pose.evaluate(0.5 * (kv.tMin() + kv.tMax()), 0);
  EXPECT_EQ(v0.velocity.norm(), 0.0);
  EXPECT_EQ(v0.angular_velocity.norm(), 0.0);
}

TEST(PoseSpline, ConstructorsCheckTheirInputs) {
  const KnotVector kv = KnotVector::uniform(4, 0.0, 1.0, 6);
  std::mt19937_64 rng(5);
  EXPECT_THROW(dq::PositionSpline<double>(kv, randomPoints(7, rng)), std::invalid_argument);
  const dq::RotationSpline<double> r(kv, randomWalk<So3>(6, 0.5, 0.0, rng));
  const dq::PositionSpline<double> p(KnotVector::uniform(4, 0.0, 1.1, 6), randomPoints(6, rng));
  EXPECT_THROW(dq::PoseSpline<double>(r, p), std::invalid_argument);
  const dq::PoseSpline<double> ok(r, dq::PositionSpline<double>(kv, randomPoints(6, rng)));
  EXPECT_EQ(ok.order(), 4);
  EXPECT_EQ(ok.tMax(), 3.0);
  EXPECT_TRUE(KnotVector::uniform(4, 0.0, 1.0, 6) == kv);
  EXPECT_FALSE(KnotVector::nonUniform(4, kv.knots()) == kv);
  dq::PositionSpline<double> pos(kv, randomPoints(6, rng));
  pos.setControlPoint(3, Vector3d(1, 2, 3));
  EXPECT_EQ(pos.controlPoint(3), Vector3d(1, 2, 3));
  EXPECT_EQ(pos.evaluate(kv.tMax() + 0.1).position,
            pos.evaluateSegment(kv.numSegments() - 1, kv.tMax() + 0.1).position);
}

TEST(PoseSpline, FloatAndJetSplines) {
  std::mt19937_64 rng(6);
  const KnotVector kv = KnotVector::uniform(4, 0.0, 0.2, 7);
  const std::vector<Quaterniond> q = randomWalk<So3>(7, 1.0, 0.0, rng);
  const std::vector<Vector3d> p = randomPoints(7, rng);
  const dq::PoseSpline<double> ref(kv, q, p);
  std::vector<Eigen::Quaternionf> qf;
  std::vector<Eigen::Vector3f> pf;
  using Jet = ceres::Jet<double, 3>;
  std::vector<dq::Quaternion<Jet>> qj;
  std::vector<dq::Vector3<Jet>> pj;
  for (int i = 0; i < 7; ++i) {
    qf.push_back(dq::quatCast<float>(q[i]));
    pf.push_back(p[i].cast<float>());
    qj.push_back(dq::quatCast<Jet>(q[i]));
    pj.push_back(p[i].cast<Jet>());
  }
  // Jet: derivative of the position w.r.t. control point 3 is its basis weight.
  pj[3] = dq::Vector3<Jet>(Jet(p[3].x(), 0), Jet(p[3].y(), 1), Jet(p[3].z(), 2));
  const dq::PoseSpline<float> sf(kv, qf, pf);
  const dq::PoseSpline<Jet> sj(kv, qj, pj);
  for (double t : {0.0, 0.33, 0.8}) {
    const dq::PoseSample<double> e = ref.evaluate(t);
    const dq::PoseSample<float> ef = sf.evaluate(t);
    const dq::PoseSample<Jet> ej = sj.evaluate(t);
    EXPECT_LE(test::angleBetween(dq::quatCast<double>(ef.rotation), e.rotation), 2e-6L);
    EXPECT_LE(test::relativeError(ef.angular_acceleration.cast<double>(), e.angular_acceleration),
              1e-4);
    EXPECT_NEAR(ej.angular_velocity[2].a, e.angular_velocity[2], 1e-13);
    EXPECT_NEAR(ej.position[1].a, e.position[1], 1e-14);
    dq::R3SplineJacobians J;
    ref.positionSpline().evaluate(t, 0, &J);
    const int slot = 3 - J.first_control_point;
    const double w = (slot >= 0 && slot < J.count) ? J.position[slot] : 0.0;
    EXPECT_NEAR(ej.position[1].v[1], w, 1e-15);
    EXPECT_EQ(ej.position[1].v[0], 0.0);
  }
}

}  // namespace
