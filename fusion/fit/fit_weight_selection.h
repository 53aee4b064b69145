// Choosing the fitter's weights for prediction: blocked cross-validation over pose samples.
//
// What is chosen: with an IMU, the model-error inflations f_a, f_g of the accelerometer and
// gyroscope noise (the IMU is weighted with sigma_white f; sigma_white is the data-driven white
// level or the given --imu-noise density). Without an IMU the smoothness weights stay with
// Fellner-Schall (fit.h): this cross-validation of them was measured worse on white pose noise
// (0.546 vs 0.458 mm, test FitSmoothing.EstimatedLambdaIsNearTheBestFixedOne). Criterion: how well
// the fit predicts pose samples it has not seen. The poses are cut into contiguous chunks of
// chunk_s seconds assigned round-robin to K folds; fold k is held out (its pose rows, of every
// stream at those times, get weight 0), the rest refitted, and the held-out poses' raw errors
// scored: position sum of squares for f_a, rotation for f_g. Blocked folds, not random ones: the
// pose errors of real trackers are correlated in time (README: the MoCap2GT mocap has ~2.4 mrad of
// motion-dependent error), and a fit that leaves out single samples is rewarded for following them;
// chunks also measure what the weights are for, bridging the gaps between good poses.
//
// Cost: the refit of a fold is one Gauss-Newton step from the current solution of a LOCAL
// linearization (BandedSolver::linearizeWindow: the control points of a window, every other
// parameter and the poses outside the window held at the current solution), with one normal
// matrix per row group (each fold, gyro, accelerometer, each smoothness prior), so a candidate
// weight and a held-out fold cost a weighted sum of stored matrices and one envelope
// factorization of the window, not an evaluation of the problem. At most max_windows windows of
// window_s seconds spread over the recording (a 1-hour log is judged on 60 s of it; the test
// FitWeights.WindowsLandWhereTheWholeRecordingDoes shows the choice matches the whole-recording
// one); poses within margin_s of a window's inner edge are not scored (the fixed solution beyond
// the edge has seen them). The search is a grid in log10 of the weight, refined by a parabola
// through the best point and its neighbours.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace dqpose::fusion {

/// A cross-validation window in spline seconds: the control points of [begin, end] are refitted,
/// the poses in [score_begin, score_end] held out and scored.
struct CvWindow {
  double begin_s = 0, end_s = 0, score_begin_s = 0, score_end_s = 0;
};

struct CvSettings {
  double window_s = 20.0;  ///< length of one window
  int max_windows = 3;     ///< at most this many, spread evenly
  double margin_s = 1.0;   ///< unscored band at a window's inner edges
  double chunk_s = 0.5;    ///< held-out chunk length
  int folds = 4;
};

/// Windows over [t_begin, t_end]: the whole span when it is shorter than two windows, else
/// min(max_windows, span / (2 window_s)) windows centred at evenly spaced times; the margin is
/// left unscored at every window edge that is not an end of the span.
std::vector<CvWindow> crossValidationWindows(double t_begin, double t_end,
                                             const CvSettings& settings);

/// Fold of a pose at spline time t in a window starting at window_begin: chunk c =
/// floor((t - window_begin) / chunk_s), fold c mod folds.
int crossValidationFold(double t, double window_begin, const CvSettings& settings);

/// One evaluated candidate of a search.
struct CvPoint {
  double log10_weight = 0;  ///< log10 of the factor relative to the reference (see FitResult)
  double score = 0;         ///< held-out sum of squares
};

/// Minimizes score(x) for x in [lo, hi]: the grid lo, lo + step, ...; around the best point
/// the step is halved twice (two evaluations each), then a parabola through the best point and
/// its neighbours at step / 4 (its vertex taken if it scores better). Every evaluation is
/// appended to curve (when not null), sorted by x. Returns the minimizing x.
double minimizeOnLogGrid(const std::function<double(double)>& score, double lo, double hi,
                         double step, std::vector<CvPoint>* curve);

/// The weight-selection record of one parameter (FitResult, --report).
struct WeightSelection {
  std::string parameter;       ///< "accel_inflation", "gyro_inflation"
  double reference = 0;        ///< the weight that log10_weight 0 means
  double chosen = 0;           ///< the chosen weight (reference * 10^x)
  std::vector<CvPoint> curve;  ///< every candidate evaluated
  int held_out = 0;            ///< scored pose samples per candidate (over all folds)
};

}  // namespace dqpose::fusion
