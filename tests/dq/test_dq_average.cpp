// Dual-quaternion average: two-pose mean = ScLERP midpoint, weighted two-pose mean = ScLERP at
// the weight ratio, the barycentre equation, sign / left / right invariance, result fields,
// pure translations; float and Jet.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ceres/jet.h"
#include "dq/dq_average.h"
#include "dq/sclerp.h"
#include "dq_testing.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using test::kEps;
using test::Vector6d;

double scaleOf(const DualQuaterniond& q) { return std::max(1.0, q.dual().coeffs().norm()); }

// Poses spread around a random centre by twists of angle <= max_angle and translation <= max_t.
std::vector<DualQuaterniond> cluster(std::mt19937_64& rng, int n, double max_angle, double max_t) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const DualQuaterniond centre = test::randomPose(rng, 10.0);
  std::vector<DualQuaterniond> out;
  for (int i = 0; i < n; ++i) {
    out.push_back(centre *
                  DualQuaterniond::exp(test::twist(max_t * u(rng) * test::randomUnit(rng),
                                                   max_angle * u(rng) * test::randomUnit(rng))));
  }
  return out;
}

TEST(DqAverage, TwoPosesGiveSclerpMidpoint) {
  std::mt19937_64 rng(1);
  for (const test::TwistSample& s : test::sampleTwists()) {
    SCOPED_TRACE(s.name);
    if (s.xi.tail<3>().norm() > 2.8)
      continue;  // rotations within < pi/2 of the mean (precondition)
    const DualQuaterniond a = test::randomPose(rng, 5.0);
    const DualQuaterniond b = a * DualQuaterniond::exp(s.xi);
    const dq::DqAverageResult<double> r = dq::dqAverage(std::vector<DualQuaterniond>{a, b});
    EXPECT_TRUE(r.converged);
    EXPECT_TRUE(test::sameDq(r.mean, dq::sclerp(a, b, 0.5), 32 * kEps * scaleOf(b)));
  }
  for (int i = 0; i < 20; ++i) {
    const std::vector<DualQuaterniond> p = cluster(rng, 2, 2.5, 20.0);
    const dq::DqAverageResult<double> r = dq::dqAverage(p);
    EXPECT_TRUE(r.converged);
    EXPECT_LE(r.iterations, 10);
    EXPECT_TRUE(test::sameDq(r.mean, dq::sclerp(p[0], p[1], 0.5), 32 * kEps * scaleOf(p[1])));
  }
}

TEST(DqAverage, WeightedTwoPosesGiveSclerpAtWeightRatio) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 20; ++i) {
    const std::vector<DualQuaterniond> p = cluster(rng, 2, 2.0, 5.0);
    for (double t : {0.0, 0.2, 0.5, 0.8, 1.0}) {
      const std::vector<double> w = {2 * (1 - t), 2 * t};
      const dq::DqAverageResult<double> r = dq::dqAverage(p, w);
      EXPECT_TRUE(r.converged) << t;
      EXPECT_TRUE(test::sameDq(r.mean, dq::sclerp(p[0], p[1], t), 32 * kEps * scaleOf(p[1]))) << t;
    }
  }
}

TEST(DqAverage, SolvesBarycentreEquation) {
  // sum_i w_i log(m^-1 q_i) = 0 at the mean.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uw(0.1, 2.0);
  for (int k = 0; k < 10; ++k) {
    const std::vector<DualQuaterniond> p = cluster(rng, 10, 1.2, 3.0);
    std::vector<double> w;
    for (size_t i = 0; i < p.size(); ++i) w.push_back(uw(rng));
    const dq::DqAverageResult<double> r = dq::dqAverage(p, w);
    EXPECT_TRUE(r.converged);
    Vector6d sum = Vector6d::Zero();
    double spread = 1.0;
    for (size_t i = 0; i < p.size(); ++i) {
      const Vector6d xi = (r.mean.inverse() * p[i]).log();
      sum += w[i] * xi;
      spread = std::max(spread, xi.norm());
    }
    EXPECT_LE(sum.norm(), 64 * kEps * spread * 10);
    EXPECT_LE(r.final_step_norm, dq::DqAverageOptions<double>{}.tolerance * spread);
  }
}

TEST(DqAverage, SignLeftAndRightInvariant) {
  std::mt19937_64 rng(4);
  for (int k = 0; k < 10; ++k) {
    const std::vector<DualQuaterniond> p = cluster(rng, 8, 1.0, 2.0);
    const DualQuaterniond m = dq::dqAverage(p).mean;
    std::vector<DualQuaterniond> flipped = p;
    for (size_t i = 0; i < p.size(); i += 2) flipped[i] = -flipped[i];
    EXPECT_TRUE(test::sameDq(dq::dqAverage(flipped).mean, m, 32 * kEps * scaleOf(m)));
    const DualQuaterniond c = test::randomPose(rng, 10.0);
    std::vector<DualQuaterniond> left, right;
    for (const DualQuaterniond& q : p) {
      left.push_back(c * q);
      right.push_back(q * c);
    }
    const double tol_l = 64 * kEps * scaleOf(DualQuaterniond(c * m));
    const double tol_r = 64 * kEps * scaleOf(DualQuaterniond(m * c));
    EXPECT_TRUE(test::sameDq(dq::dqAverage(left).mean, DualQuaterniond(c * m), tol_l));
    EXPECT_TRUE(test::sameDq(dq::dqAverage(right).mean, DualQuaterniond(m * c), tol_r));
  }
}

TEST(DqAverage, IdenticalPosesConvergeImmediately) {
  std::mt19937_64 rng(5);
  const DualQuaterniond q = test::randomPose(rng, 3.0);
  const std::vector<DualQuaterniond> p(6, q);
  const dq::DqAverageResult<double> r = dq::dqAverage(p);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_LE(r.final_step_norm, 8 * kEps);
  EXPECT_TRUE(test::sameDq(r.mean, q, 8 * kEps * scaleOf(q)));
  // A single pose is its own mean.
  EXPECT_TRUE(
      test::sameDq(dq::dqAverage(std::vector<DualQuaterniond>{q}).mean, q, 8 * kEps * scaleOf(q)));
}

TEST(DqAverage, IterationLimitAndDlbStart) {
  std::mt19937_64 rng(6);
  const std::vector<DualQuaterniond> p = cluster(rng, 10, 2.0, 5.0);
  dq::DqAverageOptions<double> opt;
  opt.max_iterations = 0;
  const dq::DqAverageResult<double> r0 = dq::dqAverage(p, opt);
  EXPECT_EQ(r0.iterations, 0);
  EXPECT_FALSE(r0.converged);
  EXPECT_EQ(r0.final_step_norm, 0.0);
  const std::vector<double> ones(p.size(), 1.0);
  EXPECT_TRUE(test::sameDq(r0.mean, dq::dlb(p, ones), 4 * kEps * scaleOf(r0.mean)));
  opt.max_iterations = 1;
  const dq::DqAverageResult<double> r1 = dq::dqAverage(p, opt);
  EXPECT_EQ(r1.iterations, 1);
  EXPECT_FALSE(r1.converged);  // DLB is not the exponential barycentre for spread data
  EXPECT_GT(r1.final_step_norm, 1e-6);
  const dq::DqAverageResult<double> full = dq::dqAverage(p);
  EXPECT_TRUE(full.converged);
  EXPECT_GT(full.iterations, 1);
  EXPECT_LT(full.iterations, 20);
}

TEST(DqAverage, PureTranslationsGiveArithmeticMean) {
  std::mt19937_64 rng(7);
  std::vector<DualQuaterniond> p;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < 9; ++i) {
    const Eigen::Vector3d t = 1e3 * test::randomUnit(rng);
    p.push_back(DualQuaterniond::fromTranslation(t));
    mean += t / 9.0;
  }
  const dq::DqAverageResult<double> r = dq::dqAverage(p);
  EXPECT_TRUE(r.converged);
  EXPECT_LE((r.mean.translation() - mean).norm(), 16 * kEps * 1e3);
  EXPECT_EQ(r.mean.real().vec(), Eigen::Vector3d::Zero());
}

TEST(DqAverage, FloatInstantiation) {
  const double feps = std::numeric_limits<float>::epsilon();
  std::mt19937_64 rng(8);
  const std::vector<DualQuaterniond> p = cluster(rng, 2, 1.5, 2.0);
  const std::vector<dq::DualQuaternionf> pf = {p[0].cast<float>(), p[1].cast<float>()};
  const dq::DqAverageResult<float> r = dq::dqAverage(pf);
  EXPECT_TRUE(r.converged);
  EXPECT_TRUE(test::sameDq(r.mean, dq::sclerp(pf[0], pf[1], 0.5f), 32 * feps * scaleOf(p[1])));
}

TEST(DqAverage, JetInstantiation) {
  // Derivative of the two-pose mean w.r.t. the weight of the second pose equals the ScLERP
  // time derivative at t = w1 / (w0 + w1).
  using Jet = ceres::Jet<double, 1>;
  std::mt19937_64 rng(9);
  const std::vector<DualQuaterniond> p = cluster(rng, 2, 1.5, 2.0);
  const std::vector<dq::DualQuaternion<Jet>> pj = {p[0].cast<Jet>(), p[1].cast<Jet>()};
  const double t = 0.3;
  const std::vector<Jet> w = {Jet(1.0 - t), Jet(t, 0)};
  const dq::DqAverageResult<Jet> r = dq::dqAverage(pj, w);
  EXPECT_TRUE(r.converged);
  // d/dw1 of sclerp(p0, p1, w1 / (1 - t + w1)) at w1 = t: d tau / d w1 = (1 - t) / 1.
  const Eigen::Matrix<Jet, 8, 1> ref = dq::sclerp(pj[0], pj[1], Jet(t, 0)).coeffs();
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR(r.mean.coeffs()[k].a, ref[k].a, 32 * kEps * scaleOf(p[1]));
    EXPECT_NEAR(r.mean.coeffs()[k].v[0], (1.0 - t) * ref[k].v[0], 1e-10);
  }
}

}  // namespace
