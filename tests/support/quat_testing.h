// Quaternion test helpers: sign-invariant comparison (q and -q are the same rotation),
// long double reference angles, and the standard sample sets (identity, tiny, near pi, random).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "dq/quaternion.h"

namespace dqpose::test {

/// Angle [rad] of the rotation a^-1 b, computed in long double: 2 atan2(|v|, |w|).
template <typename Scalar>
long double angleBetween(const Eigen::Quaternion<Scalar>& a, const Eigen::Quaternion<Scalar>& b) {
  const Eigen::Quaternion<long double> al = dq::quatCast<long double>(a).normalized();
  const Eigen::Quaternion<long double> bl = dq::quatCast<long double>(b).normalized();
  const Eigen::Quaternion<long double> d = al.conjugate() * bl;
  return 2.0L * std::atan2(d.vec().norm(), std::fabs(d.w()));
}

/// Sign-invariant quaternion comparison: passes if a == b or a == -b within tol (per coefficient).
template <typename Scalar>
::testing::AssertionResult sameRotation(const Eigen::Quaternion<Scalar>& a,
                                        const Eigen::Quaternion<Scalar>& b, double tol) {
  const double dp = (a.coeffs() - b.coeffs()).template cast<double>().cwiseAbs().maxCoeff();
  const double dm = (a.coeffs() + b.coeffs()).template cast<double>().cwiseAbs().maxCoeff();
  if (std::min(dp, dm) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "quaternions differ: [" << a.coeffs().transpose() << "] vs [" << b.coeffs().transpose()
         << "], min(|a-b|,|a+b|) = " << std::min(dp, dm) << " > " << tol;
}

/// Random unit quaternion, uniform on SO3 (Shoemake).
inline Eigen::Quaterniond randomQuat(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = 2 * M_PI * u(rng), u3 = 2 * M_PI * u(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return dq::quatFromXyzw(a * std::sin(u2), a * std::cos(u2), b * std::sin(u3), b * std::cos(u3));
}

/// Random unit vector.
inline Eigen::Vector3d randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

/// Rotation vectors covering the hard cases: zero, tiny (1e-12, 1e-8, sqrt(eps), 1e-4),
/// moderate, near pi (pi - 1e-6, pi - 1e-12, pi), and random ones.
inline std::vector<Eigen::Vector3d> sampleRotationVectors(int n_random = 20, unsigned seed = 7) {
  std::mt19937_64 rng(seed);
  std::vector<Eigen::Vector3d> out;
  out.push_back(Eigen::Vector3d::Zero());
  for (double a :
       {1e-12, 1e-8, std::sqrt(2.2e-16), 1e-4, 0.1, 1.0, 2.0, M_PI - 1e-6, M_PI - 1e-12, M_PI}) {
    out.push_back(a * randomUnit(rng));
  }
  std::uniform_real_distribution<double> ang(0.0, M_PI);
  for (int i = 0; i < n_random; ++i) out.push_back(ang(rng) * randomUnit(rng));
  return out;
}

}  // namespace dqpose::test
