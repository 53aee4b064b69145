// Dual-quaternion test helpers: sample poses and twists over the hard cases, sign-invariant
// comparison, and long double references built from matrices (independent of dq's formulas).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dq/dual_quaternion.h"
#include "support/quat_testing.h"

namespace dqpose::test {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix3l = Eigen::Matrix<long double, 3, 3>;
using Vector3l = Eigen::Matrix<long double, 3, 1>;
using Vector6l = Eigen::Matrix<long double, 6, 1>;

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// A named twist sample.
struct TwistSample {
  std::string name;
  Vector6d xi;
};

inline Vector6d twist(const Eigen::Vector3d& v, const Eigen::Vector3d& w) {
  Vector6d xi;
  xi << v, w;
  return xi;
}

/// Twists over the hard cases: zero, pure translation, tiny angles (1e-12, 1e-8, sqrt(eps),
/// 1e-4) with O(1) translation, near-pure translation (angle 1e-9, |v| = 1e3), moderate,
/// near pi, pi, and random ones with |omega| < pi.
inline std::vector<TwistSample> sampleTwists(int n_random = 16, unsigned seed = 11) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<TwistSample> out;
  out.push_back({"zero", Vector6d::Zero()});
  out.push_back(
      {"pure_translation", twist(Eigen::Vector3d(0.3, -1.2, 2.0), Eigen::Vector3d::Zero())});
  for (double a : {1e-12, 1e-8, std::sqrt(kEps), 1e-4}) {
    out.push_back({"tiny_" + std::to_string(a),
                   twist(Eigen::Vector3d(u(rng), u(rng), u(rng)), a * randomUnit(rng))});
  }
  out.push_back({"near_pure_translation", twist(1e3 * randomUnit(rng), 1e-9 * randomUnit(rng))});
  out.push_back({"near_pure_translation_along_axis",
                 twist(Eigen::Vector3d(0, 0, 1e3), Eigen::Vector3d(0, 0, 1e-9))});
  for (double a : {0.5, 1.0, 2.0, 2.8, 3.0, M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-12}) {
    out.push_back({"angle_" + std::to_string(a),
                   twist(Eigen::Vector3d(u(rng), u(rng), u(rng)), a * randomUnit(rng))});
  }
  std::uniform_real_distribution<double> ang(0.0, M_PI - 1e-3);
  for (int i = 0; i < n_random; ++i) {
    out.push_back(
        {"random_" + std::to_string(i),
         twist(3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng)), ang(rng) * randomUnit(rng))});
  }
  return out;
}

/// Random unit dual quaternion with translation components in [-scale, scale].
inline dq::DualQuaterniond randomPose(std::mt19937_64& rng, double scale = 2.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return dq::DualQuaterniond::fromRotationTranslation(randomQuat(rng),
                                                      Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

/// Poses over the hard cases: identity, pure translation, tiny rotations, near-pure
/// translation, rotations near pi with w = +-1e-12, w = 0 and w < 0, and random ones.
inline std::vector<dq::DualQuaterniond> samplePoses(int n_random = 16, unsigned seed = 5) {
  std::mt19937_64 rng(seed);
  std::vector<dq::DualQuaterniond> out;
  for (const TwistSample& s : sampleTwists(4, seed)) out.push_back(dq::DualQuaterniond::exp(s.xi));
  const Eigen::Vector3d t(0.7, -0.2, 1.5);
  for (double w : {1e-12, -1e-12, 0.0, -0.3}) {
    const Eigen::Vector3d axis = randomUnit(rng);
    const double s = std::sqrt(1.0 - w * w);
    out.push_back(dq::DualQuaterniond::fromRotationTranslation(
        dq::quatFromXyzw(s * axis.x(), s * axis.y(), s * axis.z(), w), t));
  }
  for (int i = 0; i < n_random; ++i) out.push_back(randomPose(rng));
  return out;
}

/// Sign-invariant comparison of dual quaternion coefficients (max abs difference <= tol).
template <typename Scalar>
::testing::AssertionResult sameDq(const dq::DualQuaternion<Scalar>& a,
                                  const dq::DualQuaternion<Scalar>& b, double tol) {
  const Eigen::Matrix<double, 8, 1> ca = a.coeffs().template cast<double>();
  const Eigen::Matrix<double, 8, 1> cb = b.coeffs().template cast<double>();
  const double dm = (ca - cb).cwiseAbs().maxCoeff();
  const double dp = (ca + cb).cwiseAbs().maxCoeff();
  if (std::min(dm, dp) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "dual quaternions differ: [" << ca.transpose() << "] vs [" << cb.transpose()
         << "], min(|a-b|,|a+b|) = " << std::min(dm, dp) << " > " << tol;
}

/// Long double rotation matrix of a rotation vector (Rodrigues, with series near 0).
inline Matrix3l rodriguesL(const Vector3l& w) {
  const long double th2 = w.squaredNorm();
  const long double th = std::sqrt(th2);
  const long double a = th2 < 1e-8L ? 1.0L - th2 / 6.0L + th2 * th2 / 120.0L : std::sin(th) / th;
  const long double b =
      th2 < 1e-8L ? 0.5L - th2 / 24.0L + th2 * th2 / 720.0L : (1.0L - std::cos(th)) / th2;
  const Matrix3l K = dq::hat(w);
  return Matrix3l::Identity() + a * K + b * K * K;
}

/// Long double V(omega) = I + (1 - cos)/th^2 [w]x + (th - sin)/th^3 [w]x^2.
inline Matrix3l vMatrixL(const Vector3l& w) {
  const long double th2 = w.squaredNorm();
  const long double th = std::sqrt(th2);
  const long double b = th2 < 1e-6L
                            ? 0.5L - th2 / 24.0L + th2 * th2 / 720.0L - th2 * th2 * th2 / 40320.0L
                            : (1.0L - std::cos(th)) / th2;
  const long double c =
      th2 < 1e-6L ? 1.0L / 6.0L - th2 / 120.0L + th2 * th2 / 5040.0L - th2 * th2 * th2 / 362880.0L
                  : (th - std::sin(th)) / (th2 * th);
  const Matrix3l K = dq::hat(w);
  return Matrix3l::Identity() + b * K + c * K * K;
}

/// Reference pose of exp(xi) as (R, t) in long double: R = Rodrigues(omega), t = V(omega) v.
struct PoseL {
  Matrix3l R;
  Vector3l t;
};
inline PoseL expReferenceL(const Vector6d& xi) {
  const Vector3l v = xi.head<3>().cast<long double>();
  const Vector3l w = xi.tail<3>().cast<long double>();
  return {rodriguesL(w), vMatrixL(w) * v};
}

/// (R, t) of a dual quaternion, in long double.
template <typename Scalar>
PoseL poseL(const dq::DualQuaternion<Scalar>& q) {
  const dq::DualQuaternion<long double> ql = q.template cast<long double>();
  return {ql.rotationMatrix(), ql.translation()};
}

/// Reference log of a pose (R, t) in long double: omega from the rotation's quaternion
/// (atan2), v = V(omega)^-1 t by an LU solve (no closed-form inverse involved).
inline Vector6l logReferenceL(const dq::DualQuaterniond& q) {
  const Eigen::Quaternion<long double> r = dq::quatCast<long double>(q.real()).normalized();
  const long double s = r.vec().norm();
  const long double w = std::fabs(r.w());
  const long double sign = r.w() < 0 ? -1.0L : 1.0L;
  const long double th = 2.0L * std::atan2(s, w);
  const Vector3l omega = s == 0 ? Vector3l::Zero() : Vector3l(sign * th / s * r.vec());
  const Vector3l t = q.cast<long double>().translation();
  Vector6l xi;
  xi << vMatrixL(omega).partialPivLu().solve(t), omega;
  return xi;
}

/// Maximum absolute difference between a pose and a long double reference, R and t
/// (t scaled by 1 / max(1, |t_ref|)).
template <typename Scalar>
long double poseErrorL(const dq::DualQuaternion<Scalar>& q, const PoseL& ref) {
  const PoseL p = poseL(q);
  const long double scale = std::max(1.0L, ref.t.norm());
  return std::max((p.R - ref.R).cwiseAbs().maxCoeff(), (p.t - ref.t).cwiseAbs().maxCoeff() / scale);
}

}  // namespace dqpose::test
