// Gating of the IMU rows: the robust loss of the gyro and accelerometer residuals (issue 12,
// defect 3). Every IMU sample's gyro rows and accelerometer rows carry a gate, 1 (kept, with
// its full least-squares weight) or 0 (gated out); FitCore (fusion/fit/core/fit_core.h) sets them,
// the costs multiply their whitened rows by them.
//
// A hard gate, not a smooth loss: inside it the IMU rows keep weight 1, so a fit of clean data
// is exactly the least-squares fit without gating (a Cauchy weight would move every sample a
// little, and the inflation chosen by cross-validation already absorbs the IMU's model error).
// The gates are for gross glitches (a gyro sample of 300 rad/s, an accelerometer sample of
// 500 m/s^2: thousands of sigma out), not for the heavy but real tails of a hand-held IMU.
//
// First round (before any fit), from the data alone (firstRoundImuGates), a Hampel filter: per
// axis m_j = the median of the 2 kImuFirstHalfWindow + 1 samples around j (a burst of up to
// kImuFirstHalfWindow samples cannot move it); sample j is out when
//   |v_j - m_j| > kImuFirstGate * max(local scale_j, white sigma, resolution)
// with local scale_j = 1.4826 median |v_k - m_j| over the window and the three axes (the spread
// of the signal around j: large in fast motion, so a real peak is no outlier), the sensor's
// white sigma (initialImuNoise, or the noise given) and its resolution (the smallest non-zero
// step between consecutive values, sensorResolution). The floors matter: the real MoCap2GT gyro
// reads in steps and repeats values when slow, the spread there is 0, and the former gate
// without them rejected 25,385 of 32,925 clean samples.
//
// Later rounds, from the fit (residualImuGates): with n_j the norm of sample j's residual
// whitened by the weight used (white sigma x inflation), s = max(1, median n / 1.538) (1.538:
// the median norm of a standard Gaussian 3-vector; s > 1 when the weight trusts the IMU more
// than its residuals say), sample j is out when n_j > kImuGateNorm * s.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace dqpose::fusion::detail {

/// Later rounds: gate in robust whitened scales. The real MoCap2GT IMU reaches ~60 robust scales
/// after the first round of the full recording (fast hand-held motion the 8 ms knots cannot
/// follow); a glitch of 50 rad/s or 500 m/s^2 is thousands out.
constexpr double kImuGateNorm = 200.0;
/// First round: half window of the running median (31 samples: bursts of up to 15 are caught)
/// and the gate in local scales.
constexpr int kImuFirstHalfWindow = 15;
constexpr double kImuFirstGate = 50.0;

/// The gates of one IMU sensor (gyro or accelerometer) for the next round.
struct SensorGates {
  std::vector<double> gate;  ///< per sample: 1 keep, 0 out
  std::size_t out = 0;       ///< how many are 0
  /// Diagnostics: the largest statistic and its limit (residualImuGates: the whitened norm and
  /// kImuGateNorm * s; first round: deviation / scale among the samples beyond the floor, and
  /// kImuFirstGate).
  double largest = 0, limit = 0;
};

/// The smallest non-zero |v_(j+1) - v_j| over the axes (the quantization step of a sensor that
/// reports in steps); 0 for fewer than two distinct values.
double sensorResolution(const std::vector<Eigen::Vector3d>& v);

/// First-round gates of one IMU sensor, see the header comment; white_sigma is the sensor's
/// white (discrete) noise level in the units of v. A non-finite sample is out.
SensorGates firstRoundImuGates(const std::vector<Eigen::Vector3d>& v, double white_sigma);

/// Gates from the whitened residual norms of one sensor, see the header comment. A non-finite
/// norm is out.
SensorGates residualImuGates(const std::vector<double>& whitened_norms);

}  // namespace dqpose::fusion::detail
