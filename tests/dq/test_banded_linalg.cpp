// The banded linear algebra of dq/linalg/ against Eigen's dense solvers: LU with partial
// pivoting on general bands (zero diagonals force row interchanges), Cholesky and LDL^T on
// bands and on variable profiles (envelopes with long rows, as a bias parameter ordered after
// the spline control points it couples to), the selected inverse, the regularized pivots of a
// rank-deficient matrix, and the failures (singular, not positive definite).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "dq/linalg/band_profile.h"
#include "dq/linalg/banded_cholesky.h"
#include "dq/linalg/banded_ldlt.h"
#include "dq/linalg/banded_lu.h"

using namespace dqpose;

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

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
      for (int m = 0; m < 2; ++m)
        EXPECT_NEAR(x[2 * i + m], ref(i, m), 1e-9 * std::max(1.0, ref.cwiseAbs().maxCoeff()));
  }
  dq::BandedLu<double> singular(3, 1, 1);
  singular.at(0, 0) = 1.0;
  singular.at(1, 0) = 1.0;
  EXPECT_FALSE(singular.factor());
}

/// Profiles: bands of several widths, and envelopes: a band of half-width 3 with every 7th row
/// reaching back to row 7 (k - 1) - 6 (a bias row after its control points) and rows right after
/// it within the band (fill columns), plus one row reaching all the way back to 0.
std::vector<dq::BandProfile> profiles() {
  std::vector<dq::BandProfile> out;
  for (int w : {0, 1, 3, 8}) out.push_back(dq::BandProfile::band(40, w));
  std::vector<int> first(40);
  for (int i = 0; i < 40; ++i) first[i] = std::max(0, i - 3);
  for (int i = 7; i < 40; i += 7) first[i] = std::max(0, i - 13);
  first[33] = 0;
  out.push_back(dq::BandProfile::envelope(first));
  std::vector<int> tiny{0, 0, 1, 0};
  out.push_back(dq::BandProfile::envelope(tiny));
  return out;
}

/// A random symmetric positive definite matrix on the profile (diagonally dominant), as a
/// SymmetricBandMatrix and densely.
std::pair<dq::SymmetricBandMatrix<double>, MatrixXd> randomSpd(const dq::BandProfile& p,
                                                               std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  dq::SymmetricBandMatrix<double> a(p);
  MatrixXd d = MatrixXd::Zero(p.size(), p.size());
  for (int i = 0; i < p.size(); ++i) {
    for (int j = p.first(i); j < i; ++j) {
      const double v = g(rng);
      a(i, j) = v;
      d(i, j) = d(j, i) = v;
    }
    d(i, i) = a(i, i) = 1.0 + 2.0 * p.bandwidth() + std::abs(g(rng));
  }
  return {a, d};
}

TEST(BandProfile, IndexesEveryStoredEntryOnceAndListsColumns) {
  for (const dq::BandProfile& p : profiles()) {
    std::vector<int> seen(p.storage(), 0);
    for (int i = 0; i < p.size(); ++i)
      for (int j = p.first(i); j <= i; ++j) ++seen[p.index(i, j)];
    int stored = 0;
    for (int s : seen) {
      EXPECT_LE(s, 1);
      stored += s;
    }
    int expected = 0;
    for (int i = 0; i < p.size(); ++i) expected += i - p.first(i) + 1;
    EXPECT_EQ(stored, expected);
    for (int j = 0; j < p.size(); ++j) {
      std::vector<int> rows, reversed;
      p.forEachBelow(j, [&](int k) { rows.push_back(k); });
      p.forEachBelowReversed(j, [&](int k) { reversed.push_back(k); });
      std::vector<int> ref;
      for (int k = j + 1; k < p.size(); ++k)
        if (p.contains(k, j)) ref.push_back(k);
      EXPECT_EQ(rows, ref) << j;
      std::reverse(reversed.begin(), reversed.end());
      EXPECT_EQ(reversed, ref) << j;
    }
  }
  // A band's layout is the fixed-stride one: (i, j) at i (w + 1) + (j - i + w).
  const dq::BandProfile b = dq::BandProfile::band(10, 3);
  EXPECT_EQ(b.index(5, 3), 5u * 4u + 1u);
  EXPECT_TRUE(b.isBand());
  EXPECT_THROW(dq::BandProfile::envelope({0, 2}), std::invalid_argument);
}

TEST(BandedCholesky, MatchesDenseCholesky) {
  std::mt19937_64 rng(2);
  for (const dq::BandProfile& p : profiles()) {
    auto [a, dense] = randomSpd(p, rng);
    // Accumulation helpers: add a symmetric outer product and a block to both.
    if (p.size() >= 4 && p.bandwidth() >= 1) {
      const double v[2] = {0.5, -0.25};
      a.addOuter(2, v, 2, 3.0);
      dense.block(2, 2, 2, 2) +=
          3.0 * Eigen::Vector2d(v[0], v[1]) * Eigen::Vector2d(v[0], v[1]).transpose();
      const double G[4] = {2.0, 0.1, 0.1, 1.0};
      a.addBlock(0, G, 2, 0.5);
      dense.block(0, 0, 2, 2) += 0.5 * Eigen::Map<const Eigen::Matrix2d>(G);
      a.add(1, 0, 0.125);
      dense(1, 0) += 0.125;
      dense(0, 1) += 0.125;
    }
    dq::BandedCholesky<double> chol(a);
    ASSERT_TRUE(chol.factor());
    const Eigen::LLT<MatrixXd> ref(dense);
    const MatrixXd L = ref.matrixL();
    for (int i = 0; i < p.size(); ++i)
      for (int j = p.first(i); j <= i; ++j)
        EXPECT_NEAR(chol.lower(i, j), L(i, j), 1e-12) << i << " " << j;
    const VectorXd b = VectorXd::Random(p.size());
    VectorXd x = b;
    chol.solve(x.data());
    EXPECT_LE((x - ref.solve(b)).cwiseAbs().maxCoeff(), 1e-12);
    VectorXd y = b;
    chol.solveLower(y.data());
    EXPECT_LE((y - L.triangularView<Eigen::Lower>().solve(b)).cwiseAbs().maxCoeff(), 1e-12);
    y = b;
    chol.solveUpper(y.data());
    EXPECT_LE((y - L.transpose().triangularView<Eigen::Upper>().solve(b)).cwiseAbs().maxCoeff(),
              1e-12);
  }
}

TEST(BandedCholesky, ABandAndTheSameEnvelopeGiveTheSameBits) {
  // The band's padded fixed-stride storage and the envelope's packed rows hold the same rows,
  // and the factorization works on contiguous row pieces: identical arithmetic, identical bits.
  std::mt19937_64 rng(5);
  for (int w : {0, 2, 5}) {
    const dq::BandProfile band = dq::BandProfile::band(30, w);
    std::vector<int> first(30);
    for (int i = 0; i < 30; ++i) first[static_cast<std::size_t>(i)] = std::max(0, i - w);
    const dq::BandProfile env = dq::BandProfile::envelope(first);
    EXPECT_EQ(env.storage() + static_cast<std::size_t>(w * (w + 1) / 2),
              band.storage());  // the padding
    auto [a, dense] = randomSpd(band, rng);
    dq::BandedCholesky<double> cb(a), ce(env);
    for (int i = 0; i < 30; ++i)
      for (int j = first[static_cast<std::size_t>(i)]; j <= i; ++j) ce.matrix()(i, j) = a(i, j);
    ASSERT_TRUE(cb.factor());
    ASSERT_TRUE(ce.factor());
    for (int i = 0; i < 30; ++i)
      for (int j = first[static_cast<std::size_t>(i)]; j <= i; ++j)
        EXPECT_EQ(cb.lower(i, j), ce.lower(i, j)) << i << " " << j;
    const VectorXd b = VectorXd::Random(30);
    VectorXd x = b, y = b;
    cb.solve(x.data());
    ce.solve(y.data());
    EXPECT_EQ(x, y);
    EXPECT_LE((dense * x - b).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(BandProfile, CopiesShareOneDescription) {
  std::vector<int> first{0, 0, 1, 0, 3};
  const dq::BandProfile p = dq::BandProfile::envelope(first);
  const dq::BandProfile q = p;  // e.g. a normal matrix and its factor
  EXPECT_TRUE(p == q);
  EXPECT_TRUE(p == dq::BandProfile::envelope(first));  // equal by content too
  EXPECT_FALSE(p == dq::BandProfile::envelope({0, 0, 0, 0, 0}));
  std::vector<int> below;
  q.forEachBelow(0, [&](int k) { below.push_back(k); });  // the column index, built on first use
  EXPECT_EQ(below, (std::vector<int>{1, 3}));
  below.clear();
  p.forEachBelowReversed(3, [&](int k) { below.push_back(k); });
  EXPECT_EQ(below, (std::vector<int>{4}));
  EXPECT_EQ(p.rowStart(4), 1u + 2u + 2u + 4u);
  EXPECT_EQ(dq::BandProfile().size(), 0);
}

TEST(BandedCholesky, RefusesIndefiniteMatrices) {
  dq::BandedCholesky<double> c(dq::BandProfile::band(3, 1));
  c.matrix()(0, 0) = 1.0;
  c.matrix()(1, 0) = 2.0;  // [1 2; 2 1] is indefinite
  c.matrix()(1, 1) = 1.0;
  c.matrix()(2, 2) = 1.0;
  EXPECT_FALSE(c.factor());
  dq::BandedCholesky<double> zero(dq::BandProfile::band(2, 1));
  EXPECT_FALSE(zero.factor());
}

TEST(BandedLdlt, MatchesDenseLdltAndInverse) {
  std::mt19937_64 rng(3);
  for (const dq::BandProfile& p : profiles()) {
    auto [a, dense] = randomSpd(p, rng);
    // Make it indefinite but nonsingular: LDL^T does not need positive pivots.
    a(0, 0) = -a(0, 0);
    dense(0, 0) = -dense(0, 0);
    dq::BandedLdlt<double> ldlt(a);
    ASSERT_TRUE(ldlt.factor());
    const VectorXd b = VectorXd::Random(p.size());
    VectorXd x = b;
    ldlt.solve(x.data());
    const MatrixXd inv = dense.inverse();
    EXPECT_LE((x - inv * b).cwiseAbs().maxCoeff(), 1e-11);
    // L D L^T reproduces A.
    MatrixXd L = MatrixXd::Identity(p.size(), p.size());
    VectorXd D(p.size());
    for (int i = 0; i < p.size(); ++i) {
      D[i] = ldlt.pivot(i);
      for (int j = p.first(i); j < i; ++j) L(i, j) = ldlt.lower(i, j);
    }
    EXPECT_LE((L * D.asDiagonal() * L.transpose() - dense).cwiseAbs().maxCoeff(), 1e-12);
    // The selected inverse: A^-1 on the profile.
    const dq::SymmetricBandMatrix<double> z = ldlt.selectedInverse();
    for (int i = 0; i < p.size(); ++i)
      for (int j = p.first(i); j <= i; ++j) EXPECT_NEAR(z(i, j), inv(i, j), 1e-12) << i << " " << j;
  }
}

TEST(BandedLdlt, RegularizedPivotsOfARankDeficientMatrix) {
  // A = v v^T (rank 1) plus an untouched row: the pivots below ridge * max diag are raised, the
  // result is the LDL^T of a nearby positive definite matrix, its inverse finite.
  const int n = 6;
  dq::BandedLdlt<double> ldlt(dq::BandProfile::band(n, 2));
  const double v[3] = {1.0, 2.0, -1.0};
  ldlt.matrix().addOuter(1, v, 3, 1.0);
  ldlt.factorRegularized(1e-10);
  const double floor = 1e-10 * 4.0;
  for (int i = 0; i < n; ++i) EXPECT_GE(ldlt.pivot(i), floor) << i;
  EXPECT_EQ(ldlt.pivot(0), floor);  // row 0 is all zero
  EXPECT_EQ(ldlt.pivot(1), 1.0);
  const dq::SymmetricBandMatrix<double> z = ldlt.selectedInverse();
  for (int i = 0; i < n; ++i) EXPECT_TRUE(std::isfinite(z(i, i)) && z(i, i) > 0.0) << i;
  EXPECT_NEAR(z(0, 0), 1.0 / floor, 1e-6 / floor);
  // The plain factorization refuses the singular matrix.
  dq::BandedLdlt<double> plain(dq::BandProfile::band(n, 2));
  plain.matrix().addOuter(1, v, 3, 1.0);
  EXPECT_FALSE(plain.factor());
}

TEST(BandedLinalg, FloatInstantiations) {
  std::mt19937_64 rng(4);
  const dq::BandProfile p = profiles()[4];
  auto [a, dense] = randomSpd(p, rng);
  dq::SymmetricBandMatrix<float> af(p);
  af.values().assign(a.values().begin(), a.values().end());
  dq::BandedCholesky<float> chol(af);
  ASSERT_TRUE(chol.factor());
  dq::BandedLdlt<float> ldlt(af);
  ASSERT_TRUE(ldlt.factor());
  const VectorXd b = VectorXd::Random(p.size());
  Eigen::VectorXf x = b.cast<float>(), y = x;
  chol.solve(x.data());
  ldlt.solve(y.data());
  const VectorXd ref = dense.llt().solve(b);
  EXPECT_LE((x.cast<double>() - ref).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LE((y.cast<double>() - ref).cwiseAbs().maxCoeff(), 1e-5);
}

}  // namespace
