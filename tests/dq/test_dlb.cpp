// Dual-quaternion linear blending: endpoints, midpoint = ScLERP midpoint, same screw axis as
// ScLERP, antipodal inputs, pivots, weighted forms, pure translations, shared rotation, left
// invariance, unit results; float and Jet.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ceres/jet.h"
#include "dq/dlb.h"
#include "dq/sclerp.h"
#include "dq/screw.h"
#include "dq_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using test::kEps;
using test::Vector6d;

std::vector<std::pair<DualQuaterniond, DualQuaterniond>> samplePairs() {
  std::mt19937_64 rng(1);
  std::vector<std::pair<DualQuaterniond, DualQuaterniond>> out;
  for (const test::TwistSample& s : test::sampleTwists()) {
    const DualQuaterniond a = test::randomPose(rng);
    out.emplace_back(a, a * DualQuaterniond::exp(s.xi));
  }
  for (int i = 0; i < 10; ++i) out.emplace_back(test::randomPose(rng), test::randomPose(rng));
  return out;
}

double scaleOf(const DualQuaterniond& q) { return std::max(1.0, q.dual().coeffs().norm()); }

TEST(Dlb, Endpoints) {
  for (const auto& [a, b] : samplePairs()) {
    EXPECT_TRUE(test::sameDq(dq::dlb(a, b, 0.0), a, 4 * kEps * scaleOf(a)));
    const DualQuaterniond b_aligned = a.real().coeffs().dot(b.real().coeffs()) < 0 ? -b : b;
    EXPECT_LE((dq::dlb(a, b, 1.0).coeffs() - b_aligned.coeffs()).cwiseAbs().maxCoeff(),
              4 * kEps * scaleOf(b));
  }
}

TEST(Dlb, MidpointEqualsSclerpMidpoint) {
  for (const auto& [a, b] : samplePairs()) {
    if (std::fabs(a.real().coeffs().dot(b.real().coeffs())) < 1e-6)
      continue;  // pi apart: no unique path
    EXPECT_TRUE(test::sameDq(dq::dlb(a, b, 0.5), dq::sclerp(a, b, 0.5), 64 * kEps * scaleOf(b)));
  }
}

TEST(Dlb, MovesOnTheSclerpScrewAxis) {
  // a^-1 dlb(a, b, t) has the same screw axis (direction and moment) as a^-1 b.
  std::mt19937_64 rng(2);
  for (int i = 0; i < 20; ++i) {
    const DualQuaterniond a = test::randomPose(rng), b = test::randomPose(rng);
    const dq::Screw<double> full = dq::toScrew(DualQuaterniond(a.inverse() * b));
    if (full.angle < 0.1 || full.angle > 3.0) continue;
    for (double t : {0.1, 0.3, 0.7, 0.9}) {
      const dq::Screw<double> part = dq::toScrew(DualQuaterniond(a.inverse() * dq::dlb(a, b, t)));
      EXPECT_LE((part.axis - full.axis).norm(), 1e-12) << t;
      EXPECT_LE((part.moment - full.moment).norm(), 1e-11 * std::max(1.0, full.moment.norm())) << t;
      // Not ScLERP's parametrization away from 1/2 unless pitch and angle are tied: the angle is
      // NLERP's.
      const double nlerp_angle =
          2 * std::atan2(t * std::sin(0.5 * full.angle), (1 - t) + t * std::cos(0.5 * full.angle));
      EXPECT_NEAR(part.angle, nlerp_angle, 1e-13) << t;
    }
  }
}

TEST(Dlb, AntipodalInputs) {
  for (const auto& [a, b] : samplePairs()) {
    for (double t : {0.0, 0.25, 0.5, 1.0}) {
      EXPECT_EQ(dq::dlb(a, b, t).coeffs(), dq::dlb(a, DualQuaterniond(-b), t).coeffs()) << t;
    }
  }
  std::mt19937_64 rng(3);
  std::vector<DualQuaterniond> poses;
  for (int i = 0; i < 5; ++i) {
    poses.push_back(DualQuaterniond::exp(
        test::twist(0.5 * test::randomUnit(rng), 0.6 * test::randomUnit(rng))));
  }
  const std::vector<double> w = {0.1, 0.3, 0.2, 0.25, 0.15};
  const DualQuaterniond ref = dq::dlb(poses, w);
  std::vector<DualQuaterniond> flipped = poses;
  flipped[1] = -flipped[1];
  flipped[3] = -flipped[3];
  EXPECT_TRUE(test::sameDq(dq::dlb(flipped, w), ref, 4 * kEps));
  flipped[0] = -flipped[0];
  EXPECT_TRUE(test::sameDq(dq::dlb(flipped, w), ref, 4 * kEps));
}

TEST(Dlb, WeightedFormMatchesTwoPoseForm) {
  for (const auto& [a, b] : samplePairs()) {
    for (double t : {0.0, 0.2, 0.5, 0.9, 1.0}) {
      const std::vector<DualQuaterniond> poses = {a, b};
      const std::vector<double> w = {1 - t, t};
      EXPECT_TRUE(test::sameDq(dq::dlb(poses, w), dq::dlb(a, b, t), 4 * kEps * scaleOf(b))) << t;
      // Scaling the weights changes nothing.
      const std::vector<double> w3 = {3 * (1 - t), 3 * t};
      EXPECT_TRUE(test::sameDq(dq::dlb(poses, w3), dq::dlb(a, b, t), 4 * kEps * scaleOf(b))) << t;
    }
  }
}

TEST(Dlb, PivotChoice) {
  // The heaviest pivot differs from the first only in the sign of the result.
  std::mt19937_64 rng(4);
  std::vector<DualQuaterniond> poses;
  const DualQuaterniond base = test::randomPose(rng);
  for (int i = 0; i < 6; ++i) {
    DualQuaterniond q = base * DualQuaterniond::exp(
                                   test::twist(test::randomUnit(rng), 0.5 * test::randomUnit(rng)));
    if (i % 2) q = -q;
    poses.push_back(q);
  }
  const std::vector<double> w = {0.1, 0.4, 0.1, 0.2, 0.1, 0.1};
  const DualQuaterniond first = dq::dlb(poses, w, dq::DlbPivot::kFirst);
  const DualQuaterniond heavy = dq::dlb(poses, w, dq::DlbPivot::kHeaviest);
  EXPECT_TRUE(test::sameDq(first, heavy, 4 * kEps * scaleOf(base)));
  EXPECT_GT(heavy.real().coeffs().dot(poses[1].real().coeffs()), 0.0);
  EXPECT_GT(first.real().coeffs().dot(poses[0].real().coeffs()), 0.0);
}

TEST(Dlb, PureTranslationsAverageExactly) {
  std::mt19937_64 rng(5);
  std::vector<DualQuaterniond> poses;
  std::vector<double> w;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double wsum = 0;
  for (int i = 0; i < 7; ++i) {
    const Eigen::Vector3d t = 100.0 * test::randomUnit(rng);
    poses.push_back(DualQuaterniond::fromTranslation(t));
    w.push_back(0.5 + i);
    mean += w.back() * t;
    wsum += w.back();
  }
  mean /= wsum;
  const DualQuaterniond q = dq::dlb(poses, w);
  EXPECT_EQ(q.real().vec(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(q.real().w(), 1.0, kEps);
  EXPECT_LE((q.translation() - mean).norm(), 8 * kEps * 100.0);
}

TEST(Dlb, SharedRotationAveragesTranslations) {
  std::mt19937_64 rng(6);
  const Eigen::Quaterniond r = test::randomQuat(rng);
  const Eigen::Vector3d ta(1, 2, 3), tb(-3, 0.5, 4);
  const DualQuaterniond a = DualQuaterniond::fromRotationTranslation(r, ta);
  const DualQuaterniond b = DualQuaterniond::fromRotationTranslation(r, tb);
  for (double t : {0.0, 0.3, 0.5, 1.0}) {
    const DualQuaterniond q = dq::dlb(a, b, t);
    EXPECT_TRUE(test::sameRotation(q.real(), r, 2 * kEps));
    EXPECT_LE((q.translation() - ((1 - t) * ta + t * tb)).norm(), 16 * kEps * 4.0) << t;
  }
}

TEST(Dlb, LeftAndRightInvariant) {
  std::mt19937_64 rng(7);
  for (const auto& [a, b] : samplePairs()) {
    const DualQuaterniond c = test::randomPose(rng, 5.0);
    for (double t : {0.3, 0.6}) {
      const DualQuaterniond ref = dq::dlb(a, b, t);
      const double scale =
          64 * kEps * std::max(1.0, DualQuaterniond(c * ref).dual().coeffs().norm());
      EXPECT_TRUE(test::sameDq(dq::dlb(DualQuaterniond(c * a), DualQuaterniond(c * b), t),
                               DualQuaterniond(c * ref), scale));
      EXPECT_TRUE(test::sameDq(dq::dlb(DualQuaterniond(a * c), DualQuaterniond(b * c), t),
                               DualQuaterniond(ref * c), scale));
    }
  }
}

TEST(Dlb, ResultIsUnit) {
  for (const auto& [a, b] : samplePairs()) {
    for (double t : {0.1, 0.5, 0.77}) {
      const DualQuaterniond q = dq::dlb(a, b, t);
      const auto ql = q.cast<long double>();
      EXPECT_NEAR(q.real().coeffs().norm(), 1.0, 2 * kEps);
      EXPECT_LE(std::fabs(static_cast<double>(ql.real().coeffs().dot(ql.dual().coeffs()))),
                2 * kEps * scaleOf(q));
    }
  }
}

TEST(Dlb, FloatInstantiation) {
  const double feps = std::numeric_limits<float>::epsilon();
  std::mt19937_64 rng(8);
  for (int i = 0; i < 20; ++i) {
    const DualQuaterniond ad = test::randomPose(rng), bd = test::randomPose(rng);
    const dq::DualQuaternionf a = ad.cast<float>(), b = bd.cast<float>();
    const std::vector<dq::DualQuaternionf> poses = {a, b};
    const std::vector<float> w = {0.4f, 0.6f};
    EXPECT_TRUE(test::sameDq(dq::dlb(a, b, 0.6f).cast<double>(),
                             dq::dlb(a.cast<double>(), b.cast<double>(), 0.6), 16 * feps * 4));
    EXPECT_TRUE(test::sameDq(dq::dlb(poses, w), dq::dlb(a, b, 0.6f), 8 * feps * 4));
  }
}

TEST(Dlb, JetDerivativeInWeights) {
  using Jet = ceres::Jet<double, 1>;
  std::mt19937_64 rng(9);
  for (int i = 0; i < 10; ++i) {
    const DualQuaterniond a = test::randomPose(rng), b = test::randomPose(rng);
    for (double t : {0.0, 0.4, 1.0}) {
      const Eigen::Matrix<Jet, 8, 1> c = dq::dlb(a.cast<Jet>(), b.cast<Jet>(), Jet(t, 0)).coeffs();
      const auto f = [&](double s) { return Eigen::VectorXd(dq::dlb(a, b, s).coeffs()); };
      const Eigen::VectorXd d = test::centralDiff1(f, t, 1e-6);
      for (int k = 0; k < 8; ++k) EXPECT_NEAR(c[k].v[0], d[k], 1e-8 * std::max(1.0, d.norm())) << t;
    }
  }
}

}  // namespace
