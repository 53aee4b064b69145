// The keyframe tangents of the C1 curves (cubic_r3.h in R3, slerp.h on the rotation group): the
// derivative at t_i of the parabola through three neighbouring keys (non-uniform Catmull-Rom,
// a.k.a. Bessel tangents),
//   w_i = (h_i c_{i-1} + h_{i-1} c_i) / (h_{i-1} + h_i),   h_i = t_{i+1} - t_i,
// from the chords c_i (the velocity of segment i's straight line or geodesic); w_0 = c_0 and
// w_{n-1} = c_{n-2} at the ends, so constant-velocity motion is reproduced exactly.
//
// Reach limit: the Bessel weights give the chord of a short interval the weight of its long
// neighbour, so a key 1 ns after the previous one (a chord of 1e4 m/s for 10 um) would throw the
// long neighbouring segments' Hermite / Bezier handles (h w / 3) hundreds of metres out. Each
// interior tangent is therefore scaled down, direction kept, until
//   max(h_{i-1}, h_i) |w_i| <= kMaxTangentReach sqrt(|h_{i-1} c_{i-1}|^2 + |h_i c_i|^2),
// i.e. a handle never lies farther from its key than the two adjacent chords' combined length
// (the chords' own displacement, |h c|, in metres or radians). The Bessel w_i is a convex
// combination of c_{i-1} and c_i, so max(h)|w_i| <= (max(h) / min(h)) max|h c|: the limit
// cannot act where the two intervals differ by at most a factor kMaxTangentReach, and there
// every tangent is exactly the Bessel one.
#pragma once

#include <cassert>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "dq/matrix_types.h"

namespace dqpose::dq::detail {

/// The largest reach max(h) |w| of a keyframe tangent, in units of the adjacent chords' length.
inline constexpr double kMaxTangentReach = 3.0;

/// The tangents w_i for keyframes at `times` (>= 2, strictly increasing), with chord(i, h_i) the
/// chord c_i of segment i given its duration h_i (as Scalar); interior tangents reach-limited.
template <typename Scalar, typename Chord>
std::vector<Vector3<Scalar>> besselTangents(std::span<const double> times, Chord&& chord) {
  assert(times.size() >= 2);
  const std::size_t n = times.size();
  std::vector<Scalar> h(n - 1);
  std::vector<Vector3<Scalar>> c(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    h[i] = Scalar(times[i + 1] - times[i]);
    c[i] = chord(i, h[i]);
  }
  std::vector<Vector3<Scalar>> w(n);
  w[0] = c[0];
  w[n - 1] = c[n - 2];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    w[i] = (h[i] * c[i - 1] + h[i - 1] * c[i]) / (h[i - 1] + h[i]);
    const Scalar h_max = h[i - 1] < h[i] ? h[i] : h[i - 1];
    const Scalar reach2 = h_max * h_max * w[i].squaredNorm();
    const Scalar limit2 =
        Scalar(kMaxTangentReach * kMaxTangentReach) *
        ((h[i - 1] * h[i - 1]) * c[i - 1].squaredNorm() + (h[i] * h[i]) * c[i].squaredNorm());
    if (reach2 > limit2) {
      using std::sqrt;
      w[i] *= sqrt(limit2 / reach2);
    }
  }
  return w;
}

}  // namespace dqpose::dq::detail
