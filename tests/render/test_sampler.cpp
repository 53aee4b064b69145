// Sample patterns: stratification (Kensler's CMJ), determinism, ranges, independence of seeds.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "render/sampler.h"

using namespace dqpose;

namespace {

using render::sampling::cmj;
using render::sampling::patternSeed;

TEST(Sampler, Hash32IsABijectionOnASample) {
  std::set<std::uint32_t> seen;
  for (std::uint32_t i = 0; i < 100000; ++i) seen.insert(render::sampling::hash32(i));
  EXPECT_EQ(seen.size(), 100000u);
}

TEST(Sampler, PermuteIsAPermutationForManySizes) {
  for (std::uint32_t l : {1u, 2u, 3u, 5u, 16u, 17u, 100u, 1024u}) {
    for (std::uint32_t p : {0u, 1u, 0xdeadbeefu}) {
      std::vector<bool> hit(l, false);
      for (std::uint32_t i = 0; i < l; ++i) {
        const std::uint32_t v = render::sampling::permute(i, l, p);
        ASSERT_LT(v, l);
        EXPECT_FALSE(hit[v]) << "l " << l << " p " << p;
        hit[v] = true;
      }
    }
  }
}

TEST(Sampler, CmjFillsEveryCellAndEveryStripOnce) {
  for (std::uint32_t m : {2u, 4u, 8u}) {
    const std::uint32_t n_samples = m * m;
    for (std::uint32_t seed : {1u, 77u, patternSeed(3, 1234, 1)}) {
      std::vector<int> cells(n_samples, 0), xs(n_samples, 0), ys(n_samples, 0);
      for (std::uint32_t s = 0; s < n_samples; ++s) {
        const Eigen::Vector2f u = cmj(s, n_samples, seed);
        ASSERT_GE(u.x(), 0.0f);
        ASSERT_LT(u.x(), 1.0f);
        ASSERT_GE(u.y(), 0.0f);
        ASSERT_LT(u.y(), 1.0f);
        const auto cx = static_cast<std::uint32_t>(u.x() * m);
        const auto cy = static_cast<std::uint32_t>(u.y() * m);
        ++cells[cy * m + cx];
        ++xs[static_cast<std::uint32_t>(u.x() * n_samples)];
        ++ys[static_cast<std::uint32_t>(u.y() * n_samples)];
      }
      for (std::uint32_t i = 0; i < n_samples; ++i) {
        EXPECT_EQ(cells[i], 1) << "cell " << i << " m " << m;
        EXPECT_EQ(xs[i], 1) << "x strip " << i << " m " << m;
        EXPECT_EQ(ys[i], 1) << "y strip " << i << " m " << m;
      }
    }
  }
}

TEST(Sampler, CmjNonSquareCountsStayInsideAndStratifyY) {
  for (std::uint32_t n : {2u, 3u, 5u, 6u, 7u, 12u}) {
    std::vector<int> ys(n, 0);
    for (std::uint32_t s = 0; s < n; ++s) {
      const Eigen::Vector2f u = cmj(s, n, 99u);
      ASSERT_TRUE(u.x() >= 0.0f && u.x() < 1.0f && u.y() >= 0.0f && u.y() < 1.0f);
      ++ys[static_cast<std::uint32_t>(u.y() * n)];
    }
    for (std::uint32_t i = 0; i < n; ++i) EXPECT_EQ(ys[i], 1) << "n " << n;
  }
}

TEST(Sampler, DeterministicAndSeedDependent) {
  const std::uint32_t a = patternSeed(5, 100, 1);
  EXPECT_EQ(a, patternSeed(5, 100, 1));
  // Frame, pixel and dimension each change the pattern.
  EXPECT_NE(a, patternSeed(6, 100, 1));
  EXPECT_NE(a, patternSeed(5, 101, 1));
  EXPECT_NE(a, patternSeed(5, 100, 2));
  EXPECT_EQ(cmj(3, 16, a), cmj(3, 16, a));
  int differ = 0;
  for (std::uint32_t s = 0; s < 16; ++s)
    differ += cmj(s, 16, a) != cmj(s, 16, patternSeed(6, 100, 1)) ? 1 : 0;
  EXPECT_GE(differ, 12);
}

TEST(Sampler, Stratified1DOnePerStrip) {
  for (std::uint32_t n : {1u, 2u, 9u, 16u, 33u}) {
    std::vector<int> strips(n, 0);
    for (std::uint32_t s = 0; s < n; ++s) {
      const float t = render::sampling::stratified1D(s, n, 12345u);
      ASSERT_GE(t, 0.0f);
      ASSERT_LT(t, 1.0f);
      ++strips[static_cast<std::uint32_t>(t * n)];
    }
    for (std::uint32_t i = 0; i < n; ++i) EXPECT_EQ(strips[i], 1);
  }
}

TEST(Sampler, CosineHemisphereIsUnitAndUpperWithCosineMean) {
  // E[cos] under a cosine-weighted density is 2/3.
  double mean_z = 0;
  const std::uint32_t n = 4096;
  for (std::uint32_t s = 0; s < n; ++s) {
    const Eigen::Vector3f d = render::sampling::cosineHemisphere(cmj(s, n, 7u));
    EXPECT_NEAR(d.norm(), 1.0f, 1e-5f);
    EXPECT_GE(d.z(), 0.0f);
    mean_z += d.z();
  }
  EXPECT_NEAR(mean_z / n, 2.0 / 3.0, 2e-3);
}

}  // namespace
