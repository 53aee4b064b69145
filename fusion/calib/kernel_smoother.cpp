#include "fusion/calib/kernel_smoother.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace dqpose::fusion::calib {

KernelSmoother::KernelSmoother(std::vector<double> times, double sigma_s, double max_gap_s)
    : t_(std::move(times)), sigma_(sigma_s) {
  if (t_.size() < 2) throw std::invalid_argument("KernelSmoother: fewer than 2 samples");
  if (!(sigma_s > 0.0)) throw std::invalid_argument("KernelSmoother: sigma must be positive");
  const std::size_t n = t_.size();
  dt_.resize(n);
  gaps_before_.assign(n, 0);
  for (std::size_t k = 1; k < n; ++k) {
    const double step = t_[k] - t_[k - 1];
    if (!(step > 0.0)) throw std::invalid_argument("KernelSmoother: times must increase strictly");
    gaps_before_[k] = gaps_before_[k - 1] + (step > max_gap_s ? 1 : 0);
  }
  dt_[0] = 0.5 * (t_[1] - t_[0]);
  dt_[n - 1] = 0.5 * (t_[n - 1] - t_[n - 2]);
  for (std::size_t k = 1; k + 1 < n; ++k) dt_[k] = 0.5 * (t_[k + 1] - t_[k - 1]);
}

bool KernelSmoother::covers(double tau) const {
  const double h = halfWidth();
  if (!(tau - h >= t_.front() && tau + h <= t_.back())) return false;
  // Samples inside the window: [lo, hi); the steps that touch it are lo-1 -> lo ... hi-1 -> hi.
  const auto lo =
      static_cast<std::size_t>(std::lower_bound(t_.begin(), t_.end(), tau - h) - t_.begin());
  const auto hi =
      static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), tau + h) - t_.begin());
  const std::size_t a = lo == 0 ? 0 : lo - 1;
  const std::size_t b = std::min(hi, t_.size() - 1);
  return gaps_before_[b] - gaps_before_[a] == 0;
}

bool KernelSmoother::weights(double tau, int derivative, KernelWeights* out) const {
  if (derivative < 0 || derivative > 2)
    throw std::invalid_argument("KernelSmoother: derivative must be 0, 1 or 2");
  if (!covers(tau)) return false;
  const double h = halfWidth();
  const auto lo =
      static_cast<std::size_t>(std::lower_bound(t_.begin(), t_.end(), tau - h) - t_.begin());
  const auto hi =
      static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), tau + h) - t_.begin());
  const double inv_s2 = 1.0 / (sigma_ * sigma_);
  const double norm = 1.0 / (sigma_ * std::sqrt(2.0 * std::numbers::pi));
  out->first = lo;
  out->centered = derivative > 0;
  out->w.resize(hi - lo);
  double sum = 0.0;
  double nearest = h + 1.0;
  out->ref = lo;
  for (std::size_t k = lo; k < hi; ++k) {
    const double u = tau - t_[k];
    const double kern = norm * std::exp(-0.5 * u * u * inv_s2) * dt_[k];
    double w = kern;
    if (derivative == 1) w = -u * inv_s2 * kern;
    if (derivative == 2) w = (u * u * inv_s2 - 1.0) * inv_s2 * kern;
    out->w[k - lo] = w;
    sum += w;
    if (std::abs(u) < nearest) {
      nearest = std::abs(u);
      out->ref = k;
    }
  }
  if (derivative == 0) {
    for (double& w : out->w) w /= sum;
  }
  return true;
}

double medianStep(const std::vector<double>& times) {
  if (times.size() < 2) return 0.0;
  std::vector<double> d(times.size() - 1);
  for (std::size_t k = 1; k < times.size(); ++k) d[k - 1] = times[k] - times[k - 1];
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

}  // namespace dqpose::fusion::calib
