#include "fusion/calib/time_offset_search.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <unsupported/Eigen/FFT>

#include "fusion/calib/kernel_smoother.h"

namespace dqpose::fusion::calib {
namespace {

/// |S_0 w| on a grid of the log's own clock, with a validity mask.
struct GridSignal {
  double start = 0.0;
  std::vector<double> value;
  std::vector<double> mask;  ///< 1 or 0
};

GridSignal magnitudeGrid(const RateSamples& r, double sigma, double step, double gap_factor) {
  GridSignal g;
  const double max_gap = gap_factor * medianStep(r.t_s);
  const KernelSmoother smoother(r.t_s, sigma, max_gap);
  g.start = smoother.firstCovered();
  const double end = smoother.lastCovered();
  if (!(end > g.start)) return g;
  const auto n = static_cast<std::size_t>(std::floor((end - g.start) / step)) + 1;
  g.value.assign(n, 0.0);
  g.mask.assign(n, 0.0);
  KernelWeights kw;
  for (std::size_t j = 0; j < n; ++j) {
    if (!smoother.weights(g.start + static_cast<double>(j) * step, 0, &kw)) continue;
    g.value[j] = applyKernel(kw, r.omega).norm();
    g.mask[j] = 1.0;
  }
  return g;
}

/// Mean and standard deviation of the masked values; the values are replaced by value - mean.
void centre(GridSignal* g, double* stddev) {
  double n = 0.0, s = 0.0;
  for (std::size_t j = 0; j < g->value.size(); ++j) {
    n += g->mask[j];
    s += g->mask[j] * g->value[j];
  }
  const double mean = n > 0.0 ? s / n : 0.0;
  double ss = 0.0;
  for (std::size_t j = 0; j < g->value.size(); ++j) {
    g->value[j] = g->mask[j] * (g->value[j] - mean);
    ss += g->value[j] * g->value[j];
  }
  *stddev = n > 1.0 ? std::sqrt(ss / n) : 0.0;
}

/// c(L) = sum_j a_j b_{j+L} for L in [-(na - 1), nb - 1], stored at index L + na - 1. Real
/// signals: half spectra (N / 2 + 1 bins).
class CrossCorrelator {
 public:
  CrossCorrelator(std::size_t na, std::size_t nb) : na_(na), nb_(nb) {
    n_ = 2;
    while (n_ < na + nb) n_ *= 2;
    fft_.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  }
  std::vector<std::complex<double>> spectrum(const std::vector<double>& x) {
    std::vector<double> padded(n_, 0.0);
    std::copy(x.begin(), x.end(), padded.begin());
    std::vector<std::complex<double>> s;
    fft_.fwd(s, padded);
    return s;
  }
  std::vector<double> correlate(const std::vector<std::complex<double>>& A,
                                const std::vector<std::complex<double>>& B) {
    std::vector<std::complex<double>> p(A.size());
    for (std::size_t k = 0; k < A.size(); ++k) p[k] = std::conj(A[k]) * B[k];
    std::vector<double> c;
    fft_.inv(c, p, static_cast<Eigen::Index>(n_));
    std::vector<double> out(na_ + nb_ - 1);
    for (std::size_t i = 0; i < out.size(); ++i) {
      const long lag = static_cast<long>(i) - static_cast<long>(na_ - 1);
      out[i] = c[static_cast<std::size_t>((lag + static_cast<long>(n_)) % static_cast<long>(n_))];
    }
    return out;
  }

 private:
  std::size_t na_, nb_, n_;
  Eigen::FFT<double> fft_;
};

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[512];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

}  // namespace

OffsetSearchResult searchTimeOffset(const RateSamples& pose, const RateSamples& imu,
                                    const OffsetSearchOptions& o) {
  OffsetSearchResult res;
  const double pose_span = pose.t_s.empty() ? 0.0 : pose.t_s.back() - pose.t_s.front();
  const double imu_span = imu.t_s.empty() ? 0.0 : imu.t_s.back() - imu.t_s.front();
  if (pose.t_s.size() < 2 || imu.t_s.size() < 2 ||
      std::min(pose_span, imu_span) < o.min_overlap_s) {
    res.status = OffsetSearchStatus::kTooShort;
    res.message = fmt(
        "the pose log covers %.3f s and the IMU log %.3f s: the time offset search needs at least "
        "%.3f s of overlap, so each log must be at least that long",
        pose_span, imu_span, o.min_overlap_s);
    return res;
  }
  const double longest = std::max(pose_span, imu_span);
  res.step_s = std::max(o.step_s, longest / static_cast<double>(o.max_grid));
  const double h = res.step_s;
  GridSignal x = magnitudeGrid(pose, o.sigma_s, h, o.gap_factor);
  GridSignal y = magnitudeGrid(imu, o.sigma_s, h, o.gap_factor);
  centre(&x, &res.pose_rate_std);
  centre(&y, &res.imu_rate_std);
  if (res.pose_rate_std < o.min_rate_std || res.imu_rate_std < o.min_rate_std) {
    res.status = OffsetSearchStatus::kNoRotation;
    res.message = fmt(
        "no rotation (degenerate motion): the angular rate magnitude varies by %.4f rad/s (std) in "
        "the poses and %.4f in the IMU, below the %.3f needed to find the time offset",
        res.pose_rate_std, res.imu_rate_std, o.min_rate_std);
    return res;
  }
  const std::size_t na = x.value.size(), nb = y.value.size();
  std::vector<double> x2(na), y2(nb);
  for (std::size_t j = 0; j < na; ++j) x2[j] = x.value[j] * x.value[j];
  for (std::size_t i = 0; i < nb; ++i) y2[i] = y.value[i] * y.value[i];
  CrossCorrelator cc(na, nb);
  const auto Ma = cc.spectrum(x.mask), Xa = cc.spectrum(x.value), X2a = cc.spectrum(x2);
  const auto Mb = cc.spectrum(y.mask), Yb = cc.spectrum(y.value), Y2b = cc.spectrum(y2);
  const std::vector<double> n = cc.correlate(Ma, Mb), sx = cc.correlate(Xa, Mb),
                            sy = cc.correlate(Ma, Yb), sxx = cc.correlate(X2a, Mb),
                            syy = cc.correlate(Ma, Y2b), sxy = cc.correlate(Xa, Yb);
  const std::size_t lags = n.size();
  std::vector<double> rho(lags, -2.0);  // -2: lag not scored
  const double min_n = o.min_overlap_s / h;
  for (std::size_t i = 0; i < lags; ++i) {
    if (n[i] < min_n) continue;
    const double vx = sxx[i] - sx[i] * sx[i] / n[i];
    const double vy = syy[i] - sy[i] * sy[i] / n[i];
    if (!(vx > 0.0 && vy > 0.0)) continue;
    rho[i] = (sxy[i] - sx[i] * sy[i] / n[i]) / std::sqrt(vx * vy);
    ++res.lags;
  }
  const auto best_it = std::max_element(rho.begin(), rho.end());
  if (res.lags == 0 || *best_it < o.min_correlation) {
    res.status = OffsetSearchStatus::kNoMatch;
    res.correlation = res.lags == 0 ? 0.0 : *best_it;
    res.message =
        res.lags == 0
            ? fmt("no time offset gives the two logs %.3f s of overlap with rotation data in both",
                  o.min_overlap_s)
            : fmt("no time offset with at least %.3f s of overlap makes the angular rates of the "
                  "poses "
                  "and the IMU agree (best correlation %.3f, needs %.2f): the logs do not overlap "
                  "in "
                  "time at any offset, or come from different recordings",
                  o.min_overlap_s, *best_it, o.min_correlation);
    return res;
  }
  const std::size_t b = static_cast<std::size_t>(best_it - rho.begin());
  const double lag_origin =
      y.start - x.start - static_cast<double>(na - 1) * h;  // offset of index 0
  double frac = 0.0;
  if (b > 0 && b + 1 < lags && rho[b - 1] > -2.0 && rho[b + 1] > -2.0) {
    const double den = rho[b - 1] - 2.0 * rho[b] + rho[b + 1];
    if (den < 0.0) frac = std::clamp(0.5 * (rho[b - 1] - rho[b + 1]) / den, -0.5, 0.5);
  }
  res.offset_s = lag_origin + (static_cast<double>(b) + frac) * h;
  res.correlation = rho[b];
  res.overlap_s = n[b] * h;
  // The peak's lobe: out to where rho falls to half the peak, twice that, at least 0.25 s.
  std::size_t lo = b, hi = b;
  while (lo > 0 && rho[lo - 1] > 0.5 * rho[b]) --lo;
  while (hi + 1 < lags && rho[hi + 1] > 0.5 * rho[b]) ++hi;
  const double half_width =
      std::max({static_cast<double>(b - lo), static_cast<double>(hi - b), 1.0});
  const auto excl = static_cast<std::size_t>(std::ceil(std::max(2.0 * half_width, 0.25 / h)));
  double second = -1.0;
  std::size_t second_i = b;
  for (std::size_t i = 0; i < lags; ++i) {
    if ((i + excl >= b && i <= b + excl) || rho[i] <= second) continue;
    second = rho[i];
    second_i = i;
  }
  res.second_correlation = std::max(second, 0.0);
  res.second_offset_s = lag_origin + static_cast<double>(second_i) * h;
  res.peak_ratio = second > 0.0 ? rho[b] / second : INFINITY;
  // Gyro / pose rate ratio over the overlap of the best lag (exact sums, not the FFT's).
  {
    const long lag = static_cast<long>(b) - static_cast<long>(na - 1);
    double m = 0.0, s1 = 0.0, s2 = 0.0, q1 = 0.0, q2 = 0.0;
    for (std::size_t j = 0; j < na; ++j) {
      const long i = static_cast<long>(j) + lag;
      if (i < 0 || i >= static_cast<long>(nb)) continue;
      const double w = x.mask[j] * y.mask[static_cast<std::size_t>(i)];
      m += w;
      s1 += w * x.value[j];
      q1 += w * x.value[j] * x.value[j];
      s2 += w * y.value[static_cast<std::size_t>(i)];
      q2 += w * y.value[static_cast<std::size_t>(i)] * y.value[static_cast<std::size_t>(i)];
    }
    const double vx = q1 - s1 * s1 / m, vy = q2 - s2 * s2 / m;
    res.rate_ratio = vx > 0.0 ? std::sqrt(std::max(vy, 0.0) / vx) : 0.0;
  }
  if (res.peak_ratio < o.min_peak_ratio) {
    res.status = OffsetSearchStatus::kAmbiguous;
    res.message =
        fmt("the time offset is ambiguous: correlation %.3f at %.4f s and %.3f at %.4f s "
            "(IMU-local minus pose-local time)",
            res.correlation, res.offset_s, res.second_correlation, res.second_offset_s) +
        fmt(", peak ratio %.3f below %.2f: the motion repeats itself; record less periodic motion "
            "or give the time offset",
            res.peak_ratio, o.min_peak_ratio);
  }
  return res;
}

}  // namespace dqpose::fusion::calib
