// Deterministic sample patterns: every random number is a hash of (frame, pixel, sample,
// dimension), so an image never depends on thread count, tile order or scheduling.
//
// Pixel positions and shutter times use correlated multi-jittered sampling (A. Kensler,
// "Correlated Multi-Jittered Sampling", Pixar Technical Memo 13-01, 2013): for N = m * n
// samples, each of the m x n cells and each of the N horizontal and N vertical strips holds
// exactly one sample. AO directions are cosine-weighted from the same kind of pattern.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace dqpose::render::sampling {

/// Dimension tags: each use of randomness in a pixel draws from its own pattern.
enum Dimension : std::uint32_t { kPixelPosition = 1, kShutterTime = 2, kAmbientOcclusion = 3 };

/// Bijective 32-bit integer hash ("lowbias32", C. Wellons 2018).
constexpr std::uint32_t hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

/// Mixes v into seed (order matters).
constexpr std::uint32_t hashCombine(std::uint32_t seed, std::uint32_t v) {
  return hash32(seed ^ (hash32(v) + 0x9e3779b9U + (seed << 6) + (seed >> 2)));
}

/// Seed of the pattern that pixel `pixel` (row-major index) of frame `frame` uses for `dim`.
constexpr std::uint32_t patternSeed(std::uint32_t frame, std::uint32_t pixel, std::uint32_t dim) {
  return hashCombine(hashCombine(hashCombine(0x2545f491U, frame), pixel), dim);
}

/// Kensler's permute(i, l, p): element i of a pseudo-random permutation of [0, l) chosen by p.
/// Precondition: i < l, l >= 1.
constexpr std::uint32_t permute(std::uint32_t i, std::uint32_t l, std::uint32_t p) {
  std::uint32_t w = l - 1;
  w |= w >> 1;
  w |= w >> 2;
  w |= w >> 4;
  w |= w >> 8;
  w |= w >> 16;
  do {
    i ^= p;
    i *= 0xe170893dU;
    i ^= p >> 16;
    i ^= (i & w) >> 4;
    i ^= p >> 8;
    i *= 0x0929eb3fU;
    i ^= p >> 23;
    i ^= (i & w) >> 1;
    i *= 1U | p >> 27;
    i *= 0x6935fa69U;
    i ^= (i & w) >> 11;
    i *= 0x74dcb303U;
    i ^= (i & w) >> 2;
    i *= 0x9e501cc3U;
    i ^= (i & w) >> 2;
    i *= 0xc860a3dfU;
    i &= w;
    i ^= i >> 5;
  } while (i >= l);
  return (i + p) % l;
}

/// Kensler's randfloat(i, p): a float in [0, 1) from (i, p).
constexpr float randFloat(std::uint32_t i, std::uint32_t p) {
  i ^= p;
  i ^= i >> 17;
  i ^= i >> 10;
  i *= 0xb36534e5U;
  i ^= i >> 12;
  i ^= i >> 21;
  i *= 0x93fc4795U;
  i ^= 0xdf6e307fU;
  i ^= i >> 17;
  i *= 1U | p >> 18;
  // 24 high bits, so the result is exactly representable and strictly below 1.
  return static_cast<float>(i >> 8) * (1.0f / 16777216.0f);
}

/// Sample s (0 <= s < N) of the correlated multi-jittered pattern p, in [0, 1)^2
/// (Kensler 2013, Listing 5, aspect 1): m = floor(sqrt(N)), n = ceil(N / m).
inline Eigen::Vector2f cmj(std::uint32_t s, std::uint32_t N, std::uint32_t p) {
  const auto m = static_cast<std::uint32_t>(std::sqrt(static_cast<double>(N)));
  const std::uint32_t n = (N + m - 1) / m;
  s = permute(s, N, p * 0x51633e2dU);
  const std::uint32_t sx = permute(s % m, m, p * 0x68bc21ebU);
  const std::uint32_t sy = permute(s / m, n, p * 0x02e5be93U);
  const float jx = randFloat(s, p * 0x967a889bU);
  const float jy = randFloat(s, p * 0x368cc8b7U);
  const float x = (static_cast<float>(sx) + (static_cast<float>(sy) + jx) / static_cast<float>(n)) /
                  static_cast<float>(m);
  const float y = (static_cast<float>(s) + jy) / static_cast<float>(N);
  // Float rounding can reach 1.0 in the last strip: keep the half-open interval.
  return {x < 1.0f ? x : 0x1.fffffep-1f, y < 1.0f ? y : 0x1.fffffep-1f};
}

/// Sample s (0 <= s < N) of a stratified 1D pattern p in [0, 1): one sample per strip
/// [k/N, (k+1)/N), strips assigned by a permutation.
inline float stratified1D(std::uint32_t s, std::uint32_t N, std::uint32_t p) {
  const float x =
      (static_cast<float>(permute(s, N, p * 0x8b3a4f17U)) + randFloat(s, p * 0x3c6ef372U)) /
      static_cast<float>(N);
  return x < 1.0f ? x : 0x1.fffffep-1f;
}

/// Cosine-weighted direction on the hemisphere around +z from u in [0, 1)^2 (Malley):
/// r = sqrt(u0), phi = 2 pi u1, (r cos phi, r sin phi, sqrt(1 - u0)).
inline Eigen::Vector3f cosineHemisphere(const Eigen::Vector2f& u) {
  const float r = std::sqrt(u.x());
  const float phi = 6.28318530717958647692f * u.y();
  return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u.x()))};
}

}  // namespace dqpose::render::sampling
