// Grid least squares (fusion/calib/grid_least_squares.h): the step of a linear problem, fixed
// parameters, undetermined directions, and the Newey-West covariance against the plain one on
// white residuals and against the spread of estimates on smoothed (correlated) residuals.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "fusion/calib/grid_least_squares.h"

using namespace dqpose;

namespace {

using fusion::calib::GridNormalEquations;
using Jac = Eigen::Matrix<double, 3, Eigen::Dynamic>;

struct Linear {
  std::vector<Jac> A;
  std::vector<Eigen::Vector3d> b;
};

/// Rows r_j = A_j x - b_j with b_j = A_j x_true + e_j.
Linear makeLinear(std::size_t n, const Eigen::VectorXd& x_true,
                  const std::vector<Eigen::Vector3d>& noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  Linear L;
  for (std::size_t j = 0; j < n; ++j) {
    Jac A(3, x_true.size());
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = n01(rng);
    L.A.push_back(A);
    L.b.push_back(A * x_true + noise[j]);
  }
  return L;
}

GridNormalEquations assemble(const Linear& L, const Eigen::VectorXd& x,
                             std::size_t skip_every = 0) {
  GridNormalEquations ne(L.A.size(), static_cast<int>(x.size()));
  for (std::size_t j = 0; j < L.A.size(); ++j) {
    if (skip_every > 0 && j % skip_every == 0) continue;
    ne.add(j, L.A[j] * x - L.b[j], L.A[j]);
  }
  return ne;
}

TEST(CalibGridLeastSquares, StepSolvesALinearProblemAndKeepsFixedParameters) {
  const Eigen::VectorXd x_true = (Eigen::VectorXd(4) << 1.0, -2.0, 3e-8, 40.0).finished();
  const Linear L =
      makeLinear(200, x_true, std::vector<Eigen::Vector3d>(200, Eigen::Vector3d::Zero()), 1);
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(4);
  const GridNormalEquations ne = assemble(L, x0, 7);
  EXPECT_EQ(ne.rows(), 200u - 29u);
  const Eigen::VectorXd x = x0 + ne.step({true, true, true, true});
  EXPECT_LT((x - x_true).norm(), 1e-12 * x_true.norm());
  // Fix parameter 3 at its true value: the others still come out exactly.
  Eigen::VectorXd start = x0;
  start[3] = x_true[3];
  const Eigen::VectorXd dx = assemble(L, start).step({true, true, true, false});
  EXPECT_EQ(dx[3], 0.0);
  EXPECT_LT((start + dx - x_true).norm(), 1e-12 * x_true.norm());
}

TEST(CalibGridLeastSquares, UndeterminedDirectionsGetNoStepAndInfiniteVariance) {
  // Parameter 2 never enters a row; 0 and 1 only as their sum.
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  GridNormalEquations ne(100, 4);
  for (std::size_t j = 0; j < 100; ++j) {
    Jac J = Jac::Zero(3, 4);
    const double a = n01(rng), c = n01(rng);
    J(0, 0) = J(0, 1) = a;
    J(1, 3) = c;
    J(2, 3) = 1.0;
    ne.add(j, Eigen::Vector3d(a - 1.0, 0.1 * n01(rng), 0.1 * n01(rng)), J);
  }
  const std::vector<bool> all = {true, true, true, true};
  const Eigen::VectorXd dx = ne.step(all);
  EXPECT_EQ(dx[2], 0.0);
  EXPECT_NEAR(dx[0], dx[1], 1e-12);  // the minimum-norm split of the sum
  const Eigen::MatrixXd c = ne.covariance(all, 0);
  EXPECT_TRUE(std::isinf(c(0, 0)));
  EXPECT_TRUE(std::isinf(c(1, 1)));
  EXPECT_TRUE(std::isinf(c(2, 2)));
  EXPECT_TRUE(std::isfinite(c(3, 3)));
  EXPECT_GT(c(3, 3), 0.0);
  const Eigen::MatrixXd f = ne.covariance({false, false, false, true}, 0);
  EXPECT_EQ(f(0, 0), 0.0);
  EXPECT_NEAR(f(3, 3), c(3, 3), 1e-12 * c(3, 3));
}

TEST(CalibGridLeastSquares, WhiteResidualsGiveThePlainCovariance) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n01;
  const std::size_t n = 4000;
  std::vector<Eigen::Vector3d> e(n);
  for (auto& v : e) v = 0.3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
  const Eigen::VectorXd x_true = (Eigen::VectorXd(3) << 0.5, 1.5, -0.5).finished();
  const Linear L = makeLinear(n, x_true, e, 5);
  const Eigen::VectorXd x = assemble(L, Eigen::VectorXd::Zero(3)).step({true, true, true});
  const GridNormalEquations ne = assemble(L, x);
  const Eigen::MatrixXd plain = ne.rms() * ne.rms() * ne.hessian().inverse();
  const Eigen::MatrixXd nw0 = ne.covariance({true, true, true}, 0);
  const Eigen::MatrixXd nw20 = ne.covariance({true, true, true}, 20);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(nw0(i, i) / plain(i, i), 1.0, 0.1) << i;  // heteroscedasticity-robust = plain here
    EXPECT_NEAR(nw20(i, i) / plain(i, i), 1.0, 0.25) << i;  // a bandwidth costs only some noise
  }
}

TEST(CalibGridLeastSquares, CorrelatedResidualsWidenTheCovarianceToTheTrueSpread) {
  // Residuals smoothed over ~10 grid points (a moving average, as kernel smoothing does) and
  // slowly varying regressors: the plain covariance is far too small, Newey-West is right
  // within the Monte Carlo spread of 200 trials.
  const std::size_t n = 2000;
  const int width = 10;
  double sum_sq_err = 0.0, sum_nw = 0.0, sum_plain = 0.0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    std::mt19937 rng(100 + t);
    std::normal_distribution<double> n01;
    std::vector<Eigen::Vector3d> white(n + width), e(n);
    for (auto& v : white) v = Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    for (std::size_t j = 0; j < n; ++j) {
      e[j].setZero();
      for (int k = 0; k < width; ++k) e[j] += white[j + k] / std::sqrt(static_cast<double>(width));
    }
    Linear L;
    for (std::size_t j = 0; j < n; ++j) {
      const double s = std::sin(0.01 * static_cast<double>(j)) + 0.5;
      Jac A(3, 1);
      A << 1.0 + s, s, 2.0;
      L.A.push_back(A);
      L.b.push_back(A * 0.7 + e[j]);
    }
    const Eigen::VectorXd x =
        (Eigen::VectorXd(1) << 0.0).finished() + assemble(L, Eigen::VectorXd::Zero(1)).step({true});
    const GridNormalEquations ne = assemble(L, x);
    sum_sq_err += (x[0] - 0.7) * (x[0] - 0.7);
    sum_nw += ne.covariance({true}, 2 * width)(0, 0);
    sum_plain += ne.rms() * ne.rms() / ne.hessian()(0, 0);
  }
  const double true_var = sum_sq_err / trials, nw = sum_nw / trials, plain = sum_plain / trials;
  EXPECT_GT(true_var / plain, 5.0);      // the plain formula is badly optimistic
  EXPECT_NEAR(nw / true_var, 1.0, 0.3);  // Newey-West is not
}

TEST(CalibGridLeastSquares, OutlierRowsAreDroppedAndOnlyThey) {
  std::mt19937 rng(6);
  std::normal_distribution<double> n01;
  std::vector<Eigen::Vector3d> r(500);
  for (auto& v : r) v = 0.1 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
  r[17].y() = 2.0;  // 20 sigma
  r[300].z() = -1.0;
  r[301].x() = 5.0;  // not present: must stay untouched
  std::vector<char> keep(r.size(), 1);
  const std::size_t dropped = fusion::calib::dropOutlierRows(
      r.size(), 5.0, [](std::size_t j) { return j != 301; }, [&](std::size_t j) { return r[j]; },
      &keep);
  EXPECT_EQ(dropped, 2u);
  EXPECT_EQ(keep[17], 0);
  EXPECT_EQ(keep[300], 0);
  EXPECT_EQ(keep[301], 1);
  EXPECT_EQ(std::count(keep.begin(), keep.end(), 0), 2);
}

}  // namespace
