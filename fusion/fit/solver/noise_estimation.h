// Noise and smoothness estimation for the continuous-time fitter.
//
// Robust scale: sigma = 1.4826 * median |r_k| over the residual components of a stream (the
// MAD of a zero-centred Gaussian; breakdown point 50 %, so outliers do not inflate it).
//
// Degrees-of-freedom correction: fitted residuals are smaller than the noise; for a linear(ised)
// weighted least-squares fit E|r_k|^2 = sigma^2 (1 - h_k) with h_k the leverage (diagonal of the
// hat matrix W^1/2 J N^-1 J^T W^1/2, N = J^T W J + prior). Without it, a fit with more knots
// than poses would shrink its own noise estimate round after round until it interpolates the
// noise. So sigma = robustScale / sqrt(1 - mean h). The leverages come from a SCALAR BANDED
// SURROGATE of the normal equations, one per channel (translation, rotation): control point
// i has one scalar unknown, a measurement row contributes w a a^T with a = its K basis weights
// (pose: B_i(t); gyro: B_i'(t); accel: B_i''(t); smoothness: B_i'' at quadrature nodes or the
// exact Gram matrix), the same for each axis. This is exact for the translation channel without
// IMU (the problem is linear and axis-separable) and a first-order approximation otherwise
// (rotation Jacobians ~ B_i I for small control-point increments; biases, gravity and the
// rotation/translation coupling of the accelerometer are a handful of global unknowns and are
// ignored). Cost O(n K^2): LDL^T of the band and the band of N^-1 (Takahashi, Fagan & Chin
// 1973 recurrence), then h = w a^T (N^-1)_band a per row.
//
// Smoothness: with the prior lambda * integral |a|^2 dt = lambda c^T S c, S of rank r, the
// Fellner-Schall update (Wood & Fasiolo, Biometrics 2017), a REML-type fixed point, is
//   lambda_new = (r - lambda tr(N^-1 S)) / (c^T S c),
// evaluated with the same surrogate (tr(N^-1 S) over the band).
//
// IMU model-error inflation (residual whiteness). The sensor's WHITE noise is estimated from the
// IMU data alone, 1.4826 MAD of the second differences / sqrt(6) per axis (fit_init.cpp,
// initialImuNoise). That level is not what the fit should weight the IMU with: with ~5 IMU
// samples per knot the spline absorbs any slowly
// varying disagreement between the IMU model and the poses (unmodelled scale / misalignment,
// vibration, and the pose system's own time-correlated errors), which then shows up in the POSE
// residuals as a slowly varying (autocorrelated) error instead. On the real MoCap2GT recording
// the white-noise estimates (gyro 4.8e-5 rad/s/sqrt(Hz), accel 5.7e-4 m/s^2/sqrt(Hz)) are 17x
// and 36x below the authors' tuned densities; weighted with them, the fit pushes 2.8 mm of
// systematic error into 1 mm-noise poses (lag-one autocorrelation 0.87). The weight actually
// given to the IMU is therefore sigma_white * f with an inflation f >= 1 chosen so that the
// pose residuals are white: rho(f) = 0 for the lag-one autocorrelation
//   rho = sum_k r_k . r_(k+1) / sum_k |r_k|^2     (consecutive inliers of a stream, no gap
//   between),
// translation residuals -> accelerometer, rotation residuals -> gyroscope. Over-trusting the
// IMU makes rho > 0 (systematic error), under-trusting makes rho < 0 (the fit follows the pose
// noise and smooths it), so rho decreases monotonically in log f and the root is found between
// solver rounds by a secant step in log10 f, starting from f = 10 (the usual "inflate the
// datasheet noise ten times" of Kalibr users). First step rho / 0.5 decades; steps clamped to 1
// decade; a secant slope below 0.1 / decade (flat or wrong-signed: rho also moves with the other
// estimates between rounds) is replaced by the first-step slope, so f never jumps; once factors
// with rho > 0 and rho < 0 are both known, the step is regula falsi inside that bracket (the newest
// factor on each side; a non-monotone pair keeps only the newest): without it, one flat secant
// between rounds sent f a decade past the root. f in [1, 316]: the real recording wants up to
// ~100x of the former residual-based white level there (the 300 Hz mocap has time-correlated
// error), which is 2-4x higher than the data-driven one; much beyond, the IMU carries too
// little to bridge pose dropouts (the gap rotation error doubled between 30x and 180x on the
// gyro with the former level).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "dq/linalg/banded_ldlt.h"

namespace dqpose::fusion {

/// 1.4826 * median(|v|); 0 for an empty input. Reorders nothing the caller keeps (by value).
double robustScale(std::vector<double> values);

/// Lag-one autocorrelation sum_k r_k . r_(k+1) / sum_k |r_k|^2 over the pairs k with
/// pair_ok[k] (k, k+1 both inliers, consecutive samples of one stream); 0 with fewer than 10 pairs.
/// pair_ok.size() must be r.size() (the last entry is ignored).
double lagOneAutocorrelation(const std::vector<Eigen::Vector3d>& r,
                             const std::vector<char>& pair_ok);

/// The whiteness-driven IMU noise inflation f of one sensor (see the header comment).
class WhitenessInflation {
 public:
  WhitenessInflation();
  /// f = 1 for good (the noise was given, or inflation is switched off); update() is then a no-op.
  void disable();
  bool enabled() const { return enabled_; }
  double factor() const;
  double log10Factor() const { return log10_f_; }
  /// The lag-one autocorrelation last measured (at the current factor).
  double lastRho() const { return last_rho_; }
  /// Moves f towards rho = 0 given rho measured with the current f; returns |f_new / f - 1|.
  double update(double rho);

 private:
  double log10_f_;
  double last_rho_ = 0.0;
  bool enabled_ = true;
  bool has_previous_ = false;
  double prev_log10_f_ = 0.0, prev_rho_ = 0.0;
  struct End {
    double log10_f = 0.0, rho = 0.0;
    bool valid = false;
  };
  End below_, above_;  // newest factors with rho > 0 and rho <= 0
};

/// Symmetric positive (semi)definite n x n matrix with bandwidth b (A_ij = 0 for |i - j| > b):
/// accumulate, factor A = L D L^T, then read entries of A^-1 inside the band. The surrogate's
/// interface over dq::BandedLdlt (dq/linalg/banded_ldlt.h: the factorization and the selected
/// inverse).
class BandedSpd {
 public:
  BandedSpd(int n, int bandwidth);

  int size() const { return ldlt_.size(); }
  int bandwidth() const { return ldlt_.profile().bandwidth(); }

  /// A(i, j) += v and A(j, i) += v for i != j (|i - j| <= b).
  void add(int i, int j, double v) { ldlt_.matrix().add(i, j, v); }
  /// A[first .. first+len) += w a a^T (len <= b + 1).
  void addOuter(int first, const double* a, int len, double w) {
    ldlt_.matrix().addOuter(first, a, len, w);
  }
  /// A[first .. first+len) += s G (G len x len, column-major, symmetric).
  void addBlock(int first, const double* G, int len, double s) {
    ldlt_.matrix().addBlock(first, G, len, s);
  }

  /// LDL^T; pivots below `ridge * max diagonal` are raised to it (rank-deficient surrogates,
  /// e.g. a control point no measurement touches). Then the band of A^-1.
  void factorAndInvert(double ridge = 1e-10);

  /// (A^-1)(i, j) for |i - j| <= b (after factorAndInvert).
  double inverse(int i, int j) const { return i >= j ? z_(i, j) : z_(j, i); }
  /// a^T (A^-1)[first .. first+len) a.
  double inverseQuadratic(int first, const double* a, int len) const;
  /// sum_ij G_ij (A^-1)_(first+i, first+j)  (G column-major, len x len).
  double inverseTrace(int first, const double* G, int len) const;

 private:
  dq::BandedLdlt<double> ldlt_;        // A, then L (unit, strictly lower) with D on the diagonal
  dq::SymmetricBandMatrix<double> z_;  // the band of A^-1
};

}  // namespace dqpose::fusion
