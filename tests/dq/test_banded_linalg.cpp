// The banded linear algebra of dq/linalg/ against Eigen's dense solvers: LU with partial
// pivoting on general bands (zero diagonals force row interchanges), and its failure on a
// singular matrix.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <random>
#include <vector>

#include "dq/linalg/banded_lu.h"

namespace {

using Eigen::MatrixXd;

TEST(BandedLu, MatchesDenseSolve) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 5 + trial, kl = trial % 4, ku = (trial / 4) % 4 + 1;
    dq::BandedLu<double> lu(n, kl, ku);
    MatrixXd A = MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - kl); j <= std::min(n - 1, i + ku); ++j) {
        // A zero diagonal forces row interchanges.
        const double v = (i == j && kl > 0 && trial % 2 == 0) ? 0.0 : g(rng);
        A(i, j) = v;
        lu.at(i, j) = v;
      }
    MatrixXd B(n, 2);
    B.setRandom();
    std::vector<double> x(2 * n);
    for (int i = 0; i < n; ++i)
      for (int m = 0; m < 2; ++m) x[2 * i + m] = B(i, m);
    ASSERT_TRUE(lu.factor());
    lu.solve(x.data(), 2);
    const MatrixXd ref = A.fullPivLu().solve(B);
    for (int i = 0; i < n; ++i)
      for (int m = 0; m < 2; ++m) EXPECT_NEAR(x[2 * i + m], ref(i, m), 1e-9 * std::max(1.0, ref.cwiseAbs().maxCoeff()));
  }
  dq::BandedLu<double> singular(3, 1, 1);
  singular.at(0, 0) = 1.0;
  singular.at(1, 0) = 1.0;
  EXPECT_FALSE(singular.factor());
}

}  // namespace
