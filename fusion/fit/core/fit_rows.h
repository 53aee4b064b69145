// The measurement rows of a fit and the constants of its estimation rules: what the fit driver
// (FitCore, fit_core.h) and the trajectory models (fit/model/fit_split_fitter.h,
// fit/model/fit_dq_fitter.h) share (internal). Nothing here depends on the spline order K: a
// row's basis weights (K per row) are held by FitCore in flat arrays.
#pragma once

#include <chrono>
#include <cmath>

#include "fusion/fit/fit.h"
#include "fusion/fit/model/bias_model.h"

namespace dqpose::fusion::detail::fitcore {

constexpr double kCauchyScale =
    4.0;  // whitened residual norm where the Cauchy loss halves the weight
constexpr double kHuberScale = 3.0;
constexpr double kGateNorm = 10.0;  // whitened residual norm beyond which a pose block is gated out
// The problem is close to linear least squares with very smooth (low-eigenvalue) modes; a small
// initial trust region (Ceres' 1e4) damps them so much that every round crawled through 15-60
// iterations. Start near Gauss-Newton; LM still shrinks on a bad step.
constexpr double kInitialTrustRegionRadius = 1e12;
constexpr int kRoundsWithImu = 4, kRoundsWithoutImu = 16;  // FitOptions::rounds = 0
constexpr double kInitialInflation =
    10.0;  // IMU model-error inflation of the first round (estimated white level)

/// Row groups of the cross-validation's window linearization (BandedSolver::linearizeWindow,
/// fit_weight_selection.h): what a residual row is, so its weight can be changed or zeroed.
enum CvGroup {
  kFixedRows = 0,
  kGyroRows = 1,
  kAccelRows = 2,
  kRotationPriorRows = 3,
  kPositionPriorRows = 4,
  kFirstFold = 5
};
constexpr double kMaxLeverage = 0.9;  // above it, a stream's noise is not re-estimated

/// Noise of one pose stream (discrete std per axis) and its inverse, read by the costs.
struct StreamNoise {
  double sigma_rot = 1e-3, sigma_trans = 1e-3;
  double inv_rot = 1e3, inv_trans = 1e3;
  bool rot_given = false, trans_given = false;
  void set(double rot, double trans) {
    sigma_rot = rot;
    sigma_trans = trans;
    inv_rot = 1.0 / rot;
    inv_trans = 1.0 / trans;
  }
};

/// The IRLS weight of a squared whitened norm s under the fitter's robust loss.
inline double robustWeight(RobustLoss loss, double s) {
  switch (loss) {
    case RobustLoss::kCauchy:
      return 1.0 / (1.0 + s / (kCauchyScale * kCauchyScale));
    case RobustLoss::kHuber:
      return s <= kHuberScale * kHuberScale ? 1.0 : kHuberScale / std::sqrt(s);
    case RobustLoss::kNone:
      break;
  }
  return 1.0;
}

inline double seconds(std::chrono::steady_clock::time_point a,
                      std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// One pose measurement: where it acts on the spline, and its gates (the factor on its whitened
/// residual: 1 at the start, then the square root of its IRLS weight; 0 rejected). Its basis
/// weights B_i(t) (the surrogate weights) are FitCore::poseBasis.
struct PoseRow {
  int stream = 0;
  int index = 0;  // into the stream's samples
  int segment = 0;
  double t = 0;
  bool has_pos = false;
  double rot_gate = 1.0, pos_gate = 1.0;
};

/// One IMU sample: its segment and bias-knot weights (the surrogate weights B_i'(t), B_i''(t)
/// are FitCore::imuBasisD1 / imuBasisD2).
struct ImuRow {
  int segment = 0;
  BiasKnots::Weights bias;
  double gyro_gate = 1.0, accel_gate = 1.0;  // 1 in, 0 gated out (imu_gate.h)
};

/// Smoothness quantities of the Fellner-Schall update (noise_estimation.h).
struct SmoothnessTerms {
  double trace_p = 0, trace_r = 0;        // tr(N^-1 S) over the band
  double integral_p = 0, integral_r = 0;  // c^T S c = int |p''|^2, int |alpha|^2
};

}  // namespace dqpose::fusion::detail::fitcore
