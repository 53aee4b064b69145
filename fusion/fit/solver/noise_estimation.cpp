// Robust scale and the banded surrogate of the normal equations (noise_estimation.h).
#include "fusion/fit/solver/noise_estimation.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace dqpose::fusion {

double robustScale(std::vector<double> values) {
  if (values.empty()) return 0.0;
  for (double& v : values) v = std::fabs(v);
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) {
    const double lower =
        *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    median = 0.5 * (median + lower);
  }
  return 1.482602218505602 * median;
}

double lagOneAutocorrelation(const std::vector<Eigen::Vector3d>& r,
                             const std::vector<char>& pair_ok) {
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
  constexpr double kFirstSlope = 0.5;  // d rho / d log10 f assumed for the first step
  constexpr double kMinSlope = 0.1;    // floor on the secant slope
  constexpr double kMaxStep = 1.0;     // decades per round
  constexpr double kMaxLog10 = 2.5;    // f <= 316 (see the header)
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
    next =
        below_.log10_f + below_.rho / (below_.rho - above_.rho) * (above_.log10_f - below_.log10_f);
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

BandedSpd::BandedSpd(int n, int bandwidth) : ldlt_(dq::BandProfile::band(n, bandwidth)) {
  assert(n > 0 && bandwidth >= 0);
}

void BandedSpd::factorAndInvert(double ridge) {
  ldlt_.factorRegularized(ridge);
  z_ = ldlt_.selectedInverse();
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

}  // namespace dqpose::fusion
