// Tests of dq/scalar.h: every series coefficient against an independent long double
// evaluation, the truncation error of every series at its threshold, every branch threshold
// probed one ulp either side (float and double), accuracy scans, and Jet derivatives.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "dq/scalar.h"
#include "support/rotation_reference.h"

using namespace dqpose;

namespace {

using test::Ld;
using test::ulpError;
using Jet1 = ceres::Jet<double, 1>;

constexpr Ld kLdEps = LDBL_EPSILON;

Ld factorialLd(int n) { return std::tgamma(static_cast<Ld>(n + 1)); }

// ---------------------------------------------------------------------------------------
// Coefficients.

TEST(ScalarSeries, SincCoefficients) {
  for (std::size_t k = 0; k < dq::kSincSeries.size(); ++k) {
    const Ld ref = ((k % 2) ? -1.0L : 1.0L) / factorialLd(2 * k + 1);
    EXPECT_LE(std::fabs(dq::kSincSeries[k] - ref), 8 * kLdEps * std::fabs(ref)) << "k = " << k;
  }
}

TEST(ScalarSeries, CosCoefficients) {
  for (std::size_t k = 0; k < dq::kCosSeries.size(); ++k) {
    const Ld ref = ((k % 2) ? -1.0L : 1.0L) / factorialLd(2 * k);
    EXPECT_LE(std::fabs(dq::kCosSeries[k] - ref), 8 * kLdEps * std::fabs(ref)) << "k = " << k;
  }
}

TEST(ScalarSeries, XMinusSinOverX3Coefficients) {
  for (std::size_t k = 0; k < dq::kXMinusSinOverX3Series.size(); ++k) {
    const Ld ref = ((k % 2) ? -1.0L : 1.0L) / factorialLd(2 * k + 3);
    EXPECT_LE(std::fabs(dq::kXMinusSinOverX3Series[k] - ref), 8 * kLdEps * std::fabs(ref))
        << "k = " << k;
  }
}

TEST(ScalarSeries, AtanOverXCoefficients) {
  for (std::size_t k = 0; k < dq::kAtanOverXSeries.size(); ++k) {
    const Ld ref = ((k % 2) ? -1.0L : 1.0L) / static_cast<Ld>(2 * k + 1);
    EXPECT_LE(std::fabs(dq::kAtanOverXSeries[k] - ref), 2 * kLdEps * std::fabs(ref)) << "k = " << k;
  }
}

// 1/x^2 - cot(x/2)/(2x) = (sin h - h cos h)/(x^2 sin h), h = x/2: the Taylor coefficients by
// power-series division of two factorial series, independent of the Bernoulli numbers used in
// dq/scalar.h.
TEST(ScalarSeries, JrInvCoefficients) {
  constexpr int kN = 24;
  Ld a[kN], b[kN], c[kN];
  for (int m = 0; m < kN; ++m) {
    const Ld quarter_m = std::pow(0.25L, m);
    a[m] = ((m % 2) ? -1.0L : 1.0L) * 2.0L * (m + 1) * quarter_m / factorialLd(2 * m + 3);
    b[m] = ((m % 2) ? -1.0L : 1.0L) * 4.0L * quarter_m / factorialLd(2 * m + 1);
  }
  for (int m = 0; m < kN; ++m) {
    Ld acc = a[m];
    for (int j = 1; j <= m; ++j) acc -= b[j] * c[m - j];
    c[m] = acc / b[0];
  }
  EXPECT_NEAR(static_cast<double>(c[0]), 1.0 / 12.0, 1e-18);
  EXPECT_NEAR(static_cast<double>(c[1]), 1.0 / 720.0, 1e-19);
  for (std::size_t k = 0; k < dq::kJrInvSeries.size(); ++k) {
    EXPECT_LE(std::fabs(dq::kJrInvSeries[k] - c[k]), 64 * kLdEps * std::fabs(c[k])) << "k = " << k;
  }
}

// ---------------------------------------------------------------------------------------
// Truncation: each series, summed in long double at its threshold, against the reference
// function. The series must be good to well below one double ulp where it is used.

template <std::size_t N>
Ld seriesAt(const std::array<long double, N>& c, Ld y) {
  return dq::detail::horner<long double>(y, c);
}

TEST(ScalarSeries, TruncationAtThresholds) {
  const Ld ts = dq::kSincSeriesMaxX2<double>;
  EXPECT_LE(static_cast<double>(std::fabs(seriesAt(dq::kSincSeries, ts) - test::sincRef(ts)) /
                                DBL_EPSILON),
            0.05);
  EXPECT_LE(
      static_cast<double>(std::fabs(seriesAt(dq::kCosSeries, ts) - test::cosRef(ts)) / DBL_EPSILON),
      0.05);
  const Ld tx = dq::kXMinusSinSeriesMaxX2<double>;
  EXPECT_LE(static_cast<double>(
                std::fabs(seriesAt(dq::kXMinusSinOverX3Series, tx) - test::xMinusSinOverX3Ref(tx)) /
                (DBL_EPSILON * test::xMinusSinOverX3Ref(tx))),
            0.05);
  const Ld ta = dq::kAtanSeriesMaxRatio2<double>;
  EXPECT_LE(static_cast<double>(
                std::fabs(seriesAt(dq::kAtanOverXSeries, ta) - test::atan2OverXRef(ta, 1.0L)) /
                DBL_EPSILON),
            0.05);
  const Ld tj = dq::kJrInvSeriesMaxX2<double>;
  const Ld jr_ref = test::jrInvCoefficientRef(tj);
  EXPECT_LE(static_cast<double>(std::fabs(seriesAt(dq::kJrInvSeries, tj) - jr_ref) /
                                (DBL_EPSILON * jr_ref)),
            0.5);
}

// ---------------------------------------------------------------------------------------
// Branch thresholds, one ulp either side, float and double.

template <typename T>
class ScalarThreshold : public ::testing::Test {};
using RealTypes = ::testing::Types<float, double>;
TYPED_TEST_SUITE(ScalarThreshold, RealTypes);

// f(x) and the reference at nextafter(thr, 0) (series side) and at thr, nextafter(thr, inf)
// (closed side): within tol_series / tol_closed ulp, and the jump across the threshold within
// tol_closed ulp of the reference jump.
template <typename T, typename F, typename R>
void probeThreshold(const std::string& name, T thr, const F& f, const R& ref, double tol_series,
                    double tol_closed = -1) {
  if (tol_closed < 0) tol_closed = tol_series;
  const T below = std::nextafter(thr, T(0));
  const T above = std::nextafter(thr, T(INFINITY));
  EXPECT_LE(ulpError<T>(f(below), ref(below)), tol_series)
      << name << " at x2 = " << static_cast<double>(below);
  for (const T x : {thr, above}) {
    EXPECT_LE(ulpError<T>(f(x), ref(x)), tol_closed)
        << name << " at x2 = " << static_cast<double>(x);
  }
  const Ld jump = static_cast<Ld>(f(thr)) - static_cast<Ld>(f(below));
  const Ld ref_jump = ref(static_cast<Ld>(thr)) - ref(static_cast<Ld>(below));
  EXPECT_LE(static_cast<double>(std::fabs(jump - ref_jump) /
                                (std::numeric_limits<T>::epsilon() * std::fabs(ref(thr)))),
            tol_series + tol_closed)
      << name << " jump across the threshold";
}

TYPED_TEST(ScalarThreshold, Sinc) {
  using T = TypeParam;
  probeThreshold<T>(
      "sincFromSquared", dq::kSincSeriesMaxX2<T>, [](T x2) { return dq::sincFromSquared(x2); },
      [](Ld x2) { return test::sincRef(x2); }, 1.0);
  // sinc(x) squares x itself: probe x around sqrt(threshold).
  const T root = std::sqrt(dq::kSincSeriesMaxX2<T>);
  for (const T x : {std::nextafter(root, T(0)), root, std::nextafter(root, T(1))}) {
    const Ld xl = x;
    EXPECT_LE(ulpError<T>(dq::sinc(x), test::sincRef(xl * xl)), 1.5)
        << "sinc at " << static_cast<double>(x);
    EXPECT_LE(ulpError<T>(dq::sinc(T(-x)), test::sincRef(xl * xl)), 1.5);
  }
}

TYPED_TEST(ScalarThreshold, Cos) {
  using T = TypeParam;
  probeThreshold<T>(
      "cosFromSquared", dq::kSincSeriesMaxX2<T>, [](T x2) { return dq::cosFromSquared(x2); },
      [](Ld x2) { return test::cosRef(x2); }, 1.0);
}

TYPED_TEST(ScalarThreshold, OneMinusCos) {
  using T = TypeParam;
  // The sinc threshold seen through x2/4.
  probeThreshold<T>(
      "oneMinusCosOverX2", T(4) * dq::kSincSeriesMaxX2<T>,
      [](T x2) { return dq::oneMinusCosOverX2(x2); },
      [](Ld x2) { return test::oneMinusCosOverX2Ref(x2); }, 2.0);
}

TYPED_TEST(ScalarThreshold, XMinusSin) {
  using T = TypeParam;
  probeThreshold<T>(
      "xMinusSinOverX3", dq::kXMinusSinSeriesMaxX2<T>, [](T x2) { return dq::xMinusSinOverX3(x2); },
      [](Ld x2) { return test::xMinusSinOverX3Ref(x2); }, 2.0);
}

TYPED_TEST(ScalarThreshold, AtanOverX) {
  using T = TypeParam;
  for (const T w : {T(1), T(0.7), T(1e-3), T(25)}) {
    const T thr = dq::kAtanSeriesMaxRatio2<T> * w * w;
    probeThreshold<T>(
        "atan2OverX(w = " + std::to_string(w) + ")", thr,
        [w](T s2) { return dq::atan2OverX(s2, w); },
        [w](Ld s2) { return test::atan2OverXRef(s2, static_cast<Ld>(w)); }, 1.5);
  }
}

TYPED_TEST(ScalarThreshold, JrInv) {
  using T = TypeParam;
  // Both sides within a few ulp: the series runs up to x^2 = 6 (22 terms), where the closed
  // form 1/x^2 - cot(x/2)/(2x) has stopped cancelling badly.
  probeThreshold<T>(
      "jrInvCoefficient", dq::kJrInvSeriesMaxX2<T>, [](T x2) { return dq::jrInvCoefficient(x2); },
      [](Ld x2) { return test::jrInvCoefficientRef(x2); }, 1.0, 3.0);
}

// ---------------------------------------------------------------------------------------
// Accuracy over the ranges the rotation code uses, both branches.

template <typename T, typename F, typename R>
double worstUlp(T lo, T hi, int n, const F& f, const R& ref, bool absolute = false) {
  double worst = 0;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const T x = static_cast<T>(lo + (hi - lo) * u(rng));
    const Ld r = ref(static_cast<Ld>(x));
    const double e = absolute
                         ? static_cast<double>(std::fabs(static_cast<Ld>(f(x)) - r) /
                                               static_cast<Ld>(std::numeric_limits<T>::epsilon()))
                         : ulpError<T>(f(x), r);
    worst = std::max(worst, e);
  }
  return worst;
}

TYPED_TEST(ScalarThreshold, AccuracyScans) {
  using T = TypeParam;
  const T quarter_pi2 = T(M_PI * M_PI / 4);
  const T pi2 = T(M_PI * M_PI);
  // sinc(x), cos(x) for x <= pi/2 (quatExp uses theta/2).
  EXPECT_LE(worstUlp<T>(
                T(0), quarter_pi2, 20000, [](T y) { return dq::sincFromSquared(y); },
                [](Ld y) { return test::sincRef(y); }),
            1.5);
  EXPECT_LE(worstUlp<T>(
                T(0), quarter_pi2, 20000, [](T y) { return dq::cosFromSquared(y); },
                [](Ld y) { return test::cosRef(y); }, true),
            1.0);
  EXPECT_LE(worstUlp<T>(
                T(0), pi2, 20000, [](T y) { return dq::oneMinusCosOverX2(y); },
                [](Ld y) { return test::oneMinusCosOverX2Ref(y); }),
            2.5);
  EXPECT_LE(worstUlp<T>(
                T(0), pi2, 20000, [](T y) { return dq::xMinusSinOverX3(y); },
                [](Ld y) { return test::xMinusSinOverX3Ref(y); }),
            2.5);
  EXPECT_LE(worstUlp<T>(
                T(0), T(1), 20000, [](T s2) { return dq::atan2OverX(s2, T(0.5)); },
                [](Ld s2) { return test::atan2OverXRef(s2, 0.5L); }),
            2.0);
  // Jr^-1 coefficient: a few ulp on both sides of the threshold.
  EXPECT_LE(worstUlp<T>(
                T(0), dq::kJrInvSeriesMaxX2<T>, 20000, [](T y) { return dq::jrInvCoefficient(y); },
                [](Ld y) { return test::jrInvCoefficientRef(y); }),
            2.0);
  EXPECT_LE(worstUlp<T>(
                dq::kJrInvSeriesMaxX2<T>, pi2, 20000, [](T y) { return dq::jrInvCoefficient(y); },
                [](Ld y) { return test::jrInvCoefficientRef(y); }),
            3.0);
}

TEST(ScalarFunctions, SpecialValues) {
  EXPECT_EQ(dq::sincFromSquared(0.0), 1.0);
  EXPECT_EQ(dq::cosFromSquared(0.0), 1.0);
  EXPECT_EQ(dq::oneMinusCosOverX2(0.0), 0.5);
  EXPECT_EQ(dq::xMinusSinOverX3(0.0), static_cast<double>(1.0L / 6.0L));
  EXPECT_EQ(dq::jrInvCoefficient(0.0), static_cast<double>(1.0L / 12.0L));
  EXPECT_EQ(dq::atan2OverX(0.0, 2.0), 0.5);
  // w < 0 goes through atan2: angles in (pi/2, pi].
  EXPECT_NEAR(dq::atan2OverX(1.0, -1.0), 3 * M_PI / 4, 4e-16);
  EXPECT_NEAR(dq::atan2OverX(1e-24, -1.0) * 1e-12, M_PI - 1e-12, 4e-16);
  // At x = pi: 1/pi^2 (cot(pi/2) = 0).
  EXPECT_NEAR(dq::jrInvCoefficient(M_PI * M_PI), 1.0 / (M_PI * M_PI), 4e-16);
  EXPECT_DOUBLE_EQ(dq::sinc(-0.5), dq::sinc(0.5));
  EXPECT_EQ(dq::kPi<float>, static_cast<float>(M_PI));
  EXPECT_EQ(dq::epsilon<Jet1>(), DBL_EPSILON);
  Jet1 j(2.5, 0);
  EXPECT_EQ(dq::realValue(j), 2.5);
  EXPECT_EQ(dq::realValue(1.25f), 1.25f);
}

// ---------------------------------------------------------------------------------------
// Jets: derivatives at 0 (series) and on both sides of each threshold, against central
// differences of the long double references.

template <typename F, typename R>
void checkJetDerivative(const std::string& name, double x, const F& f, const R& ref, double tol) {
  const Jet1 y = f(Jet1(x, 0));
  EXPECT_LE(ulpError<double>(y.a, ref(x)), 4.0) << name;
  const Ld h = std::min(1e-5L * std::max(1.0L, std::fabs(static_cast<Ld>(x))),
                        0.5L * std::fabs(static_cast<Ld>(x)));
  const Ld fd = (ref(x + h) - ref(x - h)) / (2 * h);
  EXPECT_NEAR(y.v[0], static_cast<double>(fd), tol * std::max(1.0L, std::fabs(fd)))
      << name << " at " << x;
}

TEST(ScalarJet, DerivativesAtZero) {
  EXPECT_DOUBLE_EQ(dq::sincFromSquared(Jet1(0.0, 0)).v[0], -1.0 / 6.0);
  EXPECT_DOUBLE_EQ(dq::cosFromSquared(Jet1(0.0, 0)).v[0], -0.5);
  EXPECT_DOUBLE_EQ(dq::oneMinusCosOverX2(Jet1(0.0, 0)).v[0], -1.0 / 24.0);
  EXPECT_DOUBLE_EQ(dq::xMinusSinOverX3(Jet1(0.0, 0)).v[0], -1.0 / 120.0);
  EXPECT_DOUBLE_EQ(dq::jrInvCoefficient(Jet1(0.0, 0)).v[0], 1.0 / 720.0);
  // d/ds2 atan2(s, w)/s at s = 0 = -1/(3 w^3).
  EXPECT_DOUBLE_EQ(dq::atan2OverX(Jet1(0.0, 0), Jet1(2.0)).v[0], -1.0 / 24.0);
  // sinc(x) at x = 0: derivative 0, finite.
  EXPECT_EQ(dq::sinc(Jet1(0.0, 0)).v[0], 0.0);
}

TEST(ScalarJet, DerivativesAcrossThresholds) {
  const auto sinc_ref = [](Ld y) { return test::sincRef(y); };
  const auto cos_ref = [](Ld y) { return test::cosRef(y); };
  const auto xms_ref = [](Ld y) { return test::xMinusSinOverX3Ref(y); };
  const auto jr_ref = [](Ld y) { return test::jrInvCoefficientRef(y); };
  const auto atan_ref = [](Ld s2) { return test::atan2OverXRef(s2, 1.0L); };
  for (const double y : {1e-8, 0.05, std::nextafter(0.1, 0.0), 0.1, 1.5, 2.0}) {
    checkJetDerivative(
        "sincFromSquared", y, [](Jet1 x) { return dq::sincFromSquared(x); }, sinc_ref, 1e-9);
    checkJetDerivative(
        "cosFromSquared", y, [](Jet1 x) { return dq::cosFromSquared(x); }, cos_ref, 1e-9);
  }
  for (const double y : {1e-8, 1.0, std::nextafter(2.0, 0.0), 2.0, 5.0}) {
    checkJetDerivative(
        "xMinusSinOverX3", y, [](Jet1 x) { return dq::xMinusSinOverX3(x); }, xms_ref, 1e-9);
  }
  for (const double y : {1e-8, 0.5, std::nextafter(1.0, 0.0), 1.0, 4.0, 9.0}) {
    checkJetDerivative(
        "jrInvCoefficient", y, [](Jet1 x) { return dq::jrInvCoefficient(x); }, jr_ref, 1e-9);
  }
  for (const double s2 : {1e-8, std::nextafter(0.01, 0.0), 0.01, 0.5, 3.0}) {
    checkJetDerivative(
        "atan2OverX", s2, [](Jet1 x) { return dq::atan2OverX(x, Jet1(1.0)); }, atan_ref, 1e-9);
  }
}

// ---------------------------------------------------------------------------------------
// The derivatives of the SO3 Jacobian coefficients, d/dy (1 - cos x)/x^2 and d/dy (x - sin x)/x^3
// (y = x^2; used by the SE3 Jacobians and SQUAD's angular acceleration): coefficients, truncation
// at the thresholds, one ulp either side in float and double, accuracy over [0, pi^2], and that
// they are the derivatives of oneMinusCosOverX2 / xMinusSinOverX3.

// Long double references: series with recurrence-built terms for y < 1, closed forms above.
Ld aPrimeRef(Ld y) {
  if (y < 1) {
    Ld term = 1.0L / 24.0L, sum = -term;  // k = 0: -(1)/4!
    for (int k = 1; k < 40; ++k) {
      term *= y / (Ld(2 * k + 3) * Ld(2 * k + 4));  // y^k / (2k+4)!
      sum += ((k % 2) ? 1.0L : -1.0L) * Ld(k + 1) * term;
    }
    return sum;
  }
  const Ld x = std::sqrt(y);
  return (x * std::sin(x) - 2 * (1 - std::cos(x))) / (2 * y * y);
}
Ld bPrimeRef(Ld y) {
  if (y < 1) {
    Ld term = 1.0L / 120.0L, sum = -term;
    for (int k = 1; k < 40; ++k) {
      term *= y / (Ld(2 * k + 4) * Ld(2 * k + 5));
      sum += ((k % 2) ? 1.0L : -1.0L) * Ld(k + 1) * term;
    }
    return sum;
  }
  const Ld x = std::sqrt(y);
  return (3 * std::sin(x) - 2 * x - x * std::cos(x)) / (2 * y * y * x);
}

TEST(ScalarSeries, JacobianCoefficientDerivatives) {
  for (std::size_t k = 0; k < dq::kOneMinusCosOverX2DerivativeSeries.size(); ++k) {
    const Ld sign = (k % 2) ? 1.0L : -1.0L;
    const Ld r1 = sign * Ld(k + 1) / factorialLd(2 * k + 4);
    const Ld r2 = sign * Ld(k + 1) / factorialLd(2 * k + 5);
    EXPECT_LE(std::fabs(dq::kOneMinusCosOverX2DerivativeSeries[k] - r1),
              16 * kLdEps * std::fabs(r1))
        << k;
    EXPECT_LE(std::fabs(dq::kXMinusSinOverX3DerivativeSeries[k] - r2), 16 * kLdEps * std::fabs(r2))
        << k;
  }
  EXPECT_EQ(dq::kOneMinusCosOverX2DerivativeSeries[0], -1.0L / 24.0L);
  EXPECT_EQ(dq::kXMinusSinOverX3DerivativeSeries[0], -1.0L / 120.0L);
  // Truncation at the thresholds: well below one double ulp.
  const Ld ta = dq::kOneMinusCosDerivativeSeriesMaxX2<double>;
  EXPECT_LE(std::fabs(seriesAt(dq::kOneMinusCosOverX2DerivativeSeries, ta) - aPrimeRef(ta)),
            0.05L * DBL_EPSILON * std::fabs(aPrimeRef(ta)));
  const Ld tb = dq::kXMinusSinDerivativeSeriesMaxX2<double>;
  EXPECT_LE(std::fabs(seriesAt(dq::kXMinusSinOverX3DerivativeSeries, tb) - bPrimeRef(tb)),
            0.05L * DBL_EPSILON * std::fabs(bPrimeRef(tb)));
  // They are the y-derivatives of (1 - cos x)/x^2 and (x - sin x)/x^3: central differences in y.
  for (double y : {0.0, 1e-6, 0.3, 2.0, 5.0, 7.0, 9.5, 12.0}) {
    const double h = y > 0.0 ? std::min(1e-5, 0.5 * y) : 1e-5;  // forward difference at y = 0 only
    const double yp = y + h, ym = std::max(0.0, y - h);
    const double na = (dq::oneMinusCosOverX2(yp) - dq::oneMinusCosOverX2(ym)) / (yp - ym);
    const double nb = (dq::xMinusSinOverX3(yp) - dq::xMinusSinOverX3(ym)) / (yp - ym);
    const double tol = y == 0.0 ? 1e-6 : 1e-9;
    EXPECT_NEAR(dq::jacobianCoefficientDerivatives(y).one_minus_cos, na, tol) << y;
    EXPECT_NEAR(dq::jacobianCoefficientDerivatives(y).x_minus_sin, nb, tol) << y;
  }
}

TYPED_TEST(ScalarThreshold, JacobianCoefficientDerivatives) {
  using T = TypeParam;
  const T ta = dq::kOneMinusCosDerivativeSeriesMaxX2<T>,
          tb = dq::kXMinusSinDerivativeSeriesMaxX2<T>;
  for (const T y : {std::nextafter(ta, T(0)), ta, std::nextafter(ta, T(100))}) {
    EXPECT_LE(ulpError<T>(dq::jacobianCoefficientDerivatives(y).one_minus_cos, aPrimeRef(y)), 5.0)
        << y;
  }
  for (const T y : {std::nextafter(tb, T(0)), tb, std::nextafter(tb, T(100))}) {
    EXPECT_LE(ulpError<T>(dq::jacobianCoefficientDerivatives(y).x_minus_sin, bPrimeRef(y)), 5.0)
        << y;
  }
  // Over the range the SE3 Jacobians and SQUAD use (|x| <= pi), both branches.
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.0, M_PI * M_PI);
  double wa = 0, wb = 0;
  for (int i = 0; i < 20000; ++i) {
    const T y = static_cast<T>(u(rng));
    wa = std::max(wa,
                  ulpError<T>(dq::jacobianCoefficientDerivatives(y).one_minus_cos, aPrimeRef(y)));
    wb = std::max(wb, ulpError<T>(dq::jacobianCoefficientDerivatives(y).x_minus_sin, bPrimeRef(y)));
  }
  EXPECT_LE(wa, 5.0);
  EXPECT_LE(wb, 5.0);
}

}  // namespace
