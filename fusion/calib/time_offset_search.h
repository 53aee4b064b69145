// Coarse time offset between a pose stream and an IMU, from nothing: the lag that best
// correlates the magnitudes of their angular rates (a magnitude needs no extrinsic rotation).
//
// Both rate signals (rate_samples.h) are smoothed by the same Gaussian kernel (kernel_smoother.h,
// sigma = options.sigma_s) and sampled every options.step_s on a grid of their OWN clock,
// starting where each log starts ("align the starts first": the two clocks may be any distance
// apart, e.g. 1.03e6 s in the MoCap2GT recording, or an epoch against a device clock). With
// x_j = |w_pose(a_p + j h)| and y_i = |w_imu(a_i + i h)| (m = 1 where the kernel window is
// inside the data and free of dropouts), the lag L pairs x_j with y_{j+L}, i.e. the offset
//   t_imu - t_pose = (a_i - a_p) + L h    (IMU-local minus pose-local seconds)
// and every lag whose overlap (sum_j m_j m_{j+L} h) is at least min_overlap_s is scored by the
// Pearson correlation over the overlap (masked normalized cross-correlation, Padfield 2010):
// six cross-correlation sums per lag, all lags at once by FFT (Eigen's kissfft), O(n log n).
// The best lag is refined to a fraction of a step by the parabola through it and its two
// neighbours. Confidence: the peak ratio rho_peak / rho_second, rho_second the best lag outside
// the peak's lobe (2 x its half width at half maximum, at least 0.25 s, on each side).
// Failures (each a status with a clear message, never a guess):
//   kNoRotation   either rate magnitude varies by less than min_rate_std (degenerate motion);
//   kTooShort     a log is shorter than min_overlap_s (no lag has the overlap);
//   kNoMatch      no lag reaches min_correlation (the logs do not overlap in time at any offset,
//                 or belong to different recordings);
//   kAmbiguous    the peak ratio is below min_peak_ratio (repetitive motion).
// Also reported: the gyro / pose rate ratio over the overlap at the peak (std of |w_imu| over
// std of |w_pose|): ~1 for rad/s, ~57.3 for a gyro in deg/s.
#pragma once

#include <string>

#include "fusion/calib/rate_samples.h"

namespace dqpose::fusion::calib {

struct OffsetSearchOptions {
  double sigma_s = 0.01;  ///< smoothing kernel sigma [s]
  double step_s = 0.005;  ///< grid step [s] (raised for very long logs: at most max_grid points)
  std::size_t max_grid = 400000;
  double min_overlap_s = 5.0;  ///< shortest overlap a lag may have
  double min_rate_std = 0.05;  ///< [rad/s] of the rate magnitude, each sensor (IMU in its own unit)
  double min_correlation =
      0.8;  ///< true matches: 0.997 real, 0.999 simulated; other recordings ~0.6
  double min_peak_ratio = 1.15;
  double gap_factor = 4.0;  ///< a step > gap_factor x the median step is a dropout
};

enum class OffsetSearchStatus { kOk, kNoRotation, kTooShort, kNoMatch, kAmbiguous };

struct OffsetSearchResult {
  OffsetSearchStatus status = OffsetSearchStatus::kOk;
  std::string message;           ///< why it failed (empty when kOk)
  double offset_s = 0.0;         ///< IMU-local minus pose-local seconds at the refined peak
  double correlation = 0.0;      ///< Pearson correlation at the best lag
  double second_offset_s = 0.0;  ///< the best lag outside the peak's lobe
  double second_correlation = 0.0;
  double peak_ratio = 0.0;
  double overlap_s = 0.0;      ///< of the best lag
  double rate_ratio = 0.0;     ///< std |w_imu| / std |w_pose| over that overlap
  double pose_rate_std = 0.0;  ///< std of |w_pose| over the pose log [rad/s]
  double imu_rate_std = 0.0;   ///< std of |w_imu| over the IMU log (its unit)
  double step_s = 0.0;         ///< grid step used
  std::size_t lags = 0;        ///< lags scored
};

/// The coarse offset search (see the header comment). pose: marker rates [rad/s]; imu: gyro.
OffsetSearchResult searchTimeOffset(const RateSamples& pose, const RateSamples& imu,
                                    const OffsetSearchOptions& options = {});

}  // namespace dqpose::fusion::calib
