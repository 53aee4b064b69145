// fusion/fit/solver/noise_estimation.h: the robust scale, the lag-one autocorrelation, the
// whiteness inflation's root search and the banded SPD matrix with the band of its inverse (against
// Eigen's dense inverse).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "fusion/fit/solver/noise_estimation.h"

using namespace dqpose;

namespace {

TEST(RobustScale, GaussianScaleIgnoringOutliersAndSign) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 2.0);
  std::vector<double> v(20000);
  for (double& x : v) x = n(rng);
  EXPECT_NEAR(fusion::robustScale(v), 2.0, 0.05 * 2.0);
  std::vector<double> neg = v;
  for (double& x : neg) x = -x;
  EXPECT_DOUBLE_EQ(fusion::robustScale(neg), fusion::robustScale(v));
  // 10 % gross outliers move the median of |x| to the 0.5 / 0.9 quantile of the inliers' |x|:
  // 1.4826 * 0.7647 sigma = 1.134 sigma (bounded; the mean square would be ~1e5 sigma).
  for (std::size_t k = 0; k < v.size(); k += 10) v[k] = 1e6;
  EXPECT_NEAR(fusion::robustScale(v), 1.134 * 2.0, 0.05 * 2.0);
  EXPECT_EQ(fusion::robustScale({}), 0.0);
}

TEST(LagOneAutocorrelation, WhiteAr1AndMaskedPairs) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  const std::size_t m = 20000;
  std::vector<Eigen::Vector3d> white(m), ar(m);
  for (std::size_t k = 0; k < m; ++k) {
    white[k] = Eigen::Vector3d(n(rng), n(rng), n(rng));
    ar[k] =
        k == 0 ? white[k] : Eigen::Vector3d(0.8 * ar[k - 1] + 0.6 * white[k]);  // stationary var 1
  }
  const std::vector<char> all(m, 1);
  EXPECT_NEAR(fusion::lagOneAutocorrelation(white, all), 0.0, 0.02);
  EXPECT_NEAR(fusion::lagOneAutocorrelation(ar, all), 0.8, 0.02);
  // Only the pairs marked count: white pairs in an AR series give the AR value, a mask that
  // keeps fewer than 10 pairs gives 0.
  std::vector<char> few(m, 0);
  for (std::size_t k = 0; k < 9; ++k) few[k] = 1;
  EXPECT_EQ(fusion::lagOneAutocorrelation(ar, few), 0.0);
  // Alternating sign: rho = -1.
  std::vector<Eigen::Vector3d> alt(100);
  for (std::size_t k = 0; k < alt.size(); ++k)
    alt[k] = Eigen::Vector3d::Constant(k % 2 ? 1.0 : -1.0);
  EXPECT_NEAR(fusion::lagOneAutocorrelation(alt, std::vector<char>(alt.size(), 1)), -1.0, 0.02);
}

/// rho(log10 f) = slope * (root - log10 f): monotone decreasing, as the header assumes.
double model(double log10_f, double root, double slope) { return slope * (root - log10_f); }

TEST(WhitenessInflation, FindsTheRootWithinRoundsAndStaysInRange) {
  for (double root : {0.3, 1.0, 1.4, 2.2}) {
    for (double slope : {0.2, 0.6, 1.5}) {
      SCOPED_TRACE(testing::Message() << "root " << root << " slope " << slope);
      fusion::WhitenessInflation f;
      EXPECT_DOUBLE_EQ(f.factor(), 10.0);  // the documented start
      for (int round = 0; round < 8; ++round) f.update(model(f.log10Factor(), root, slope));
      EXPECT_NEAR(f.log10Factor(), root, 0.02);
    }
  }
  // Roots outside [1, 316] end on the bounds.
  fusion::WhitenessInflation low, high;
  for (int round = 0; round < 8; ++round) {
    low.update(model(low.log10Factor(), -1.0, 0.5));
    high.update(model(high.log10Factor(), 4.0, 0.5));
  }
  EXPECT_DOUBLE_EQ(low.factor(), 1.0);
  EXPECT_NEAR(high.factor(), std::pow(10.0, 2.5), 1e-9);
  // A step never jumps more than a decade, and update returns the relative change.
  fusion::WhitenessInflation f;
  const double change = f.update(5.0);
  EXPECT_NEAR(f.log10Factor(), 2.0, 1e-12);
  EXPECT_NEAR(change, 9.0, 1e-9);
  EXPECT_DOUBLE_EQ(f.lastRho(), 5.0);
}

TEST(WhitenessInflation, NoisyRhoStaysInsideTheBracket) {
  // rho measured with noise (the other estimates move between rounds): once the root is
  // bracketed, the factor stays between the newest points on either side.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.05);
  fusion::WhitenessInflation f;
  for (int round = 0; round < 12; ++round) {
    f.update(model(f.log10Factor(), 1.3, 0.5) + n(rng));
    EXPECT_GE(f.log10Factor(), 0.0);
    EXPECT_LE(f.log10Factor(), 2.5);
  }
  EXPECT_NEAR(f.log10Factor(), 1.3, 0.25);
}

TEST(WhitenessInflation, DisabledIsOneAndInert) {
  fusion::WhitenessInflation f;
  f.disable();
  EXPECT_FALSE(f.enabled());
  EXPECT_DOUBLE_EQ(f.factor(), 1.0);
  EXPECT_EQ(f.update(0.9), 0.0);
  EXPECT_DOUBLE_EQ(f.factor(), 1.0);
}

TEST(BandedSpd, InverseBandMatchesTheDenseInverse) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int b : {0, 1, 3}) {
    SCOPED_TRACE(b);
    const int n = 25;
    fusion::BandedSpd a(n, b);
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
    for (int first = 0; first + b + 1 <= n; ++first) {  // sum of rank-one bands: SPD
      std::vector<double> v(static_cast<std::size_t>(b + 1));
      for (double& x : v) x = u(rng);
      const double w = 0.5 + 0.5 * (u(rng) + 1.0);
      a.addOuter(first, v.data(), b + 1, w);
      Eigen::Map<Eigen::VectorXd> vm(v.data(), b + 1);
      dense.block(first, first, b + 1, b + 1) += w * vm * vm.transpose();
    }
    for (int i = 0; i < n; ++i) {
      a.add(i, i, 0.3);
      dense(i, i) += 0.3;
    }
    if (b > 0) {
      a.add(4, 5, 0.1);
      dense(4, 5) += 0.1;
      dense(5, 4) += 0.1;
    }
    a.factorAndInvert();
    const Eigen::MatrixXd inv = dense.inverse();
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - b); j <= i; ++j)
        EXPECT_NEAR(a.inverse(i, j), inv(i, j), 1e-10 * inv.norm()) << i << "," << j;
    std::vector<double> q(static_cast<std::size_t>(b + 1));
    for (double& x : q) x = u(rng);
    Eigen::Map<Eigen::VectorXd> qm(q.data(), b + 1);
    EXPECT_NEAR(a.inverseQuadratic(7, q.data(), b + 1), qm.dot(inv.block(7, 7, b + 1, b + 1) * qm),
                1e-10 * inv.norm());
    Eigen::MatrixXd g = Eigen::MatrixXd::Random(b + 1, b + 1);
    g = (g + g.transpose()).eval();
    EXPECT_NEAR(a.inverseTrace(3, g.data(), b + 1),
                (g.array() * inv.block(3, 3, b + 1, b + 1).array()).sum(), 1e-10 * inv.norm());
  }
}

}  // namespace
