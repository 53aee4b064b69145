// The keyframe tangents of the C1 curves (cubic_r3.h in R3, slerp.h on the rotation group): the
// derivative at t_i of the parabola through three neighbouring keys (non-uniform Catmull-Rom,
// a.k.a. Bessel tangents),
//   w_i = (h_i c_{i-1} + h_{i-1} c_i) / (h_{i-1} + h_i),   h_i = t_{i+1} - t_i,
// from the chords c_i (the velocity of segment i's straight line or geodesic); w_0 = c_0 and
// w_{n-1} = c_{n-2} at the ends, so constant-velocity motion is reproduced exactly.
#pragma once

#include <cassert>
#include <cstddef>
#include <span>
#include <vector>

#include "dq/matrix_types.h"

namespace dq::detail {

/// The tangents w_i for keyframes at `times` (>= 2, strictly increasing), with chord(i, h_i) the
/// chord c_i of segment i given its duration h_i (as Scalar).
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
  for (std::size_t i = 1; i + 1 < n; ++i) w[i] = (h[i] * c[i - 1] + h[i - 1] * c[i]) / (h[i - 1] + h[i]);
  return w;
}

}  // namespace dq::detail
