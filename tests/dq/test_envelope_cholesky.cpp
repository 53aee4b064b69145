// dq::BandedCholesky on envelope (variable-band, skyline) profiles against Eigen's dense LLT:
// the continuous-time fitter's profile (a band, long bias rows, full border rows: what
// fusion/fit/solver/banded_solver factors), random profiles, tiny and huge scales, a 1 x 1
// matrix, indefinite and NaN inputs, and bad profiles. (Bands: test_banded_linalg.cpp.)
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "dq/linalg/band_profile.h"
#include "dq/linalg/banded_cholesky.h"

using namespace dqpose;

namespace {

using EnvelopeMatrix = dq::BandedCholesky<double>;

EnvelopeMatrix envelope(const std::vector<int>& first) {
  return EnvelopeMatrix(dq::BandProfile::envelope(first));
}

/// A random SPD matrix whose lower-triangle nonzeros lie inside the given profile (each row's
/// entries from first[i] on are random, then the diagonal made dominant), times scale.
Eigen::MatrixXd randomSpd(const std::vector<int>& first, unsigned seed, double scale = 1.0) {
  const int n = static_cast<int>(first.size());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = first[static_cast<std::size_t>(i)]; j < i; ++j) A(i, j) = A(j, i) = u(rng);
  for (int i = 0; i < n; ++i) A(i, i) = A.row(i).cwiseAbs().sum() + 0.5 + std::fabs(u(rng));
  return scale * A;
}

EnvelopeMatrix fromDense(const Eigen::MatrixXd& A, const std::vector<int>& first) {
  EnvelopeMatrix E = envelope(first);
  for (int i = 0; i < E.size(); ++i)
    for (int j = E.profile().first(i); j <= i; ++j) E.matrix()(i, j) = A(i, j);
  return E;
}

/// The continuous-time fitter's profile: 6-column control points with a band of 3 neighbours,
/// a 6-row "bias knot" every `period` control points reaching back 2 periods, 2 border rows.
std::vector<int> fitterProfile(int control_points, int period) {
  std::vector<int> first;
  std::vector<int> cp_column;
  for (int c = 0; c < control_points; ++c) {
    const int col = static_cast<int>(first.size());
    cp_column.push_back(col);
    const int start = c >= 3 ? cp_column[static_cast<std::size_t>(c - 3)] : 0;
    for (int k = 0; k < 6; ++k) first.push_back(start);
    if ((c + 1) % period == 0) {
      const int reach = std::max(0, c + 1 - 2 * period);
      for (int k = 0; k < 6; ++k) first.push_back(cp_column[static_cast<std::size_t>(reach)]);
    }
  }
  for (int k = 0; k < 2; ++k) first.push_back(0);
  return first;
}

void expectMatchesDense(const std::vector<int>& first, unsigned seed, double scale) {
  const Eigen::MatrixXd A = randomSpd(first, seed, scale);
  EnvelopeMatrix E = fromDense(A, first);
  ASSERT_TRUE(E.factor());
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  ASSERT_EQ(llt.info(), Eigen::Success);
  const Eigen::MatrixXd L = llt.matrixL();
  const int n = E.size();
  double max_l = 0.0, max_err = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < E.profile().first(i); ++j)
      EXPECT_EQ(L(i, j), 0.0) << "fill outside the envelope at " << i << "," << j;
    for (int j = E.profile().first(i); j <= i; ++j) {
      max_l = std::max(max_l, std::fabs(L(i, j)));
      max_err = std::max(max_err, std::fabs(E.lower(i, j) - L(i, j)));
    }
  }
  EXPECT_LT(max_err, 1e-13 * max_l);
  std::mt19937_64 rng(seed + 100);
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = nd(rng);
  Eigen::VectorXd x = b;
  E.solve(x.data());
  const Eigen::VectorXd ref = llt.solve(b);
  EXPECT_LT((x - ref).norm(), 1e-11 * ref.norm());
  Eigen::VectorXd y = b;  // L^-1 b then L^-T: the same
  E.solveLower(y.data());
  EXPECT_LT((y - L.triangularView<Eigen::Lower>().solve(b)).norm(), 1e-11 * y.norm());
  E.solveUpper(y.data());
  EXPECT_LT((y - ref).norm(), 1e-11 * ref.norm());
}

TEST(EnvelopeCholesky, FitterProfileMatchesDenseLltWithoutFillOutside) {
  const std::vector<int> first = fitterProfile(60, 10);
  const EnvelopeMatrix probe = envelope(first);
  EXPECT_EQ(probe.size(), 60 * 6 + 6 * 6 + 2);
  for (double scale : {1.0, 1e-8, 1e12}) {
    SCOPED_TRACE(scale);
    expectMatchesDense(first, 7, scale);
  }
}

TEST(EnvelopeCholesky, RandomProfilesMatchDenseLlt) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(trial);
    const int n = 1 + static_cast<int>(rng() % 80);
    std::vector<int> first(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const int reach = static_cast<int>(rng() % 12);
      first[static_cast<std::size_t>(i)] =
          rng() % 7 == 0 ? 0 : std::max(0, i - reach);  // some full rows
    }
    expectMatchesDense(first, static_cast<unsigned>(trial), 1.0);
  }
}

TEST(EnvelopeCholesky, StorageIsTheProfileAndLinearForTheFitterOrder) {
  const dq::BandProfile diagonal = dq::BandProfile::envelope({0, 1, 2, 3});
  EXPECT_EQ(diagonal.storage(), 4u);
  const dq::BandProfile full = dq::BandProfile::envelope({0, 0, 0});
  EXPECT_EQ(full.storage(), 6u);
  EXPECT_EQ(full.rowStart(2), 3u);
  EXPECT_EQ(full.index(2, 2), 5u);
  // Linear: every further 1000 control points (100 bias knots) add the same storage.
  const std::size_t a = dq::BandProfile::envelope(fitterProfile(1000, 10)).storage(),
                    b = dq::BandProfile::envelope(fitterProfile(2000, 10)).storage(),
                    c = dq::BandProfile::envelope(fitterProfile(3000, 10)).storage();
  EXPECT_EQ(c - b, b - a);
  EXPECT_LT(b - a, 1000u * 6 * 60);  // ~6 x 24 per control point + 6 x 120 per bias knot
}

TEST(EnvelopeCholesky, OneByOneTinyAndHuge) {
  for (double v : {4.0, 1e-300, 1e300}) {
    EnvelopeMatrix E = envelope({0});
    E.matrix()(0, 0) = v;
    ASSERT_TRUE(E.factor());
    EXPECT_DOUBLE_EQ(E.lower(0, 0), std::sqrt(v));
    double x = 2.0 * v;
    E.solve(&x);
    EXPECT_DOUBLE_EQ(x, 2.0);
  }
}

TEST(EnvelopeCholesky, IndefiniteOrNanIsRefused) {
  std::vector<int> first = {0, 0, 1};
  Eigen::MatrixXd A(3, 3);
  A << 1, 2, 0, 2, 1, 0.5, 0, 0.5, 3;  // indefinite (leading 2 x 2 minor -3)
  EnvelopeMatrix E = fromDense(A, first);
  EXPECT_FALSE(E.factor());
  EnvelopeMatrix Z = envelope(first);  // all zero: singular
  EXPECT_FALSE(Z.factor());
  A << 1, 0, 0, 0, 1, 0, 0, 0, std::nan("");
  EnvelopeMatrix N = fromDense(A, first);
  EXPECT_FALSE(N.factor());
}

TEST(EnvelopeCholesky, BadProfileThrows) {
  EXPECT_THROW(dq::BandProfile::envelope({1}), std::invalid_argument);
  EXPECT_THROW(dq::BandProfile::envelope({0, -1}), std::invalid_argument);
  EXPECT_NO_THROW(dq::BandProfile::envelope({}));
  EXPECT_EQ(envelope({}).size(), 0);
}

}  // namespace
