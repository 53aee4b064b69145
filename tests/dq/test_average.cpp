// Tests of dq/average.h: two-point means equal slerp midpoints (Karcher: the weighted slerp),
// weights (zero, duplicates, scaling), antipodal inputs, q_i -> -q_i and left/right
// invariance, result diagnostics, the non-unique case, float and Jet gradients vs central
// differences.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <random>
#include <vector>

#include "dq/average.h"
#include "dq/distance.h"
#include "dq/hemisphere.h"
#include "support/numdiff.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using Qd = Eigen::Quaterniond;
constexpr double kEps = DBL_EPSILON;

std::vector<Qd> cluster(std::mt19937_64& rng, int n, double spread) {
  const Qd c = test::randomQuat(rng);
  std::vector<Qd> qs;
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < n; ++i) {
    Qd q = c * dq::quatExp(Eigen::Vector3d(spread * u(rng) * test::randomUnit(rng)));
    q.coeffs() /= q.coeffs().norm();
    qs.push_back(i % 3 == 1 ? dq::negated(q) : q);
  }
  return qs;
}

TEST(Average, TwoPointsAreTheSlerpMidpoint) {
  std::mt19937_64 rng(3);
  for (double theta : {0.0, 1e-12, 1e-8, std::sqrt(kEps), 1e-4, 0.5, 2.0, M_PI - 1e-3}) {
    const Qd a = test::randomQuat(rng);
    Qd b = a * dq::quatExp(Eigen::Vector3d(theta * test::randomUnit(rng)));
    b.coeffs() /= b.coeffs().norm();
    for (const Qd& bb : {b, dq::negated(b)}) {
      const std::vector<Qd> qs = {a, bb};
      const Qd mid = dq::slerp(a, bb, 0.5);
      const dq::MeanResult<double> m = dq::markleyMean(qs);
      const dq::MeanResult<double> k = dq::karcherMean(qs);
      // The eigenvector is conditioned by the eigen-gap 2 |a . b| (-> 0 as theta -> pi).
      EXPECT_TRUE(test::sameRotation(m.mean, mid,
                                     8 * kEps * std::max(1.0, 1.0 / (2 * std::fabs(a.dot(bb))))))
          << theta;
      EXPECT_TRUE(test::sameRotation(k.mean, mid, 8 * kEps)) << theta;
      EXPECT_GE(m.mean.dot(a), 0.0);
      EXPECT_GE(k.mean.dot(a), 0.0);
      EXPECT_TRUE(k.converged);
      EXPECT_EQ(m.iterations, 1);
    }
  }
}

TEST(Average, KarcherTwoPointWeightsAreSlerp) {
  std::mt19937_64 rng(4);
  const Qd a = test::randomQuat(rng);
  const Qd b = a * dq::quatExp(Eigen::Vector3d(1.7 * test::randomUnit(rng)));
  for (double wb : {0.0, 0.1, 0.5, 3.0}) {
    const std::vector<double> w = {1.0, wb};
    const dq::MeanResult<double> k = dq::karcherMean(std::vector<Qd>{a, b}, w);
    EXPECT_TRUE(test::sameRotation(k.mean, dq::slerp(a, b, wb / (1.0 + wb)), 1e-14)) << wb;
    EXPECT_TRUE(k.converged);
  }
}

TEST(Average, Weights) {
  std::mt19937_64 rng(5);
  const std::vector<Qd> qs = cluster(rng, 5, 0.8);
  const std::vector<double> w = {1, 2, 0, 1, 3};
  // Integer weights = duplicated inputs; zero weight = input removed.
  std::vector<Qd> dup;
  for (std::size_t i = 0; i < qs.size(); ++i) {
    for (int r = 0; r < static_cast<int>(w[i]); ++r) dup.push_back(qs[i]);
  }
  std::vector<double> scaled = w;
  for (double& x : scaled) x *= 7.5;
  for (int method = 0; method < 2; ++method) {
    const auto mean = [&](const std::vector<Qd>& q, const std::vector<double>& ww) {
      return method == 0 ? dq::markleyMean(q, ww).mean : dq::karcherMean(q, ww).mean;
    };
    const Qd m = mean(qs, w);
    EXPECT_TRUE(test::sameRotation(m, mean(dup, {}), 1e-14));
    EXPECT_TRUE(test::sameRotation(m, mean(qs, scaled), 1e-14));
    EXPECT_FALSE(test::sameRotation(m, mean(qs, {}), 1e-6));  // the weights matter
  }
}

TEST(Average, SignAndGroupInvariance) {
  std::mt19937_64 rng(6);
  const std::vector<Qd> qs = cluster(rng, 10, 1.0);
  const Qd L = test::randomQuat(rng), R = test::randomQuat(rng);
  std::vector<Qd> moved, flipped;
  for (std::size_t i = 0; i < qs.size(); ++i) {
    moved.push_back(L * qs[i] * R);
    flipped.push_back(i % 2 ? dq::negated(qs[i]) : qs[i]);
  }
  const dq::MeanResult<double> m = dq::markleyMean(qs), k = dq::karcherMean(qs);
  EXPECT_TRUE(test::sameRotation(dq::markleyMean(moved).mean, Qd(L * m.mean * R), 1e-14));
  EXPECT_TRUE(test::sameRotation(dq::karcherMean(moved).mean, Qd(L * k.mean * R), 1e-14));
  EXPECT_TRUE(test::sameRotation(dq::markleyMean(flipped).mean, m.mean, 1e-14));
  EXPECT_TRUE(test::sameRotation(dq::karcherMean(flipped).mean, k.mean, 1e-14));
  // Karcher: a stationary point of sum theta_i^2, and close to (not equal to) Markley.
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (const Qd& q : qs) g += dq::quatLog(Qd(k.mean.conjugate() * q));
  EXPECT_LE(g.norm() / qs.size(), 1e-14);
  EXPECT_LE(k.residual, 1e-14);
  EXPECT_TRUE(k.converged);
  EXPECT_LE(k.step_norm, 32 * kEps);
  EXPECT_GE(k.iterations, 1);
  EXPECT_LT(dq::geodesicAngle(k.mean, m.mean), 0.05);
  EXPECT_GT(dq::geodesicAngle(k.mean, m.mean), 1e-6);
}

TEST(Average, AntipodalIdenticalAndDegenerate) {
  std::mt19937_64 rng(7);
  const Qd q = test::randomQuat(rng);
  const std::vector<Qd> pm = {q, dq::negated(q), q};
  const dq::MeanResult<double> m = dq::markleyMean(pm), k = dq::karcherMean(pm);
  EXPECT_TRUE(test::sameRotation(m.mean, q, 4 * kEps));
  EXPECT_TRUE(test::sameRotation(k.mean, q, 4 * kEps));
  EXPECT_LE(m.residual, 4 * kEps);
  EXPECT_TRUE(m.converged);
  EXPECT_TRUE(test::sameRotation(dq::markleyMean(std::vector<Qd>{q}).mean, q, 2 * kEps));
  // Identity and a half turn: two means are equally good, not unique.
  const std::vector<Qd> half = {Qd::Identity(), dq::quatFromXyzw(1.0, 0.0, 0.0, 0.0)};
  EXPECT_FALSE(dq::markleyMean(half).converged);
  // max_iterations = 0 reports no convergence.
  dq::KarcherOptions opt;
  opt.max_iterations = 0;
  const dq::MeanResult<double> k0 = dq::karcherMean(cluster(rng, 4, 1.0), {}, opt);
  EXPECT_FALSE(k0.converged);
  EXPECT_EQ(k0.iterations, 0);
}

TEST(Average, FloatAndJet) {
  std::mt19937_64 rng(8);
  const std::vector<Qd> qs = cluster(rng, 6, 0.7);
  std::vector<Eigen::Quaternionf> qf;
  for (const Qd& q : qs) qf.push_back(dq::quatCast<float>(q));
  const dq::MeanResult<float> kf = dq::karcherMean(qf);
  EXPECT_TRUE(kf.converged);
  EXPECT_TRUE(test::sameRotation(dq::quatCast<double>(kf.mean), dq::karcherMean(qs).mean,
                                 16 * FLT_EPSILON));
  // Jet gradients of both means with respect to a rotation vector applied to input 2.
  using J = ceres::Jet<double, 3>;
  for (int method = 0; method < 2; ++method) {
    const auto mean_d = [&](const Eigen::VectorXd& x) {
      std::vector<Qd> q = qs;
      q[2] = q[2] * dq::quatExp(Eigen::Vector3d(x));
      const Qd m = method == 0 ? dq::markleyMean(q).mean : dq::karcherMean(q).mean;
      return Eigen::VectorXd(dq::alignedTo(m, qs[0]).coeffs());
    };
    std::vector<Eigen::Quaternion<J>> qj;
    for (const Qd& q : qs) qj.push_back(dq::quatCast<J>(q));
    Eigen::Matrix<J, 3, 1> d;
    for (int i = 0; i < 3; ++i) d[i] = J(0.0, i);
    qj[2] = qj[2] * dq::quatExp(d);
    const Eigen::Quaternion<J> mj =
        method == 0 ? dq::markleyMean(qj).mean : dq::karcherMean(qj).mean;
    Eigen::Matrix<double, 4, 3> Jm;
    for (int r = 0; r < 4; ++r) Jm.row(r) = mj.coeffs()[r].v.transpose();
    const Eigen::MatrixXd J_cd = test::centralDiff(mean_d, Eigen::VectorXd::Zero(3), 1e-6);
    EXPECT_LE(test::relativeError(Jm, J_cd), 1e-8) << "method " << method;
    EXPECT_GT(J_cd.norm(), 1e-3);
  }
}

}  // namespace
