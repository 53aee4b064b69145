// Small helpers on unit directions used while building the world and shading hits.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace dqpose::render {

/// v / |v|, or `fallback` when |v|^2 is not above 1e-30 or not finite.
inline Eigen::Vector3f safeNormalize(const Eigen::Vector3f& v, const Eigen::Vector3f& fallback) {
  const float len2 = v.squaredNorm();
  if (!(len2 > 1e-30f) || !std::isfinite(len2)) return fallback;
  return v * (1.0f / std::sqrt(len2));
}

/// Orthonormal basis (b1, b2, n) for a unit n (Duff et al., "Building an Orthonormal Basis,
/// Revisited", JCGT 2017).
inline void orthonormalBasis(const Eigen::Vector3f& n, Eigen::Vector3f& b1, Eigen::Vector3f& b2) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float b = n.x() * n.y() * a;
  b1 = Eigen::Vector3f(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
  b2 = Eigen::Vector3f(b, sign + n.y() * n.y() * a, -n.y());
}

}  // namespace dqpose::render
