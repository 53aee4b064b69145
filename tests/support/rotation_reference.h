// long double references for the rotation layer: the scalar helpers of dq/scalar.h written
// independently (other series, other closed forms), SLERP, and the SLERP accuracy table
// printed by bench_dq_rotation and asserted by test_nlerp_slerp. No gtest here (the
// benchmark includes it too).
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"

namespace dqpose::test {

using Ld = long double;
using QuatLd = Eigen::Quaternion<Ld>;
using Vec4Ld = Eigen::Matrix<Ld, 4, 1>;
using Vec3Ld = Eigen::Matrix<Ld, 3, 1>;

// ---------------------------------------------------------------------------------------
// Elementary functions of x2 = x^2, each from an alternating series whose terms are built by
// their own recurrence (never from dq's coefficient tables) where the closed form cancels, and
// from the closed form (in long double) elsewhere.

/// sin(x)/x.
inline Ld sincRef(Ld x2) {
  if (x2 < 0.25L) {
    Ld term = 1.0L, sum = 1.0L;
    for (int k = 1; k < 30; ++k) {
      term *= -x2 / (Ld(2 * k) * Ld(2 * k + 1));
      sum += term;
    }
    return sum;
  }
  const Ld x = std::sqrt(x2);
  return std::sin(x) / x;
}

/// cos(x).
inline Ld cosRef(Ld x2) { return std::cos(std::sqrt(x2)); }

/// (1 - cos x)/x^2.
inline Ld oneMinusCosOverX2Ref(Ld x2) {
  const Ld s = sincRef(0.25L * x2);
  return 0.5L * s * s;
}

/// (x - sin x)/x^3 = sum_k (-1)^k x^2k / (2k+3)!.
inline Ld xMinusSinOverX3Ref(Ld x2) {
  if (x2 < 4.0L) {
    Ld term = 1.0L / 6.0L, sum = term;
    for (int k = 1; k < 40; ++k) {
      term *= -x2 / (Ld(2 * k + 2) * Ld(2 * k + 3));
      sum += term;
    }
    return sum;
  }
  const Ld x = std::sqrt(x2);
  return (x - std::sin(x)) / (x2 * x);
}

/// atan2(s, w)/s.
inline Ld atan2OverXRef(Ld s2, Ld w) {
  if (w > 0 && s2 < 0.25L * w * w) {
    const Ld r2 = s2 / (w * w);
    Ld p = 1.0L, sum = 1.0L;
    for (int k = 1; k < 80; ++k) {
      p *= -r2;
      sum += p / Ld(2 * k + 1);
    }
    return sum / w;
  }
  const Ld s = std::sqrt(s2);
  return std::atan2(s, w) / s;
}

/// 1/x^2 - cot(x/2)/(2x) = (sin h - h cos h) / (x^2 sin h), h = x/2 (no Bernoulli numbers):
/// sin h - h cos h = sum_{k>=1} (-1)^(k+1) 2k h^(2k+1) / (2k+1)!.
inline Ld jrInvCoefficientRef(Ld x2) {
  const Ld x = std::sqrt(x2);
  const Ld h = 0.5L * x;
  if (x2 == 0) return 1.0L / 12.0L;
  if (h < 1.0L) {
    // (sin h - h cos h) / h^3 = sum_{k>=1} (-1)^(k+1) 2k h^(2k-2)/(2k+1)!
    const Ld h2 = h * h;
    Ld fact_term = 1.0L / 6.0L;  // h^(2k-2)/(2k+1)! at k = 1
    Ld sum = 2.0L * fact_term;
    for (int k = 2; k < 40; ++k) {
      fact_term *= h2 / (Ld(2 * k) * Ld(2 * k + 1));
      sum += ((k % 2) ? 1.0L : -1.0L) * Ld(2 * k) * fact_term;
    }
    // (sin h - h cos h)/(x^2 sin h) = h^3 sum / (4 h^2 sin h) = sum / (4 sinc(h))
    return sum / (4.0L * sincRef(h2));
  }
  return (std::sin(h) - h * std::cos(h)) / (x2 * std::sin(h));
}

/// Relative error of got against ref, in units of eps of Real.
template <typename Real>
double ulpError(Real got, Ld ref) {
  const Ld scale = ref == 0 ? 1.0L : std::fabs(ref);
  return static_cast<double>(std::fabs(static_cast<Ld>(got) - ref) / scale /
                             static_cast<Ld>(std::numeric_limits<Real>::epsilon()));
}

// ---------------------------------------------------------------------------------------
// Quaternions in long double.

template <typename Scalar>
QuatLd toLd(const Eigen::Quaternion<Scalar>& q) {
  return dq::quatFromXyzw(Ld(q.x()), Ld(q.y()), Ld(q.z()), Ld(q.w()));
}

/// Rotation angle of a^-1 b in [0, pi] (inputs normalized first), via the chord: exact for
/// nearby inputs.
inline Ld angleBetweenLd(const QuatLd& a, const QuatLd& b) {
  Vec4Ld x = a.coeffs() / a.coeffs().norm();
  Vec4Ld y = b.coeffs() / b.coeffs().norm();
  const Ld d = (x - y).norm(), s = (x + y).norm();
  return 4.0L * std::atan2(std::min(d, s), std::max(d, s));
}

/// Long double SLERP of the (normalized) inputs, shortest path.
inline QuatLd slerpRef(const QuatLd& q0, const QuatLd& q1, Ld t) {
  Vec4Ld a = q0.coeffs() / q0.coeffs().norm();
  Vec4Ld b = q1.coeffs() / q1.coeffs().norm();
  if (a.dot(b) < 0) b = -b;
  const Ld angle = 2.0L * std::atan2((a - b).norm(), (a + b).norm());
  if (angle == 0) return dq::quatFromCoeffs(a);
  const Vec4Ld r = (std::sin((1.0L - t) * angle) * a + std::sin(t * angle) * b) / std::sin(angle);
  return dq::quatFromCoeffs(r);
}

/// Random unit quaternion (normalized Gaussian 4-vector), in double.
inline Eigen::Quaterniond randomUnitQuat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector4d v(n(rng), n(rng), n(rng), n(rng));
  return dq::quatFromCoeffs(Eigen::Vector4d(v / v.norm()));
}

// ---------------------------------------------------------------------------------------
// SLERP accuracy table: max rotation-angle error against slerpRef, in eps of double, over
// decades of theta (the rotation angle between the inputs).

struct AccuracyBin {
  double theta_lo = 0, theta_hi = 0;
  double max_error_eps = 0;
  long samples = 0;
};

/// Bins [1e-12, 1e-11), ..., [1e-1, 1), [1, pi - 1e-6]. For each sample: random q0 and axis,
/// q1 = q0 exp(theta axis) normalized, a random sign of q1, t uniform in [0, 1] with t = 0,
/// 1/2 and 1 mixed in. fn(q0, q1, t) -> Eigen::Quaterniond.
template <typename F>
std::vector<AccuracyBin> slerpAccuracyTable(const F& fn, int samples_per_bin = 20000,
                                            unsigned seed = 11) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<AccuracyBin> bins;
  for (int dec = -12; dec <= 0; ++dec) {
    AccuracyBin bin;
    bin.theta_lo = std::pow(10.0, dec);
    bin.theta_hi = dec < 0 ? std::pow(10.0, dec + 1) : M_PI - 1e-6;
    for (int i = 0; i < samples_per_bin; ++i) {
      const double theta =
          dec < 0 ? std::pow(10.0, dec + u(rng)) : 1.0 + u(rng) * (bin.theta_hi - 1.0);
      const Eigen::Quaterniond q0 = randomUnitQuat(rng);
      std::normal_distribution<double> n(0.0, 1.0);
      Eigen::Vector3d axis(n(rng), n(rng), n(rng));
      axis /= axis.norm();
      Eigen::Quaterniond q1 = q0 * dq::quatExp(Eigen::Vector3d(theta * axis));
      q1.coeffs() /= q1.coeffs().norm();
      if (u(rng) < 0.5) q1 = dq::negated(q1);
      double t = u(rng);
      if (i % 64 == 0) t = 0.0;
      if (i % 64 == 1) t = 1.0;
      if (i % 64 == 2) t = 0.5;
      const Eigen::Quaterniond r = fn(q0, q1, t);
      const Ld err = angleBetweenLd(toLd(r), slerpRef(toLd(q0), toLd(q1), Ld(t)));
      bin.max_error_eps = std::max(
          bin.max_error_eps, static_cast<double>(err / Ld(std::numeric_limits<double>::epsilon())));
      ++bin.samples;
    }
    bins.push_back(bin);
  }
  return bins;
}

}  // namespace dqpose::test
