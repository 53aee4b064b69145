// R3 cumulative B-spline segments: velocity / acceleration and control-point weights.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "ceres/jet.h"
#include "dq/spline/basis.h"
#include "dq/spline/r3_segment.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::CumulativeBasis;
using dq::KnotVector;
using dq::R3Jacobians;
using dq::R3Sample;
using Eigen::Vector3d;

KnotVector wildKnots(int k, int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t{0.0};
  for (int i = 1; i < n + k; ++i)
    t.push_back(t.back() + (i % 2 ? 1e-3 * (1 + u(rng)) : 0.5 + 0.5 * u(rng)));
  return KnotVector::nonUniform(k, t);
}

std::vector<Vector3d> randomPoints(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 2.0);
  std::vector<Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(g(rng), g(rng), g(rng));
  return p;
}

template <int K>
std::array<Vector3d, K> segmentCtrl(const std::vector<Vector3d>& p, int s) {
  std::array<Vector3d, K> c;
  for (int j = 0; j < K; ++j) c[j] = p[s + j];
  return c;
}

template <int K>
R3Sample<double> evalAt(const KnotVector& kv, const std::vector<Vector3d>& p, int s, double t,
                        int derivs = 2, R3Jacobians<K>* jac = nullptr) {
  return dq::r3SegmentEvaluate<K, double>(segmentCtrl<K>(p, s), kv.basis<K>(s, t, derivs), derivs,
                                          jac);
}

template <int K>
void derivativesAndWeightsForOrder(const KnotVector& kv, const std::vector<Vector3d>& p) {
  double gap = kv.tMax() - kv.tMin();
  for (int i = 0; i + 1 < kv.numKnots(); ++i) gap = std::min(gap, kv.knot(i + 1) - kv.knot(i));
  const double h = 1e-3 * gap;
  for (int s = 0; s < kv.numSegments(); ++s) {
    for (double f : {0.0, 0.4, 1.0}) {
      const double t = kv.segmentStart(s) + f * (kv.segmentEnd(s) - kv.segmentStart(s));
      R3Jacobians<K> J;
      const R3Sample<double> e = evalAt<K>(kv, p, s, t, 2, &J);
      auto d4 = [&](auto get) {
        return Vector3d((-get(t + 2 * h) + 8 * get(t + h) - 8 * get(t - h) + get(t - 2 * h)) /
                        (12 * h));
      };
      const Vector3d v_fd =
          d4([&](double x) { return Vector3d(evalAt<K>(kv, p, s, x, 0).position); });
      const Vector3d a_fd =
          d4([&](double x) { return Vector3d(evalAt<K>(kv, p, s, x, 1).velocity); });
      SCOPED_TRACE(testing::Message() << "K=" << K << " s=" << s << " f=" << f);
      EXPECT_LE(test::relativeError(e.velocity, v_fd), 1e-9);
      // Scale of the second derivative: |v| / gap (K = 2 has a = 0 and rounding-level differences).
      const double ascale = std::max({1.0, e.acceleration.norm(), e.velocity.norm() / gap});
      EXPECT_LE((e.acceleration - a_fd).norm(), 1e-9 * ascale);
      // The weights are the Jacobians and reproduce the outputs: sum_i w_i p_i.
      Vector3d pos = Vector3d::Zero(), vel = Vector3d::Zero(), acc = Vector3d::Zero();
      for (int i = 0; i < K; ++i) {
        pos += J.positionMatrix(i) * p[s + i];
        vel += J.velocityMatrix(i) * p[s + i];
        acc += J.accelerationMatrix(i) * p[s + i];
        // A unit move of control point i moves the outputs by exactly the weights.
        std::vector<Vector3d> moved = p;
        moved[s + i] += Vector3d(0.0, 1.0, 0.0);
        const R3Sample<double> m = evalAt<K>(kv, moved, s, t);
        EXPECT_NEAR(m.position.y() - e.position.y(), J.position[i], 1e-12);
        EXPECT_NEAR(m.velocity.y() - e.velocity.y(), J.velocity[i],
                    1e-9 * std::max(1.0, std::abs(J.velocity[i])));
        EXPECT_NEAR(m.acceleration.y() - e.acceleration.y(), J.acceleration[i],
                    1e-9 * std::max(1.0, std::abs(J.acceleration[i])));
        EXPECT_EQ(m.position.x(), e.position.x());
      }
      EXPECT_LE(test::relativeError(pos, e.position), 1e-13);
      EXPECT_LE(test::relativeError(vel, e.velocity), 1e-12);
      EXPECT_LE(test::relativeError(acc, e.acceleration), 1e-12);
    }
  }
}

template <int K>
void derivativesForOrder() {
  std::mt19937_64 rng(30 + K);
  const int n = 2 * K + 1;
  derivativesAndWeightsForOrder<K>(KnotVector::uniform(K, -1.0, 0.3, n), randomPoints(n, rng));
  derivativesAndWeightsForOrder<K>(wildKnots(K, n, rng), randomPoints(n, rng));
}

TEST(R3Spline, DerivativesAndJacobiansMatchDifferences) {
  derivativesForOrder<2>();
  derivativesForOrder<3>();
  derivativesForOrder<4>();
  derivativesForOrder<5>();
  derivativesForOrder<6>();
}

/// Linear precision: control points on a line at the Greville abscissae reproduce the line.
template <int K>
void linearPrecisionForOrder() {
  std::mt19937_64 rng(50 + K);
  const KnotVector kv = wildKnots(K, 2 * K + 1, rng);
  const Vector3d a(1.0, -2.0, 0.5), b(0.3, 0.7, -1.1);
  std::vector<Vector3d> p;
  for (int c = 0; c < kv.numControlPoints(); ++c) {
    double xi = 0.0;
    for (int l = c + 1; l < c + K; ++l) xi += kv.knot(l);
    p.push_back(a + b * (xi / (K - 1)));
  }
  for (int s = 0; s < kv.numSegments(); ++s) {
    for (double f : {0.0, 0.5, 1.0}) {
      const double t = kv.segmentStart(s) + f * (kv.segmentEnd(s) - kv.segmentStart(s));
      const R3Sample<double> e = evalAt<K>(kv, p, s, t);
      EXPECT_LE((e.position - (a + b * t)).norm(), 1e-13) << "K=" << K;
      EXPECT_LE((e.velocity - b).norm(), 1e-9) << "K=" << K;
      EXPECT_LE(e.acceleration.norm(), 1e-5) << "K=" << K;  // relative to 1/gap^2 ~ 1e6
    }
  }
}

TEST(R3Spline, LinearMotionIsReproduced) {
  linearPrecisionForOrder<2>();
  linearPrecisionForOrder<3>();
  linearPrecisionForOrder<4>();
  linearPrecisionForOrder<6>();
}

/// C^(K-2): the pieces meeting at a knot are polynomials whose difference is c (t - tau)^(K-1)
/// with c != 0: D(h) / h^(K-1) is the same for every h.
template <int K>
void continuityForOrder() {
  std::mt19937_64 rng(70 + K);
  const int n = 2 * K + 2;
  for (const KnotVector& kv : {KnotVector::uniform(K, 0.0, 0.5, n), wildKnots(K, n, rng)}) {
    const std::vector<Vector3d> p = randomPoints(n, rng);
    for (int s = 1; s < kv.numSegments(); ++s) {
      const double tau = kv.segmentStart(s);
      const double len = std::max(kv.segmentEnd(s) - tau, tau - kv.segmentStart(s - 1));
      auto diff = [&](double h) {
        return Vector3d(evalAt<K>(kv, p, s - 1, tau + h, 0).position -
                        evalAt<K>(kv, p, s, tau + h, 0).position);
      };
      const Vector3d c1 = diff(0.5 * len) / std::pow(0.5 * len, K - 1);
      const Vector3d c2 = diff(-0.3 * len) / std::pow(-0.3 * len, K - 1);
      const Vector3d c3 = diff(1.1 * len) / std::pow(1.1 * len, K - 1);
      SCOPED_TRACE(testing::Message() << "K=" << K << " knot " << s);
      EXPECT_GT(c1.norm(), 1e-6) << "the (K-1)-th derivative jumps";
      EXPECT_LE((c1 - c2).norm(), 1e-8 * c1.norm());
      EXPECT_LE((c1 - c3).norm(), 1e-8 * c1.norm());
      EXPECT_LE(diff(0.0).norm(), 1e-14);
    }
  }
}

TEST(R3Spline, ContinuityAcrossKnotsIsCkMinus2) {
  continuityForOrder<2>();
  continuityForOrder<3>();
  continuityForOrder<4>();
  continuityForOrder<5>();
  continuityForOrder<6>();
}

TEST(R3Spline, ConstantControlPointsGiveAConstantPosition) {
  const Vector3d c(1.5, -2.0, 3.25);
  const std::array<Vector3d, 5> ctrl{c, c, c, c, c};
  for (double u : {0.0, 0.3, 1.0}) {
    const R3Sample<double> e =
        dq::r3SegmentEvaluate<5, double>(ctrl, dq::uniformCumulativeBasis<5>(u, 7.0));
    EXPECT_EQ(e.position, c);
    EXPECT_EQ(e.velocity.norm(), 0.0);
    EXPECT_EQ(e.acceleration.norm(), 0.0);
  }
}

TEST(R3Spline, RequestedOutputsPointerOverloadAndScalarTypes) {
  std::mt19937_64 rng(3);
  const std::vector<Vector3d> p = randomPoints(4, rng);
  const auto c = segmentCtrl<4>(p, 0);
  const CumulativeBasis<4> b = dq::uniformCumulativeBasis<4>(0.7, 3.0);
  R3Jacobians<4> J0, J2;
  const R3Sample<double> e2 = dq::r3SegmentEvaluate<4, double>(c, b, 2, &J2);
  const R3Sample<double> e0 = dq::r3SegmentEvaluate<4, double>(c, b, 0, &J0);
  EXPECT_EQ(e0.position, e2.position);
  EXPECT_EQ(e0.velocity.norm(), 0.0);
  EXPECT_EQ(J0.position, J2.position);
  EXPECT_EQ(J0.velocity[1], 0.0);
  const double* ptrs[4] = {c[0].data(), c[1].data(), c[2].data(), c[3].data()};
  const R3Sample<double> ep = dq::r3SegmentEvaluate<4, double>(ptrs, b, 2);
  EXPECT_EQ(ep.acceleration, e2.acceleration);
  // float
  std::array<Eigen::Vector3f, 4> cf;
  for (int i = 0; i < 4; ++i) cf[i] = c[i].cast<float>();
  const R3Sample<float> ef = dq::r3SegmentEvaluate<4, float>(cf, b, 2);
  EXPECT_LE(test::relativeError(ef.acceleration.cast<double>(), e2.acceleration), 1e-5);
  // Jet: derivative w.r.t. control point 2's z is the weight.
  using Jet = ceres::Jet<double, 1>;
  std::array<dq::Vector3<Jet>, 4> cj;
  for (int i = 0; i < 4; ++i) cj[i] = c[i].cast<Jet>();
  cj[2].z().v[0] = 1.0;
  const R3Sample<Jet> ej = dq::r3SegmentEvaluate<4, Jet>(cj, b, 2);
  EXPECT_NEAR(ej.position.z().v[0], J2.position[2], 1e-15);
  EXPECT_NEAR(ej.acceleration.z().v[0], J2.acceleration[2], 1e-13);
  EXPECT_EQ(ej.position.x().v[0], 0.0);
}

}  // namespace
