// Numerically safe elementary functions for every dq template (the scalar type traits are in
// dq/scalar_type.h, the polynomial kernels in dq/detail/polynomial.h).
//
// All functions here are templated on Scalar (float, double, long double, ceres::Jet<T, N>).
// Functions with a removable singularity take the SQUARED argument where that lets them
// stay smooth for Jets at 0 (no sqrt of 0), and switch to a Taylor series below a named
// threshold chosen so that both branches agree to a few ulp there (tests probe one ulp
// either side of each threshold and compare with a long double evaluation).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include "dq/detail/polynomial.h"
#include "dq/scalar_type.h"

namespace dqpose::dq {

// ---------------------------------------------------------------------------------------
// Series coefficients (in powers of y = x^2), exposed so tests can check each one against
// a long double evaluation of the closed form.

/// sin(x)/x = sum_k (-1)^k y^k / (2k+1)!
inline constexpr std::array<long double, 9> kSincSeries = detail::seriesTable<9>(
    [](int k) { return detail::alternatingSign(k) / detail::factorial(2 * k + 1); });

/// cos(x) = sum_k (-1)^k y^k / (2k)!
inline constexpr std::array<long double, 9> kCosSeries = detail::seriesTable<9>(
    [](int k) { return detail::alternatingSign(k) / detail::factorial(2 * k); });

/// (x - sin x)/x^3 = sum_k (-1)^k y^k / (2k+3)!
inline constexpr std::array<long double, 12> kXMinusSinOverX3Series = detail::seriesTable<12>(
    [](int k) { return detail::alternatingSign(k) / detail::factorial(2 * k + 3); });

/// atan(s)/s = sum_k (-1)^k y^k / (2k+1),  y = s^2
inline constexpr std::array<long double, 12> kAtanOverXSeries = detail::seriesTable<12>(
    [](int k) { return detail::alternatingSign(k) / static_cast<long double>(2 * k + 1); });

/// 1/x^2 - cot(x/2)/(2x) = 1/12 + x^2/720 + x^4/30240 + x^6/1209600 + ...
/// The coefficient of x^(2n-2) is -(-1)^n B_2n/(2n)! = 2 zeta(2n)/(2 pi)^(2n) (radius of
/// convergence 2 pi). 22 terms keep the truncation below 0.1 ulp up to kJrInvSeriesMaxX2.
inline constexpr std::array<long double, 22> kJrInvSeries = [] {
  // n = 1..10 from the Bernoulli numbers B_2 .. B_20 (exact rationals) ...
  constexpr long double B[10] = {1.0L / 6,       -1.0L / 30,      1.0L / 42, -1.0L / 30,
                                 5.0L / 66,      -691.0L / 2730,  7.0L / 6,  -3617.0L / 510,
                                 43867.0L / 798, -174611.0L / 330};
  std::array<long double, 22> c{};
  for (int n = 1; n <= 10; ++n)
    c[n - 1] = -(n % 2 ? -1.0L : 1.0L) * B[n - 1] / detail::factorial(2 * n);
  // ... n = 11..22 from zeta(2n) = sum_k k^-2n, which converges at once there (2^-22 ~ 2e-7,
  // 16^-22 ~ 3e-27), times 2/(2 pi)^(2n).
  constexpr long double kTwoPi = 6.283185307179586476925286766559005768L;
  for (int n = 11; n <= 22; ++n) {
    long double zeta = 0.0L;
    for (int k = 16; k >= 1; --k) {
      long double p = 1.0L;
      for (int e = 0; e < 2 * n; ++e) p /= static_cast<long double>(k);
      zeta += p;
    }
    long double scale = 2.0L;
    for (int e = 0; e < 2 * n; ++e) scale /= kTwoPi;
    c[n - 1] = zeta * scale;
  }
  return c;
}();

/// d/dy (1 - cos x)/x^2 = sum_k (-1)^(k+1) (k+1) y^k / (2k+4)!,  y = x^2   (-1/24 at 0).
inline constexpr std::array<long double, 14> kOneMinusCosOverX2DerivativeSeries =
    detail::seriesTable<14>([](int k) {
      return -detail::alternatingSign(k) * static_cast<long double>(k + 1) /
             detail::factorial(2 * k + 4);
    });

/// d/dy (x - sin x)/x^3 = sum_k (-1)^(k+1) (k+1) y^k / (2k+5)!,  y = x^2   (-1/120 at 0).
inline constexpr std::array<long double, 14> kXMinusSinOverX3DerivativeSeries =
    detail::seriesTable<14>([](int k) {
      return -detail::alternatingSign(k) * static_cast<long double>(k + 1) /
             detail::factorial(2 * k + 5);
    });

// ---------------------------------------------------------------------------------------

namespace detail {

/// f(x) from x2 = x^2 for a function with a removable singularity at 0: its series in x^2 below
/// max_x2 (no sqrt of 0, so Jets get the right derivative at 0 and near it), closed(x) with
/// x = sqrt(x2) at and above it.
template <typename Scalar, std::size_t N, typename Closed>
Scalar seriesOrClosedForm(const Scalar& x2, const RealOf<Scalar>& max_x2,
                          const std::array<long double, N>& series, Closed&& closed) {
  using std::sqrt;
  if (x2 < Scalar(max_x2)) return horner(x2, series);
  return closed(Scalar(sqrt(x2)));
}

}  // namespace detail

/// Below this x^2, sinc/cos use their series (8-9 terms: < 1 ulp at the threshold).
template <typename Scalar>
constexpr RealOf<Scalar> kSincSeriesMaxX2 = RealOf<Scalar>(0.1);

/// sin(x)/x as a function of x^2 (x = sqrt(x2) >= 0); smooth for Jets at x2 = 0.
template <typename Scalar>
Scalar sincFromSquared(const Scalar& x2) {
  return detail::seriesOrClosedForm(x2, kSincSeriesMaxX2<Scalar>, kSincSeries, [](const Scalar& x) {
    using std::sin;
    return Scalar(sin(x) / x);
  });
}

/// sin(x)/x for any x.
/// Uses the series 1 - x^2/6 + x^4/120 - ... for x^2 < kSincSeriesMaxX2, so Jets get the
/// right derivative at 0 and near it.
template <typename Scalar>
Scalar sinc(const Scalar& x) {
  using std::sin;
  const Scalar x2 = x * x;
  if (x2 < Scalar(kSincSeriesMaxX2<Scalar>)) return detail::horner(x2, kSincSeries);
  return sin(x) / x;
}

/// cos(sqrt(x2)); smooth for Jets at x2 = 0.
template <typename Scalar>
Scalar cosFromSquared(const Scalar& x2) {
  return detail::seriesOrClosedForm(x2, kSincSeriesMaxX2<Scalar>, kCosSeries, [](const Scalar& x) {
    using std::cos;
    return Scalar(cos(x));
  });
}

/// (1 - cos x)/x^2 = sinc(x/2)^2 / 2, from x^2; no cancellation anywhere.
template <typename Scalar>
Scalar oneMinusCosOverX2(const Scalar& x2) {
  const Scalar s = sincFromSquared(Scalar(0.25) * x2);
  return Scalar(0.5) * s * s;
}

/// Below this x^2, (x - sin x)/x^3 uses its series; above, cancellation costs < 3 ulp.
template <typename Scalar>
constexpr RealOf<Scalar> kXMinusSinSeriesMaxX2 = RealOf<Scalar>(2.0);

/// (x - sin x)/x^3 from x^2; series below kXMinusSinSeriesMaxX2 where the closed form cancels.
template <typename Scalar>
Scalar xMinusSinOverX3(const Scalar& x2) {
  return detail::seriesOrClosedForm(x2, kXMinusSinSeriesMaxX2<Scalar>, kXMinusSinOverX3Series,
                                    [&](const Scalar& x) {
                                      using std::sin;
                                      return Scalar((x - sin(x)) / (x2 * x));
                                    });
}

/// Below this (s/w)^2, atan2(s, w)/s uses the atan series (< 1 ulp at the threshold).
template <typename Scalar>
constexpr RealOf<Scalar> kAtanSeriesMaxRatio2 = RealOf<Scalar>(0.01);

/// atan2(s, w) / s for s >= 0, any w (w < 0 gives angles in (pi/2, pi]).
/// Takes s^2 so Jets are smooth at s = 0: for s^2 < kAtanSeriesMaxRatio2 * w^2 and w > 0 it
/// uses (1/w) * atan(r)/r with r = s/w, as a series in r^2.
template <typename Scalar>
Scalar atan2OverX(const Scalar& s2, const Scalar& w) {
  using std::atan2;
  using std::sqrt;
  if (w > Scalar(0) && s2 < Scalar(kAtanSeriesMaxRatio2<Scalar>) * w * w) {
    return detail::horner(s2 / (w * w), kAtanOverXSeries) / w;
  }
  const Scalar s = sqrt(s2);
  return atan2(s, w) / s;
}

/// Below this x^2 the derivative of (1 - cos x)/x^2 uses its series (truncation 2e-22 at the
/// threshold); the closed form (x sin x + 2 cos x - 2)/(2 x^4) at and above it is within ~4 ulp.
template <typename Scalar>
constexpr RealOf<Scalar> kOneMinusCosDerivativeSeriesMaxX2 = RealOf<Scalar>(6.0);
/// Below this x^2 the derivative of (x - sin x)/x^3 uses its series (truncation 7e-21 at the
/// threshold); the closed form (3 sin x - x (2 + cos x))/(2 x^5) at and above it is within ~4 ulp.
template <typename Scalar>
constexpr RealOf<Scalar> kXMinusSinDerivativeSeriesMaxX2 = RealOf<Scalar>(9.0);
static_assert(kOneMinusCosDerivativeSeriesMaxX2<double> <= kXMinusSinDerivativeSeriesMaxX2<double>);

/// d/dy of the two coefficients of the SO3 Jacobian, A(y) = (1 - cos x)/x^2 and
/// B(y) = (x - sin x)/x^3, y = x^2 (used by the SE3 Jacobians and SQUAD's angular acceleration).
template <typename Scalar>
struct JacobianCoefficientDerivatives {
  Scalar one_minus_cos;  ///< dA/dy (-1/24 at 0)
  Scalar x_minus_sin;    ///< dB/dy (-1/120 at 0)
};

/// dA/dy and dB/dy at y = x^2 (JacobianCoefficientDerivatives): series below their thresholds,
/// closed forms sharing one sqrt, sin and cos above; smooth for Jets at 0.
template <typename Scalar>
JacobianCoefficientDerivatives<Scalar> jacobianCoefficientDerivatives(const Scalar& x2) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (x2 < Scalar(kOneMinusCosDerivativeSeriesMaxX2<Scalar>)) {
    return {detail::horner(x2, kOneMinusCosOverX2DerivativeSeries),
            detail::horner(x2, kXMinusSinOverX3DerivativeSeries)};
  }
  const Scalar x = sqrt(x2);
  const Scalar sx = sin(x), cx = cos(x);
  const Scalar da = (x * sx + Scalar(2) * cx - Scalar(2)) / (Scalar(2) * x2 * x2);
  if (x2 < Scalar(kXMinusSinDerivativeSeriesMaxX2<Scalar>))
    return {da, detail::horner(x2, kXMinusSinOverX3DerivativeSeries)};
  return {da, (Scalar(3) * sx - x * (Scalar(2) + cx)) / (Scalar(2) * x2 * x2 * x)};
}

/// Below this x^2, the Jr^-1 coefficient uses its series; above, the closed form's
/// cancellation costs < 3 ulp (measured in tests/dq/test_scalar.cpp).
template <typename Scalar>
constexpr RealOf<Scalar> kJrInvSeriesMaxX2 = RealOf<Scalar>(6.0);

/// 1/x^2 - (1 + cos x)/(2 x sin x) = 1/x^2 - cot(x/2)/(2x), the [phi]x^2 coefficient of the
/// inverse right Jacobian of SO3; from x^2, finite for |x| < 2 pi (0 at... never; 1/pi^2 at pi).
template <typename Scalar>
Scalar jrInvCoefficient(const Scalar& x2) {
  using std::sqrt;
  using std::tan;
  if (x2 < Scalar(kJrInvSeriesMaxX2<Scalar>)) return detail::horner(x2, kJrInvSeries);
  const Scalar x = sqrt(x2);
  // cot(x/2) = cos/sin, written as 1/tan; at x = pi, tan is huge and cot ~ 0: fine.
  return Scalar(1) / x2 - Scalar(1) / (Scalar(2) * x * tan(Scalar(0.5) * x));
}

}  // namespace dqpose::dq
