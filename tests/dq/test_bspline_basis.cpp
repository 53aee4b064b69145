// Knot vectors, segment lookup and the cumulative basis (uniform matrix form and de Boor).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "dq/spline/basis.h"

using namespace dqpose;

namespace {

using dq::CumulativeBasis;
using dq::KnotVector;

/// Non-uniform knots: n + K knots with steps drawn from [0.001, 1] (ratio up to 1e3).
std::vector<double> wildKnots(int count, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> k{-0.3};
  for (int i = 1; i < count; ++i)
    k.push_back(k.back() + (u(rng) < 0.5 ? 0.001 + 0.002 * u(rng) : 0.5 + 0.5 * u(rng)));
  return k;
}

template <int K>
CumulativeBasis<K> basisAt(const KnotVector& kv, int s, double t) {
  return kv.basis<K>(s, t, 2);
}

template <int K>
void checkCumulativeProperties(const CumulativeBasis<K>& b) {
  EXPECT_EQ(b.value[0], 1.0);
  EXPECT_EQ(b.d1[0], 0.0);
  EXPECT_EQ(b.d2[0], 0.0);
  const std::array<double, K> w = dq::basisFromCumulative<K>(b.value);
  const std::array<double, K> w1 = dq::basisFromCumulative<K>(b.d1);
  const std::array<double, K> w2 = dq::basisFromCumulative<K>(b.d2);
  double sum = 0.0, sum1 = 0.0, sum2 = 0.0, scale1 = 0.0, scale2 = 0.0;
  for (int j = 0; j < K; ++j) {
    EXPECT_GE(w[j], -1e-15) << "j=" << j;
    EXPECT_GE(b.value[j], -1e-15);
    EXPECT_LE(b.value[j], 1.0 + 1e-15);
    if (j > 0) {
      EXPECT_LE(b.value[j], b.value[j - 1] + 1e-15) << "cumulative basis must not increase";
    }
    sum += w[j];
    sum1 += w1[j];
    sum2 += w2[j];
    scale1 = std::max(scale1, std::abs(w1[j]));
    scale2 = std::max(scale2, std::abs(w2[j]));
  }
  EXPECT_NEAR(sum, 1.0, 1e-14);
  EXPECT_NEAR(sum1, 0.0, 1e-13 * std::max(1.0, scale1));
  EXPECT_NEAR(sum2, 0.0, 1e-13 * std::max(1.0, scale2));
}

template <int K>
void propertiesForOrder() {
  std::mt19937_64 rng(100 + K);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const KnotVector uni = KnotVector::uniform(K, 1.5, 0.25, 3 * K);
  const KnotVector non = KnotVector::nonUniform(K, wildKnots(4 * K, rng));
  for (const KnotVector* kv : {&uni, &non}) {
    for (int s = 0; s < kv->numSegments(); ++s) {
      for (double f : {0.0, 1e-12, 0.3, 0.5, 1.0 - 1e-12, 1.0}) {
        const double t = kv->segmentStart(s) + f * (kv->segmentEnd(s) - kv->segmentStart(s));
        SCOPED_TRACE(testing::Message()
                     << "K=" << K << " s=" << s << " f=" << f << " uniform=" << kv->isUniform());
        checkCumulativeProperties<K>(basisAt<K>(*kv, s, t));
      }
    }
  }
}

TEST(BsplineBasis, CumulativeBasisPropertiesAllOrders) {
  propertiesForOrder<2>();
  propertiesForOrder<3>();
  propertiesForOrder<4>();
  propertiesForOrder<5>();
  propertiesForOrder<6>();
  propertiesForOrder<7>();
  propertiesForOrder<8>();
}

TEST(BsplineBasis, UniformCubicMatrixIsTheTextbookOne) {
  // Qin 2000 / Kim et al. 1995: M4 = 1/6 [1 -3 3 -1; 4 0 -6 3; 1 3 3 -3; 0 0 0 1] (rows: control
  // points, columns: powers of u), cumulative M~4 = 1/6 [6 0 0 0; 5 3 -3 1; 1 3 3 -2; 0 0 0 1].
  const auto M = dq::uniformBlendingMatrix<4>();
  const double ref[4][4] = {{1, -3, 3, -1}, {4, 0, -6, 3}, {1, 3, 3, -3}, {0, 0, 0, 1}};
  const auto C = dq::uniformCumulativeBlendingMatrix<4>();
  const double cref[4][4] = {{6, 0, 0, 0}, {5, 3, -3, 1}, {1, 3, 3, -2}, {0, 0, 0, 1}};
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(M[j][i], ref[j][i] / 6.0) << j << "," << i;
      EXPECT_EQ(C[j][i], cref[j][i] / 6.0) << j << "," << i;
    }
}

template <int K>
void exactRowsForOrder() {
  const auto M = dq::uniformBlendingMatrix<K>();
  const auto C = dq::uniformCumulativeBlendingMatrix<K>();
  // Partition of unity, exactly: column sums of M are [1 0 ... 0]; row 0 of M~ is [1 0 ... 0].
  for (int i = 0; i < K; ++i) {
    double col = 0.0;
    for (int j = 0; j < K; ++j) col += M[j][i];
    EXPECT_NEAR(col, i == 0 ? 1.0 : 0.0, 4e-16) << "K=" << K << " i=" << i;
    EXPECT_EQ(C[0][i], i == 0 ? 1.0 : 0.0);
  }
  // The last basis function is u^{K-1}/(K-1)!.
  double f = 1.0;
  for (int i = 2; i < K; ++i) f *= i;
  EXPECT_EQ(M[K - 1][K - 1], 1.0 / f);
}

TEST(BsplineBasis, UniformMatricesAreExactRationals) {
  exactRowsForOrder<2>();
  exactRowsForOrder<3>();
  exactRowsForOrder<4>();
  exactRowsForOrder<5>();
  exactRowsForOrder<6>();
  exactRowsForOrder<7>();
  exactRowsForOrder<8>();
}

template <int K>
void uniformEqualsNonUniformForOrder() {
  std::mt19937_64 rng(7 + K);
  std::uniform_real_distribution<double> u(-0.2, 1.2);  // also extrapolated pieces
  const KnotVector uni = KnotVector::uniform(K, -2.0, 0.37, 2 * K + 3);
  const KnotVector non = KnotVector::nonUniform(K, uni.knots());
  ASSERT_FALSE(non.isUniform());
  ASSERT_EQ(uni.numSegments(), non.numSegments());
  EXPECT_DOUBLE_EQ(uni.tMin(), non.tMin());
  EXPECT_DOUBLE_EQ(uni.tMax(), non.tMax());
  for (int s = 0; s < uni.numSegments(); ++s) {
    for (int r = 0; r < 5; ++r) {
      const double t = uni.segmentStart(s) + u(rng) * 0.37;
      const CumulativeBasis<K> a = uni.basis<K>(s, t);
      const CumulativeBasis<K> b = non.basis<K>(s, t);
      for (int j = 0; j < K; ++j) {
        EXPECT_NEAR(a.value[j], b.value[j], 1e-13) << "K=" << K << " j=" << j;
        EXPECT_NEAR(a.d1[j], b.d1[j], 1e-12 / 0.37) << "K=" << K << " j=" << j;
        EXPECT_NEAR(a.d2[j], b.d2[j], 1e-11 / (0.37 * 0.37)) << "K=" << K << " j=" << j;
      }
    }
    const double t = uni.segmentStart(s) + 0.5 * 0.37;
    EXPECT_EQ(uni.segment(t), s);
    EXPECT_EQ(non.segment(t), s);
  }
}

TEST(BsplineBasis, UniformEqualsNonUniformWithEqualSpacing) {
  uniformEqualsNonUniformForOrder<2>();
  uniformEqualsNonUniformForOrder<3>();
  uniformEqualsNonUniformForOrder<4>();
  uniformEqualsNonUniformForOrder<5>();
  uniformEqualsNonUniformForOrder<6>();
  uniformEqualsNonUniformForOrder<7>();
  uniformEqualsNonUniformForOrder<8>();
}

template <int K>
void derivativesForOrder(const KnotVector& kv) {
  // The step follows the smallest knot spacing: the polynomial pieces scale with it.
  double min_gap = kv.tMax() - kv.tMin();
  for (int i = 0; i + 1 < kv.numKnots(); ++i)
    if (kv.knot(i + 1) > kv.knot(i)) min_gap = std::min(min_gap, kv.knot(i + 1) - kv.knot(i));
  const double h = 1e-3 * min_gap;
  for (int s = 0; s < kv.numSegments(); ++s) {
    const double len = kv.segmentEnd(s) - kv.segmentStart(s);
    for (double f : {0.0, 0.21, 0.5, 0.9, 1.0}) {
      const double t = kv.segmentStart(s) + f * len;
      // Fourth-order central differences (exact for degree <= 4 up to rounding).
      const CumulativeBasis<K> b = kv.basis<K>(s, t);
      const CumulativeBasis<K> bp = kv.basis<K>(s, t + h), bpp = kv.basis<K>(s, t + 2 * h);
      const CumulativeBasis<K> bm = kv.basis<K>(s, t - h), bmm = kv.basis<K>(s, t - 2 * h);
      auto diff = [&](const auto& get) {
        return (-get(bpp) + 8 * get(bp) - 8 * get(bm) + get(bmm)) / (12 * h);
      };
      double s1 = 1.0, s2 = 1.0;
      for (int j = 0; j < K; ++j) {
        s1 = std::max(s1, std::abs(b.d1[j]));
        s2 = std::max(s2, std::abs(b.d2[j]));
      }
      for (int j = 0; j < K; ++j) {
        SCOPED_TRACE(testing::Message() << "K=" << K << " s=" << s << " f=" << f << " j=" << j);
        EXPECT_NEAR(b.d1[j], diff([&](const CumulativeBasis<K>& x) { return x.value[j]; }),
                    1e-8 * s1);
        EXPECT_NEAR(b.d2[j], diff([&](const CumulativeBasis<K>& x) { return x.d1[j]; }), 1e-8 * s2);
      }
    }
  }
}

TEST(BsplineBasis, DerivativesMatchCentralDifferences) {
  std::mt19937_64 rng(3);
  auto run = [&](auto kc) {
    constexpr int K = decltype(kc)::value;
    derivativesForOrder<K>(KnotVector::uniform(K, 0.0, 0.2, 2 * K + 1));
    derivativesForOrder<K>(KnotVector::nonUniform(K, wildKnots(4 * K, rng)));
  };
  run(std::integral_constant<int, 2>{});
  run(std::integral_constant<int, 3>{});
  run(std::integral_constant<int, 4>{});
  run(std::integral_constant<int, 5>{});
  run(std::integral_constant<int, 6>{});
  run(std::integral_constant<int, 8>{});
}

TEST(BsplineBasis, RequestedDerivativesOnly) {
  const KnotVector kv = KnotVector::nonUniform(4, {0, 1, 2.5, 3, 4, 6, 7, 9});
  ASSERT_EQ(kv.numSegments(), 1);
  const CumulativeBasis<4> full = kv.basis<4>(0, 3.3, 2);
  const CumulativeBasis<4> b0 = kv.basis<4>(0, 3.3, 0);
  const CumulativeBasis<4> b1 = kv.basis<4>(0, 3.3, 1);
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(b0.value[j], full.value[j]);
    EXPECT_EQ(b1.value[j], full.value[j]);
    EXPECT_EQ(b1.d1[j], full.d1[j]);
    EXPECT_EQ(b0.d1[j], 0.0);
    EXPECT_EQ(b0.d2[j], 0.0);
    EXPECT_EQ(b1.d2[j], 0.0);
  }
  const CumulativeBasis<4> u0 = dq::uniformCumulativeBasis<4>(0.4, 2.0, 0);
  const CumulativeBasis<4> u2 = dq::uniformCumulativeBasis<4>(0.4, 2.0, 2);
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(u0.value[j], u2.value[j]);
    EXPECT_EQ(u0.d1[j], 0.0);
  }
}

/// Global basis functions N_{s+j} from both pieces meeting at a knot: derivatives of order
/// < K-1 agree (C^(K-2)); the (K-1)-th (if we have it: K = 2, 3) jumps.
template <int K>
void continuityForOrder(const KnotVector& kv) {
  for (int s = 1; s < kv.numSegments(); ++s) {
    const double tau = kv.segmentStart(s);
    const CumulativeBasis<K> left = kv.basis<K>(s - 1, tau);
    const CumulativeBasis<K> right = kv.basis<K>(s, tau);
    const auto lv = dq::basisFromCumulative<K>(left.value),
               rv = dq::basisFromCumulative<K>(right.value);
    const auto l1 = dq::basisFromCumulative<K>(left.d1), r1 = dq::basisFromCumulative<K>(right.d1);
    const auto l2 = dq::basisFromCumulative<K>(left.d2), r2 = dq::basisFromCumulative<K>(right.d2);
    double jump1 = 0.0, jump2 = 0.0, scale1 = 1.0, scale2 = 1.0;
    // Function s-1+j on the left is function s+(j-1) on the right; s-1 vanishes on the right and
    // s+K-1 on the left.
    for (int j = 0; j <= K; ++j) {
      const double lv_j = (j < K) ? lv[j] : 0.0, rv_j = (j >= 1) ? rv[j - 1] : 0.0;
      const double l1_j = (j < K) ? l1[j] : 0.0, r1_j = (j >= 1) ? r1[j - 1] : 0.0;
      const double l2_j = (j < K) ? l2[j] : 0.0, r2_j = (j >= 1) ? r2[j - 1] : 0.0;
      EXPECT_NEAR(lv_j, rv_j, 1e-14) << "K=" << K << " s=" << s << " j=" << j;
      jump1 = std::max(jump1, std::abs(l1_j - r1_j));
      jump2 = std::max(jump2, std::abs(l2_j - r2_j));
      scale1 = std::max({scale1, std::abs(l1_j), std::abs(r1_j)});
      scale2 = std::max({scale2, std::abs(l2_j), std::abs(r2_j)});
    }
    if (K >= 3) {
      EXPECT_LE(jump1, 1e-11 * scale1) << "K=" << K << " s=" << s;
    } else {
      EXPECT_GT(jump1, 1e-3 * scale1) << "K=2: the first derivative must jump";
    }
    if (K >= 4) {
      EXPECT_LE(jump2, 1e-10 * scale2) << "K=" << K << " s=" << s;
    } else if (K == 3) {
      EXPECT_GT(jump2, 1e-3 * scale2) << "K=3: the second derivative must jump";
    }
  }
}

TEST(BsplineBasis, GlobalBasisIsCkMinus2AcrossKnots) {
  std::mt19937_64 rng(11);
  auto run = [&](auto kc) {
    constexpr int K = decltype(kc)::value;
    continuityForOrder<K>(KnotVector::uniform(K, 0.0, 0.5, 2 * K + 2));
    continuityForOrder<K>(KnotVector::nonUniform(K, wildKnots(3 * K + 2, rng)));
  };
  run(std::integral_constant<int, 2>{});
  run(std::integral_constant<int, 3>{});
  run(std::integral_constant<int, 4>{});
  run(std::integral_constant<int, 5>{});
  run(std::integral_constant<int, 6>{});
}

TEST(BsplineBasis, UniformSegmentLookup) {
  const KnotVector kv = KnotVector::uniform(4, 10.0, 0.5, 8);  // segments [10, 10.5) .. [12, 12.5]
  ASSERT_EQ(kv.numSegments(), 5);
  ASSERT_EQ(kv.numKnots(), 12);
  EXPECT_DOUBLE_EQ(kv.tMin(), 10.0);
  EXPECT_DOUBLE_EQ(kv.tMax(), 12.5);
  EXPECT_DOUBLE_EQ(kv.knot(0), 8.5);
  EXPECT_DOUBLE_EQ(kv.uniformSpacing(), 0.5);
  EXPECT_EQ(kv.segment(10.0), 0);
  EXPECT_EQ(kv.segment(10.49), 0);
  EXPECT_EQ(kv.segment(10.5), 1);
  EXPECT_EQ(kv.segment(12.0), 4);
  EXPECT_EQ(kv.segment(12.5), 4) << "tMax belongs to the last segment";
  EXPECT_EQ(kv.segment(13.7), 4) << "clamped above";
  EXPECT_EQ(kv.segment(9.0), 0) << "clamped below";
  EXPECT_EQ(kv.segment(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_TRUE(kv.contains(12.5));
  EXPECT_FALSE(kv.contains(std::nextafter(12.5, 13.0)));
  EXPECT_FALSE(kv.contains(std::nextafter(10.0, 9.0)));
  // The last segment at tMax has u = 1: cumulative basis of order 4 is (1, 1, 5/6, 1/6).
  const CumulativeBasis<4> b = kv.basis<4>(4, 12.5);
  EXPECT_NEAR(b.value[1], 1.0, 1e-15);
  EXPECT_NEAR(b.value[2], 5.0 / 6.0, 1e-15);
  EXPECT_NEAR(b.value[3], 1.0 / 6.0, 1e-15);
}

TEST(BsplineBasis, NonUniformSegmentLookupWithRepeatedKnots) {
  // Order 3, clamped start (3 equal knots), a double interior knot at 2, clamped end.
  const KnotVector kv = KnotVector::nonUniform(3, {0, 0, 0, 1, 2, 2, 3, 3, 3});
  ASSERT_EQ(kv.numControlPoints(), 6);
  ASSERT_EQ(kv.numSegments(), 4);  // [0,1) [1,2) [2,2) [2,3]
  EXPECT_EQ(kv.tMin(), 0.0);
  EXPECT_EQ(kv.tMax(), 3.0);
  EXPECT_EQ(kv.segment(0.0), 0);
  EXPECT_EQ(kv.segment(-1.0), 0);
  EXPECT_EQ(kv.segment(0.99), 0);
  EXPECT_EQ(kv.segment(1.0), 1);
  EXPECT_EQ(kv.segment(1.999), 1);
  EXPECT_EQ(kv.segment(2.0), 3) << "the zero-length segment 2 is skipped";
  EXPECT_EQ(kv.segment(3.0), 3);
  EXPECT_EQ(kv.segment(4.0), 3);
  // Clamped start: at tMin only the first control point acts.
  const CumulativeBasis<3> b = kv.basis<3>(0, 0.0);
  EXPECT_EQ(b.value[1], 0.0);
  EXPECT_EQ(b.value[2], 0.0);
  // Clamped end: at tMax only the last control point acts.
  const auto w = dq::basisFromCumulative<3>(kv.basis<3>(3, 3.0).value);
  EXPECT_NEAR(w[2], 1.0, 1e-15);
  EXPECT_NEAR(w[0], 0.0, 1e-15);
  // A knot of multiplicity K-1 = 2 leaves the curve C^0 only: the first derivative jumps.
  const auto l1 = dq::basisFromCumulative<3>(kv.basis<3>(1, 2.0).d1);
  const auto r1 = dq::basisFromCumulative<3>(kv.basis<3>(3, 2.0).d1);
  EXPECT_GT(std::abs(l1[2] - r1[0]), 0.1);
}

TEST(BsplineBasis, DegenerateEndSegmentsAreSkipped) {
  // tau_{K-1} == tau_K: segment 0 = [1, 1) has zero length, so t <= tMin gives segment 1.
  const KnotVector first = KnotVector::nonUniform(3, {-1, 0, 1, 1, 2, 3, 4, 5});
  EXPECT_EQ(first.segment(0.5), 1);
  EXPECT_EQ(first.segment(1.0), 1);
  EXPECT_EQ(first.segment(2.5), 2);
  // tau_{n-1} == tau_n: the last segment [3, 3) has zero length, so t >= tMax gives segment 1.
  const KnotVector last = KnotVector::nonUniform(3, {-1, 0, 1, 2, 3, 3, 4, 5});
  EXPECT_EQ(last.tMax(), 3.0);
  EXPECT_EQ(last.segment(3.0), 1);
  EXPECT_EQ(last.segment(7.0), 1);
  EXPECT_EQ(last.segment(1.5), 0);
}

TEST(BsplineBasis, InvalidKnotVectorsThrow) {
  EXPECT_THROW(KnotVector::uniform(1, 0.0, 1.0, 5), std::invalid_argument);
  EXPECT_THROW(KnotVector::uniform(9, 0.0, 1.0, 20), std::invalid_argument);
  EXPECT_THROW(KnotVector::uniform(4, 0.0, 0.0, 5), std::invalid_argument);
  EXPECT_THROW(KnotVector::uniform(4, 0.0, -1.0, 5), std::invalid_argument);
  EXPECT_THROW(KnotVector::uniform(4, 0.0, std::numeric_limits<double>::infinity(), 5),
               std::invalid_argument);
  EXPECT_THROW(KnotVector::uniform(4, 0.0, 1.0, 3), std::invalid_argument);
  EXPECT_NO_THROW(KnotVector::uniform(4, 0.0, 1.0, 4));
  EXPECT_THROW(KnotVector::nonUniform(3, {0, 1, 2, 1.5, 3, 4}), std::invalid_argument);
  EXPECT_THROW(KnotVector::nonUniform(2, {0, 1, 1, 1, 2}),
               std::invalid_argument);  // multiplicity 3 > 2
  EXPECT_THROW(KnotVector::nonUniform(3, {0, 1, 2, 3, 4}), std::invalid_argument);  // < 2K knots
  EXPECT_THROW(KnotVector::nonUniform(3, {0, 1, 2, std::nan(""), 4, 5}), std::invalid_argument);
  EXPECT_THROW(KnotVector::nonUniform(2, {0, 1, 1, 2}), std::invalid_argument);  // tMin == tMax
}

TEST(BsplineBasis, ExtrapolationContinuesTheSegmentPolynomial) {
  // Both basis forms extrapolate the same polynomial beyond the segment.
  const KnotVector uni = KnotVector::uniform(5, 0.0, 1.0, 7);
  const KnotVector non = KnotVector::nonUniform(5, uni.knots());
  for (double t : {-0.7, -0.01, 3.2, 4.5}) {
    const int s = uni.segment(t);
    const CumulativeBasis<5> a = uni.basis<5>(s, t), b = non.basis<5>(s, t);
    for (int j = 0; j < 5; ++j) {
      EXPECT_NEAR(a.value[j], b.value[j], 1e-12) << t;
      EXPECT_NEAR(a.d2[j], b.d2[j], 1e-11) << t;
    }
  }
}

}  // namespace
