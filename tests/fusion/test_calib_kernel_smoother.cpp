// Gaussian kernel smoothing (fusion/calib/kernel_smoother.h): exact moments on polynomials,
// the closed forms on sinusoids, derivatives against central differences, large offsets,
// irregular sampling, coverage and dropouts.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "fusion/calib/kernel_smoother.h"

using namespace dqpose;

namespace {

using fusion::calib::applyKernel;
using fusion::calib::KernelSmoother;
using fusion::calib::KernelWeights;
using V1 = Eigen::Matrix<double, 1, 1>;

std::vector<double> uniformTimes(double begin, double end, double dt) {
  std::vector<double> t;
  for (int k = 0; begin + k * dt <= end + 1e-12; ++k) t.push_back(begin + k * dt);
  return t;
}

template <typename F>
std::vector<V1> sample(const std::vector<double>& t, F f) {
  std::vector<V1> v;
  for (double x : t) v.push_back(V1(f(x)));
  return v;
}

double smooth(const KernelSmoother& s, const std::vector<V1>& v, double tau, int d) {
  KernelWeights w;
  EXPECT_TRUE(s.weights(tau, d, &w)) << "tau " << tau;
  return applyKernel(w, v)[0];
}

TEST(CalibKernelSmoother, ConstantHasZeroDerivativesAndExactValue) {
  const std::vector<double> t = uniformTimes(0.0, 2.0, 0.01);
  const KernelSmoother s(t, 0.03, 0.05);
  for (double c : {0.0, 1e-8, 1.0, -2.5e3, 1.4e9}) {
    const std::vector<V1> v = sample(t, [&](double) { return c; });
    for (double tau : {0.5, 1.0, 1.234567}) {
      EXPECT_NEAR(smooth(s, v, tau, 0), c, 2e-15 * std::abs(c));  // rounding of ~100 terms
      EXPECT_EQ(smooth(s, v, tau, 1), 0.0);  // centred: every term is c - c = 0
      EXPECT_EQ(smooth(s, v, tau, 2), 0.0);
    }
  }
}

TEST(CalibKernelSmoother, QuadraticMomentsOnAUniformGrid) {
  // S_0 (a + b t + c t^2) = a + b tau + c (tau^2 + sigma^2);  S_1 = b + 2 c tau;  S_2 = 2 c.
  const double sigma = 0.04, a = 0.7, b = -1.3, c = 2.1;
  const std::vector<double> t = uniformTimes(-1.0, 3.0, 1.0 / 300.0);
  const KernelSmoother s(t, sigma, 0.01);
  const std::vector<V1> v = sample(t, [&](double x) { return a + b * x + c * x * x; });
  for (double tau : {0.0, 0.77, 1.5, 2.0}) {
    EXPECT_NEAR(smooth(s, v, tau, 0), a + b * tau + c * (tau * tau + sigma * sigma), 1e-10) << tau;
    EXPECT_NEAR(smooth(s, v, tau, 1), b + 2.0 * c * tau, 1e-9) << tau;
    EXPECT_NEAR(smooth(s, v, tau, 2), 2.0 * c, 1e-6) << tau;
  }
}

TEST(CalibKernelSmoother, SinusoidClosedFormsAndLargeMean) {
  // S_d sin(w t) = exp(-w^2 s^2 / 2) d^d/dtau^d sin(w tau); a 1e3 offset must not leak into S_1,
  // S_2.
  const double sigma = 0.03, w = 7.0, mean = 1e3;
  const double g = std::exp(-0.5 * w * w * sigma * sigma);
  const std::vector<double> t = uniformTimes(0.0, 4.0, 0.002);
  const KernelSmoother s(t, sigma, 0.01);
  const std::vector<V1> v = sample(t, [&](double x) { return mean + std::sin(w * x); });
  for (double tau : {0.5, 1.1, 2.345, 3.5}) {
    EXPECT_NEAR(smooth(s, v, tau, 0), mean + g * std::sin(w * tau), 1e-10);
    EXPECT_NEAR(smooth(s, v, tau, 1), g * w * std::cos(w * tau), 1e-7);
    EXPECT_NEAR(smooth(s, v, tau, 2), -g * w * w * std::sin(w * tau), 1e-5);
  }
}

TEST(CalibKernelSmoother, DerivativesMatchCentralDifferencesOfTheSmoothedSignal) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<double> t = uniformTimes(0.0, 3.0, 0.0025);
  std::vector<double> amp(5), freq(5), phase(5);
  for (int i = 0; i < 5; ++i)
    amp[i] = u(rng), freq[i] = 2.0 + 6.0 * std::abs(u(rng)), phase[i] = 3.0 * u(rng);
  const auto f = [&](double x) {
    double y = 0.0;
    for (int i = 0; i < 5; ++i) y += amp[i] * std::sin(freq[i] * x + phase[i]);
    return y;
  };
  const KernelSmoother s(t, 0.025, 0.01);
  const std::vector<V1> v = sample(t, f);
  const double h = 1e-4;
  for (double tau : {0.4, 1.0, 1.7, 2.5}) {
    const double d1 = (smooth(s, v, tau + h, 0) - smooth(s, v, tau - h, 0)) / (2 * h);
    const double d2 = (smooth(s, v, tau + h, 1) - smooth(s, v, tau - h, 1)) / (2 * h);
    EXPECT_NEAR(smooth(s, v, tau, 1), d1, 1e-6 * (1.0 + std::abs(d1)));
    EXPECT_NEAR(smooth(s, v, tau, 2), d2, 1e-5 * (1.0 + std::abs(d2)));
  }
}

TEST(CalibKernelSmoother, IrregularSamplingStaysCloseToTheTruth) {
  // Jittered times (+-30 % of the step) and one dropped sample: S_2 of a smooth signal within
  // 0.1 % of its exact smoothed value.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<double> t;
  const double dt = 1.0 / 300.0;
  for (int k = 0; k < 900; ++k) {
    if (k == 450) continue;
    t.push_back(k * dt + jitter(rng) * dt);
  }
  const double sigma = 0.04, w = 5.0, g = std::exp(-0.5 * w * w * sigma * sigma);
  const KernelSmoother s(t, sigma, 4.0 * dt);
  const std::vector<V1> v = sample(t, [&](double x) { return std::sin(w * x); });
  for (double tau : {1.0, 1.5, 2.0}) {
    const double exact = -g * w * w * std::sin(w * tau);
    EXPECT_NEAR(smooth(s, v, tau, 2), exact, 1e-3 * w * w) << tau;
  }
}

TEST(CalibKernelSmoother, CoverageAtTheEndsAndAroundDropouts) {
  std::vector<double> t = uniformTimes(0.0, 1.0, 0.01);
  std::vector<double> later = uniformTimes(1.2, 2.0, 0.01);  // a 0.2 s dropout after t = 1
  t.insert(t.end(), later.begin(), later.end());
  const double sigma = 0.015;  // half width 0.12 s
  const KernelSmoother s(t, sigma, 0.05);
  EXPECT_DOUBLE_EQ(s.halfWidth(), 0.12);
  EXPECT_DOUBLE_EQ(s.firstCovered(), 0.12);
  EXPECT_DOUBLE_EQ(s.lastCovered(), 2.0 - 0.12);
  EXPECT_TRUE(s.covers(s.firstCovered()));
  EXPECT_FALSE(s.covers(std::nextafter(s.firstCovered(), 0.0)));
  EXPECT_TRUE(s.covers(0.5));
  EXPECT_TRUE(s.covers(0.87));    // window [0.75, 0.99]: the samples next to it are 0.74 and 1.0
  EXPECT_FALSE(s.covers(0.885));  // window ends at 1.005: the step 1.0 -> 1.2 touches it
  EXPECT_FALSE(s.covers(1.1));
  EXPECT_FALSE(s.covers(1.315));
  EXPECT_TRUE(s.covers(1.33));
  KernelWeights w;
  EXPECT_FALSE(s.weights(1.1, 0, &w));
  EXPECT_TRUE(s.weights(1.5, 2, &w));
  EXPECT_TRUE(w.centered);
}

TEST(CalibKernelSmoother, RefusesBadConstruction) {
  EXPECT_THROW(KernelSmoother({0.0}, 0.01, 1.0), std::invalid_argument);
  EXPECT_THROW(KernelSmoother({0.0, 1.0}, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(KernelSmoother({0.0, 1.0, 1.0}, 0.01, 1.0), std::invalid_argument);
  const KernelSmoother s({0.0, 1.0, 2.0}, 0.01, 5.0);
  KernelWeights w;
  EXPECT_THROW(s.weights(1.0, 3, &w), std::invalid_argument);
}

TEST(CalibKernelSmoother, MedianStep) {
  EXPECT_EQ(fusion::calib::medianStep({}), 0.0);
  EXPECT_EQ(fusion::calib::medianStep({1.0}), 0.0);
  EXPECT_DOUBLE_EQ(fusion::calib::medianStep({0.0, 0.1, 0.2, 0.5, 0.6}), 0.1);
}

}  // namespace
