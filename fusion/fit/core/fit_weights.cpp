// FitCore (fit_core.h): the IMU inflations chosen by blocked cross-validation of the pose
// samples on local linearizations of the banded solver (fit_weight_selection.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "fusion/fit/core/fit_core.h"
#include "fusion/fit/fit_weight_selection.h"

namespace dqpose::fusion::detail::fitcore {

double FitCore::selectWeights() {
  const bool imu = setup_.imu.has_value();
  gyro_free_ = imu && inflate_ && !options_.gyro_inflation;
  accel_free_ = imu && inflate_ && !options_.accel_inflation;
  if (!gyro_free_ && !accel_free_) return 0.0;
  const CvSettings& cv = options_.cross_validation;
  const std::vector<CvWindow> windows = crossValidationWindows(setup_.t_begin, setup_.t_end, cv);
  // Held-out rows per window and fold; their groups.
  cv_group_.assign(pose_rows_.size(), kFixedRows);
  std::vector<std::vector<std::vector<std::size_t>>> held(
      windows.size(), std::vector<std::vector<std::size_t>>(static_cast<std::size_t>(cv.folds)));
  int held_count = 0;
  for (std::size_t j = 0; j < pose_rows_.size(); ++j) {
    const PoseRow& row = pose_rows_[j];
    if (!(row.rot_gate > 0.0) && !(row.has_pos && row.pos_gate > 0.0)) continue;
    for (std::size_t w = 0; w < windows.size(); ++w) {
      if (row.t < windows[w].score_begin_s || row.t > windows[w].score_end_s) continue;
      const int fold = crossValidationFold(row.t, windows[w].begin_s, cv);
      cv_group_[j] = kFirstFold + fold;
      held[w][static_cast<std::size_t>(fold)].push_back(j);
      ++held_count;
      break;
    }
  }
  BandedSolver& solver = ensureBanded();
  const int per_cp = bandBlocksPerControlPoint();
  std::vector<BandedSolverWindow> lin;
  for (const CvWindow& w : windows) {
    const int s0 = setup_.knots.segment(w.begin_s), s1 = setup_.knots.segment(w.end_s);
    lin.push_back(
        solver.linearizeWindow(per_cp * s0, per_cp * (s1 + order()), kFirstFold + cv.folds));
  }
  cv_group_.clear();
  // Held-out sums of squares for group weights c (folds at 1; each fold 0 in its turn).
  std::vector<double> c(static_cast<std::size_t>(kFirstFold + cv.folds), 1.0);
  auto heldOut = [&](double* pos_sse, double* rot_sse) {
    *pos_sse = *rot_sse = 0.0;
    Eigen::Vector3d rr, tr;
    for (std::size_t w = 0; w < windows.size(); ++w) {
      for (int k = 0; k < cv.folds; ++k) {
        c[static_cast<std::size_t>(kFirstFold + k)] = 0.0;
        const bool ok = solver.stepWindow(lin[w], c);
        c[static_cast<std::size_t>(kFirstFold + k)] = 1.0;
        if (!ok) {
          *pos_sse = *rot_sse = std::numeric_limits<double>::infinity();
          solver.restoreWindow(lin[w]);
          return;
        }
        for (std::size_t j : held[w][static_cast<std::size_t>(k)]) {
          const PoseRow& row = pose_rows_[j];
          tr.setZero();
          poseRaw(j, &rr, &tr);
          if (row.rot_gate > 0.0) *rot_sse += rr.squaredNorm();
          if (row.has_pos && row.pos_gate > 0.0) *pos_sse += tr.squaredNorm();
        }
      }
      solver.restoreWindow(lin[w]);
    }
  };
  double change = 0.0;
  auto record = [&](const char* name, double reference, double x, std::vector<CvPoint> curve) {
    WeightSelection ws;
    ws.parameter = name;
    ws.reference = reference;
    ws.chosen = reference * std::pow(10.0, x);
    ws.curve = std::move(curve);
    ws.held_out = held_count;
    selections_.push_back(std::move(ws));
    change = std::max(change, std::fabs(std::pow(10.0, x) - 1.0));
  };
  constexpr double kStep = 0.5;  // decades (then a parabola through the best three)
  // x = log10 of the inflation; the window systems were formed with gyro_f_, accel_f_.
  const double fg0 = gyro_f_, fa0 = accel_f_;
  double xg = std::log10(fg0), xa = std::log10(fa0);
  auto set = [&](double x_g, double x_a) {
    c[kGyroRows] = std::pow(fg0 / std::pow(10.0, x_g), 2);
    c[kAccelRows] = std::pow(fa0 / std::pow(10.0, x_a), 2);
  };
  const double lo_g = gyro_given_ ? 0.0 : -0.5, lo_a = accel_given_ ? 0.0 : -0.5, hi = 3.0;
  // One inflation at a time, the other held at its current value: the accelerometer's by the
  // held-out positions first, then the gyro's by the held-out rotations.
  auto choose = [&](const char* name, bool gyro, double lo, double* x_chosen) {
    std::vector<CvPoint> curve;
    *x_chosen = minimizeOnLogGrid(
        [&](double x) {
          if (gyro) {
            set(x, xa);
          } else {
            set(xg, x);
          }
          double p, r;
          heldOut(&p, &r);
          return gyro ? r : p;
        },
        lo, hi, kStep, &curve);
    record(name, 1.0, *x_chosen, std::move(curve));
  };
  if (accel_free_) choose("accel_inflation", false, lo_a, &xa);
  if (gyro_free_) choose("gyro_inflation", true, lo_g, &xg);
  change = std::max(
      {std::fabs(std::pow(10.0, xa) / fa0 - 1.0), std::fabs(std::pow(10.0, xg) / fg0 - 1.0)});
  accel_f_ = std::pow(10.0, xa);
  gyro_f_ = std::pow(10.0, xg);
  updateImuWeights();
  if (options_.progress || options_.log) {
    char buf[256];
    for (const WeightSelection& ws : selections_) {
      std::snprintf(buf, sizeof buf,
                    "weights: %s %.4g (%zu candidates, %d held-out poses in %zu windows)",
                    ws.parameter.c_str(), ws.chosen, ws.curve.size(), ws.held_out, windows.size());
      report(buf);
    }
  }
  return change;
}

}  // namespace dqpose::fusion::detail::fitcore
