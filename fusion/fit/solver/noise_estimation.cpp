// Robust scale and the banded surrogate of the normal equations (noise_estimation.h).
#include "fusion/fit/solver/noise_estimation.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace fusion {

double robustScale(std::vector<double> values) {
  if (values.empty()) return 0.0;
  for (double& v : values) v = std::fabs(v);
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) {
    const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    median = 0.5 * (median + lower);
  }
  return 1.482602218505602 * median;
}

double lagOneAutocorrelation(const std::vector<Eigen::Vector3d>& r, const std::vector<char>& pair_ok) {
  double num = 0.0, den = 0.0;
  std::size_t pairs = 0;
  for (std::size_t k = 0; k + 1 < r.size() && k < pair_ok.size(); ++k) {
    if (!pair_ok[k]) continue;
    num += r[k].dot(r[k + 1]);
    den += 0.5 * (r[k].squaredNorm() + r[k + 1].squaredNorm());
    ++pairs;
  }
  if (pairs < 10 || !(den > 0.0)) return 0.0;
  return num / den;
}

namespace {
constexpr double kInitialLog10Inflation = 1.0;
}  // namespace

WhitenessInflation::WhitenessInflation() : log10_f_(kInitialLog10Inflation) {}

void WhitenessInflation::disable() {
  enabled_ = false;
  log10_f_ = 0.0;
}

double WhitenessInflation::factor() const { return std::pow(10.0, log10_f_); }

double WhitenessInflation::update(double rho) {
  constexpr double kFirstSlope = 0.5;   // d rho / d log10 f assumed for the first step
  constexpr double kMinSlope = 0.1;     // floor on the secant slope
  constexpr double kMaxStep = 1.0;      // decades per round
  constexpr double kMaxLog10 = 2.5;     // f <= 316 (see the header)
  if (!enabled_ || !std::isfinite(rho)) return 0.0;
  double slope = kFirstSlope;
  if (has_previous_ && std::fabs(log10_f_ - prev_log10_f_) > 1e-6) {
    // rho decreases in log f; a secant slope below the floor (flat, or of the wrong sign because
    // rho also moves with the other estimates between rounds) is not trusted: default slope.
    const double s = (prev_rho_ - rho) / (log10_f_ - prev_log10_f_);
    if (s >= kMinSlope) slope = s;
  }
  // The bracket: the latest factor with rho > 0 (f too small) and with rho < 0 (too large).
  if (rho > 0.0) {
    below_ = {log10_f_, rho, true};
  } else {
    above_ = {log10_f_, rho, true};
  }
  if (below_.valid && above_.valid && !(below_.log10_f < above_.log10_f)) {
    // Not monotone (the other estimates moved): keep only the newest end.
    (rho > 0.0 ? above_ : below_).valid = false;
  }
  double next;
  if (below_.valid && above_.valid) {  // regula falsi inside the bracket
    next = below_.log10_f + below_.rho / (below_.rho - above_.rho) * (above_.log10_f - below_.log10_f);
  } else {
    next = log10_f_ + std::clamp(rho / slope, -kMaxStep, kMaxStep);
  }
  next = std::clamp(next, 0.0, kMaxLog10);
  prev_log10_f_ = log10_f_;
  prev_rho_ = rho;
  has_previous_ = true;
  last_rho_ = rho;
  const double change = std::fabs(std::pow(10.0, next - log10_f_) - 1.0);
  log10_f_ = next;
  return change;
}

BandedSpd::BandedSpd(int n, int bandwidth)
    : n_(n), b_(bandwidth), a_(static_cast<std::size_t>(n) * (bandwidth + 1), 0.0) {
  assert(n > 0 && bandwidth >= 0);
}

void BandedSpd::add(int i, int j, double v) {
  if (i < j) std::swap(i, j);
  assert(i - j <= b_ && j >= 0 && i < n_);
  lower(i, j) += v;
}

void BandedSpd::addOuter(int first, const double* a, int len, double w) {
  assert(len <= b_ + 1 && first >= 0 && first + len <= n_);
  for (int r = 0; r < len; ++r)
    for (int c = 0; c <= r; ++c) lower(first + r, first + c) += w * a[r] * a[c];
}

void BandedSpd::addBlock(int first, const double* G, int len, double s) {
  assert(len <= b_ + 1 && first >= 0 && first + len <= n_);
  for (int r = 0; r < len; ++r)
    for (int c = 0; c <= r; ++c) lower(first + r, first + c) += s * G[c * len + r];
}

void BandedSpd::factorAndInvert(double ridge) {
  double max_diag = 0.0;
  for (int i = 0; i < n_; ++i) max_diag = std::max(max_diag, lowerValue(i, i));
  const double floor = std::max(ridge * max_diag, 1e-300);
  // LDL^T in place: lower(j, j) <- D_j, lower(i, j) <- L_ij.
  for (int j = 0; j < n_; ++j) {
    const int k0 = std::max(0, j - b_);
    double d = lowerValue(j, j);
    for (int k = k0; k < j; ++k) d -= lowerValue(j, k) * lowerValue(j, k) * lowerValue(k, k);
    if (!(d > floor)) d = floor;
    lower(j, j) = d;
    const int i1 = std::min(n_ - 1, j + b_);
    for (int i = j + 1; i <= i1; ++i) {
      double v = lowerValue(i, j);
      for (int k = std::max(k0, i - b_); k < j; ++k) v -= lowerValue(i, k) * lowerValue(j, k) * lowerValue(k, k);
      lower(i, j) = v / d;
    }
  }
  // Band of Z = A^-1, backwards: Z_ji = delta_ji / D_i - sum_{k > i} Z_jk L_ki for j >= i.
  z_.assign(a_.size(), 0.0);
  auto zref = [&](int i, int j) -> double& {
    if (i < j) std::swap(i, j);
    return z_[static_cast<std::size_t>(i) * (b_ + 1) + (i - j)];
  };
  for (int i = n_ - 1; i >= 0; --i) {
    const int k1 = std::min(n_ - 1, i + b_);
    for (int j = k1; j > i; --j) {
      double v = 0.0;
      for (int k = i + 1; k <= k1; ++k) v -= zref(j, k) * lowerValue(k, i);
      zref(j, i) = v;
    }
    double v = 1.0 / lowerValue(i, i);
    for (int k = i + 1; k <= k1; ++k) v -= zref(k, i) * lowerValue(k, i);
    zref(i, i) = v;
  }
}

double BandedSpd::inverse(int i, int j) const {
  if (i < j) std::swap(i, j);
  assert(i - j <= b_);
  return z_[static_cast<std::size_t>(i) * (b_ + 1) + (i - j)];
}

double BandedSpd::inverseQuadratic(int first, const double* a, int len) const {
  double s = 0.0;
  for (int r = 0; r < len; ++r) {
    s += a[r] * a[r] * inverse(first + r, first + r);
    for (int c = 0; c < r; ++c) s += 2.0 * a[r] * a[c] * inverse(first + r, first + c);
  }
  return s;
}

double BandedSpd::inverseTrace(int first, const double* G, int len) const {
  double s = 0.0;
  for (int c = 0; c < len; ++c)
    for (int r = 0; r < len; ++r) s += G[c * len + r] * inverse(first + r, first + c);
  return s;
}

}  // namespace fusion
