// Gaussian kernel smoothing of an irregularly sampled signal and of its first two derivatives:
//
//   S_d f (tau) = integral K^(d)(tau - t) f(t) dt = integral K(tau - t) f^(d)(t) dt,
//   K(u) = exp(-u^2 / (2 s^2)) / (s sqrt(2 pi)),  K'(u) = -u / s^2 K(u),  K''(u) = (u^2 / s^4 - 1 /
//   s^2) K(u).
//
// The identity on the right (integration by parts) is why the calibration initializer uses it:
// the smoothed second derivative of a position log (S_2 p) and the smoothed accelerometer
// (S_0 a) are the same smoothing of the same acceleration, so they can be compared for any
// kernel width with no error from the smoother itself (an interpolating spline would pass
// through every noisy pose and amplify its noise twice; a smoothing spline fitted to the poses
// alone would bias the acceleration where it cannot follow the motion).
//
// Discrete form, samples t_k (strictly increasing) with trapezoid weights
// dt_k = (t_{k+1} - t_{k-1}) / 2 (half steps at the ends), the kernel truncated at |u| <= 8 s
// (K(8 s) / K(0) = 1.3e-14: the cut is below rounding; at 6 s the jump of K'' at the cut left
// relative errors of ~1e-6 in S_2 of a quadratic, measured by the tests):
//   d = 0:  S_0 f (tau) = sum_k w_k f_k / sum_k w_k,        w_k = K(tau - t_k) dt_k   (exact for
//   constants) d >= 1: S_d f (tau) = sum_k w_k (f_k - f_ref),          w_k = K^(d)(tau - t_k) dt_k
// with f_ref = the sample nearest tau: the truncated derivative kernels do not sum to exactly 0,
// and subtracting a constant removes that weight's effect on a signal with a large mean (a
// position 2 m from the origin). On a uniform grid with several samples per s the trapezoid sums
// are accurate to rounding (spectral convergence of the trapezoid rule for Gaussians).
//
// A window is usable (covers(tau)) when [tau - 8 s, tau + 8 s] lies inside the samples' span and
// no step between consecutive samples touching it exceeds max_gap (a dropout).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace dqpose::fusion::calib {

/// Half width of the truncated kernel in units of its sigma.
inline constexpr double kKernelHalfWidthSigmas = 8.0;

/// Weights of one kernel estimate: value = sum_i w[i] (f[first + i] - f[ref]) (derivatives) or
/// sum_i w[i] f[first + i] (d = 0, already normalized).
struct KernelWeights {
  std::size_t first = 0;
  std::size_t ref = 0;
  bool centered = false;
  std::vector<double> w;
};

class KernelSmoother {
 public:
  KernelSmoother() = default;
  /// times: strictly increasing [s]; sigma_s > 0; max_gap_s: largest step accepted inside a window.
  /// Throws std::invalid_argument on fewer than 2 samples, a non-increasing time or sigma <= 0.
  KernelSmoother(std::vector<double> times, double sigma_s, double max_gap_s);

  double sigma() const { return sigma_; }
  double halfWidth() const { return kKernelHalfWidthSigmas * sigma_; }
  const std::vector<double>& times() const { return t_; }
  /// First and last tau whose window lies inside the samples' span.
  double firstCovered() const { return t_.front() + halfWidth(); }
  double lastCovered() const { return t_.back() - halfWidth(); }

  /// The window at tau lies inside the span and contains no gap.
  bool covers(double tau) const;

  /// Weights of S_derivative at tau (derivative 0, 1 or 2); false (and *out untouched) when
  /// !covers(tau).
  bool weights(double tau, int derivative, KernelWeights* out) const;

 private:
  std::vector<double> t_;
  std::vector<double> dt_;
  std::vector<int> gaps_before_;  ///< gaps_before_[k]: steps j < k with t_{j+1} - t_j > max_gap
  double sigma_ = 0.0;
};

/// sum over the window (see KernelWeights) of a sequence of Eigen fixed-size values.
template <typename Value>
Value applyKernel(const KernelWeights& kw, const std::vector<Value>& values) {
  Value acc = Value::Zero();
  if (kw.centered) {
    const Value& ref = values[kw.ref];
    for (std::size_t i = 0; i < kw.w.size(); ++i) acc += kw.w[i] * (values[kw.first + i] - ref);
  } else {
    for (std::size_t i = 0; i < kw.w.size(); ++i) acc += kw.w[i] * values[kw.first + i];
  }
  return acc;
}

/// Median step between consecutive times (0 for fewer than 2).
double medianStep(const std::vector<double>& times);

}  // namespace dqpose::fusion::calib
