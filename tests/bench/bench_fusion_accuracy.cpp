// Accuracy protocol of `dqpose fuse` on the real MoCap2GT recording (issue 4, item 2 and 3).
// Deterministic (fixed seeds); rerun with `build/bin/bench_fusion_accuracy` (dev.sh bench runs
// it too; Google Benchmark flags are ignored). Prints the table in Markdown.
//
// Reference: the 300 Hz mocap W_T_M (tests/data/mocap2gt/real/mocap_data.txt).
// Input: every 10th sample (30 Hz), plus N(0, 1 mm) per axis on the position and a rotation
// exp(n), n ~ N(0, 0.3 deg) per axis; 1 % of the input rows (seed 4) get an outlier of 5 cm in
// a random direction AND 5 deg about a random axis; dropouts: no input in (20, 20.5), (35, 36)
// and (50, 52) s (mocap clock).
// Held-out evaluation set: every reference row that is NOT an input keyframe (index % 10 != 0),
// inside the IMU's span (mocap clock [5.68, 70.78] s) so every method is judged on the same rows;
// "gaps" = the held-out rows inside the three dropouts. Errors: fusion::evaluate (the code of
// `dqpose eval`, no alignment, 1 ms association): APE translation RMSE [mm], rotation RMSE [deg].
// Roughness: RMS angular jerk of the curve sampled at every reference time in the span
// (body rate by finite differences of the rotations, then its second difference), divided by the
// same quantity of the reference.
// Methods: linear + SLERP (`dqpose interp --method slerp`), the interpolating cumulative B-spline
// of order 4 (`--method bspline`), SQUAD, our fit without IMU, our fit with the real IMU and the
// authors' calibration (mocap2gt_calib.yaml: p_MI, q_MI, toff_MI) with the IMU noise estimated
// (the default: white noise x the whiteness inflation, noise_estimation.h) -- the row the targets
// are judged on -- and, for comparison, with the authors' IMU noise densities given
// (estimator_config.yaml: acc 2.0688e-2, acc walk 1.0356e-3, gyro 8.3882e-4, gyro walk 1.1771e-5).
// Reference floor: the fit on the full clean 300 Hz mocap + IMU evaluated on the same held-out
// rows (it has seen them: what remains is the reference's disagreement with an IMU-consistent
// trajectory, i.e. mocap errors that no fusion can reproduce from the degraded input).
// Peer comparison: MoCap2GT's fused W_T_I (mocap2gt_traj.txt, 100 Hz, IMU clock) against ours
// converted to W_T_I = W_T_M M_T_I in the IMU clock (t_imu = t_mocap + toff_MI); ours fitted on
// (a) the full clean 300 Hz mocap + IMU (the authors' inputs) and (b) the degraded 30 Hz input.
//
// Weights (W1, W2; issue 9 item 3): grids of fixed accelerometer / gyro inflations against the
// automatic choice (cross-validation, fusion/fit/fit_weight_selection.h) and its own held-out
// curve, on this protocol and on a synthetic MAV-like recording with a vibrating accelerometer;
// given data-sheet densities against the default.
//
// Options: --knot-dt S, --order K, --rounds N, --quiet, --weights 0|1, --main 0|1 (0: only the
// weight sweeps), --write-inputs DIR (only writes the degraded input, the held-out sets as TUM
// and the calibration flags, to reproduce a row with the dqpose CLI).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/eval/eval.h"
#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "fusion/interp/interp.h"
#include "fusion/io/pose_log.h"
#include "fusion/mocap2gt_calibration.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

const std::string kData = test::mocap2gt::dataDir();
using test::mocap2gt::kPMI;
using test::mocap2gt::kQMI;
using test::mocap2gt::kToffNs;

struct Gap {
  double begin_s, end_s;
};
const Gap kGaps[3] = {{20.0, 20.5}, {35.0, 36.0}, {50.0, 52.0}};

std::int64_t ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

bool inGap(std::int64_t t) {
  for (const Gap& g : kGaps)
    if (t > ns(g.begin_s) && t < ns(g.end_s)) return true;
  return false;
}

fusion::PoseLog subset(const fusion::PoseLog& log, const std::vector<std::size_t>& rows) {
  fusion::PoseLog out;
  out.path = log.path;
  for (std::size_t r : rows) {
    out.t_ns.push_back(log.t_ns[r]);
    out.rotation.push_back(log.rotation[r]);
    out.position.push_back(log.position[r]);
    out.line.push_back(0);
  }
  return out;
}

/// RMS angular jerk [rad/s^3] of a log sampled at (near-)uniform times.
double rmsAngularJerk(const fusion::PoseLog& log) {
  std::vector<Eigen::Vector3d> w;
  std::vector<double> tm;
  for (std::size_t k = 0; k + 1 < log.size(); ++k) {
    const double dt = static_cast<double>(log.t_ns[k + 1] - log.t_ns[k]) * 1e-9;
    w.push_back(dq::quatLog(Eigen::Quaterniond(log.rotation[k].conjugate() * log.rotation[k + 1])) /
                dt);
    tm.push_back(0.5 * static_cast<double>(log.t_ns[k] + log.t_ns[k + 1]) * 1e-9);
  }
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 1; k + 1 < w.size(); ++k) {
    const double h0 = tm[k] - tm[k - 1], h1 = tm[k + 1] - tm[k];
    const Eigen::Vector3d j = 2.0 * ((w[k + 1] - w[k]) / h1 - (w[k] - w[k - 1]) / h0) / (h0 + h1);
    sum += j.squaredNorm();
    ++n;
  }
  return std::sqrt(sum / static_cast<double>(std::max<std::size_t>(n, 1)));
}

struct Row {
  std::string name;
  double pos_all = 0, rot_all = 0, pos_gap = 0, rot_gap = 0, jerk_ratio = 0, seconds = 0;
};

struct Protocol {
  fusion::PoseLog reference, input, heldout, heldout_gap, span_all;
  fusion::ImuLog imu;
  double ref_jerk = 0;
};

Row score(const std::string& name, const Protocol& p, const fusion::PoseLog& at_heldout,
          const fusion::PoseLog& at_gap, const fusion::PoseLog& at_all, double seconds) {
  fusion::EvalOptions eo;
  eo.max_dt_ns = 1'000'000;
  const fusion::EvalResult all = fusion::evaluate(p.heldout, at_heldout, eo);
  const fusion::EvalResult gap = fusion::evaluate(p.heldout_gap, at_gap, eo);
  Row r;
  r.name = name;
  r.pos_all = all.ape_translation.rmse * 1e3;
  r.rot_all = all.ape_rotation.rmse;
  r.pos_gap = gap.ape_translation.rmse * 1e3;
  r.rot_gap = gap.ape_rotation.rmse;
  r.jerk_ratio = rmsAngularJerk(at_all) / p.ref_jerk;
  r.seconds = seconds;
  return r;
}

Protocol makeProtocol() {
  Protocol p;
  p.reference = fusion::readPoseLog(kData + "mocap_data.txt");
  p.imu = fusion::readImuLog(kData + "imu_data.txt");
  const std::int64_t imu_begin = p.imu.t_ns.front() - kToffNs,
                     imu_end = p.imu.t_ns.back() - kToffNs;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double kRotSigma = 0.3 * M_PI / 180.0, kPosSigma = 1e-3;
  auto randomUnit = [&] {
    Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
    return Eigen::Vector3d(v.normalized());
  };
  std::vector<std::size_t> held, held_gap, all;
  p.input.path = "degraded-30Hz";
  std::size_t outliers = 0;
  for (std::size_t k = 0; k < p.reference.size(); ++k) {
    const std::int64_t t = p.reference.t_ns[k];
    const bool in_span = t >= imu_begin && t <= imu_end;
    if (in_span) all.push_back(k);
    if (k % 10 != 0) {
      if (in_span) held.push_back(k);
      if (in_span && inGap(t)) held_gap.push_back(k);
      continue;
    }
    // Noise is drawn for every keyframe (also in the gaps) so the sequence does not depend on
    // the gap layout.
    const Eigen::Vector3d dp(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d dr(normal(rng), normal(rng), normal(rng));
    const bool outlier = uniform(rng) < 0.01;
    const Eigen::Vector3d od = randomUnit(), oa = randomUnit();
    if (inGap(t)) continue;
    Eigen::Vector3d pos = p.reference.position[k] + kPosSigma * dp;
    Eigen::Quaterniond q = p.reference.rotation[k] * dq::quatExp(Eigen::Vector3d(kRotSigma * dr));
    if (outlier) {
      pos += 0.05 * od;
      q = q * dq::quatExp(Eigen::Vector3d(5.0 * M_PI / 180.0 * oa));
      ++outliers;
    }
    p.input.t_ns.push_back(t);
    p.input.rotation.push_back(q.normalized());
    p.input.position.push_back(pos);
    p.input.line.push_back(0);
  }
  p.heldout = subset(p.reference, held);
  p.heldout_gap = subset(p.reference, held_gap);
  p.span_all = subset(p.reference, all);
  p.ref_jerk = rmsAngularJerk(p.span_all);
  std::printf(
      "input: %zu keyframes at 30 Hz (%zu outliers), held-out %zu rows (%zu in gaps), span [%.3f, "
      "%.3f] s\n",
      p.input.size(), outliers, p.heldout.size(), p.heldout_gap.size(), imu_begin * 1e-9,
      imu_end * 1e-9);
  return p;
}

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Row interpRow(const Protocol& p, const std::string& name, dq::InterpolationMethod m) {
  fusion::InterpOptions o;
  o.curve.method = m;
  o.curve.order = 4;
  const auto t0 = std::chrono::steady_clock::now();
  const auto h = fusion::interpolateLog(p.input, p.heldout.t_ns, o);
  const double s = since(t0);
  return score(name, p, h, fusion::interpolateLog(p.input, p.heldout_gap.t_ns, o),
               fusion::interpolateLog(p.input, p.span_all.t_ns, o), s);
}

struct Settings {
  std::optional<double> knot_dt;
  int order = 4;
  int rounds = 0;  // FitOptions' default
  bool quiet = false;
  bool weights = true;  // the weight sweeps (W1, W2)
  bool main_table = true;
  std::string write_inputs;
};

fusion::FitOptions fitOptions(const Settings& s, bool imu, bool authors_noise = false) {
  fusion::FitOptions o;
  if (authors_noise) {  // estimator_config.yaml imu_noise
    o.imu_noise.accel = 2.0688e-2;
    o.imu_noise.accel_walk = 1.0356e-3;
    o.imu_noise.gyro = 8.3882e-4;
    o.imu_noise.gyro_walk = 1.1771e-5;
  }
  o.order = s.order;
  o.knot_dt_s = s.knot_dt;
  o.rounds = s.rounds;
  if (imu) {
    o.marker_R_imu = kQMI;
    o.marker_p_imu = kPMI;
    o.time_offset_ns = kToffNs;
  }
  if (!s.quiet)
    o.progress = [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); };
  return o;
}

Row fitRow(const Protocol& p, const std::string& name, const Settings& s, bool imu,
           fusion::FitResult* keep, bool authors_noise = false,
           const std::function<void(fusion::FitOptions*)>& adjust = {}) {
  fusion::FitInputs in;
  fusion::PoseStream st;
  st.log = p.input;
  in.streams.push_back(st);
  if (imu) in.imu = p.imu;
  const auto t0 = std::chrono::steady_clock::now();
  fusion::FitOptions o = fitOptions(s, imu, authors_noise);
  if (adjust) adjust(&o);
  fusion::FitResult r = fusion::fitTrajectory(in, o);
  const double sec = since(t0);
  if (!s.quiet) std::fputs(fusion::formatFitSummary(r).c_str(), stderr);
  Row row = score(name, p, fusion::sampleTrajectory(r, p.heldout.t_ns),
                  fusion::sampleTrajectory(r, p.heldout_gap.t_ns),
                  fusion::sampleTrajectory(r, p.span_all.t_ns), sec);
  if (keep) *keep = std::move(r);
  return row;
}

/// The inflation the fit chose for parameter ("accel_inflation", ...), 0 if none.
double chosen(const fusion::FitResult& r, const std::string& parameter) {
  for (const fusion::WeightSelection& w : r.weight_selection)
    if (w.parameter == parameter) return w.chosen;
  return 0.0;
}

/// Prints the cross-validation curve of parameter (log10 factor -> held-out score).
void printCurve(const fusion::FitResult& r, const std::string& parameter) {
  for (const fusion::WeightSelection& w : r.weight_selection) {
    if (w.parameter != parameter) continue;
    std::printf(
        "\ncross-validation curve of %s (%d held-out poses; reference %.4g): factor -> held-out "
        "sum of squares\n\n",
        parameter.c_str(), w.held_out, w.reference);
    std::printf("| factor | score |\n|---|---|\n");
    for (const fusion::CvPoint& c : w.curve)
      std::printf("| %.4g | %.6g |\n", w.reference * std::pow(10.0, c.log10_weight), c.score);
  }
}

/// The grids of fixed inflations (quarter decades 1 .. 1000) of one sensor, the other chosen
/// by the fit; against the automatic choice. Scored by what the sensor drives: position for the
/// accelerometer, rotation for the gyro.
template <typename FitFn>
void weightGrid(const char* title, bool accel, const FitFn& fit) {
  struct Point {
    double f;
    Row row;
  };
  std::vector<Point> grid;
  for (int q = 0; q <= 12; ++q) {
    const double f = std::pow(10.0, 0.25 * q);
    grid.push_back({f, fit([&](fusion::FitOptions* o) {
                      (accel ? o->accel_inflation : o->gyro_inflation) = f;
                    })});
  }
  fusion::FitResult automatic;
  const Row a = fit({}, &automatic);
  std::printf(
      "\n%s: fixed %s inflation (x the white level; the %s chosen by the fit) against the "
      "automatic choice\n\n",
      title, accel ? "accelerometer" : "gyro", accel ? "gyro" : "accelerometer");
  std::printf(
      "| %s inflation | pos RMSE all [mm] | rot RMSE all [deg] | pos RMSE gaps [mm] | rot RMSE "
      "gaps [deg] |\n"
      "|---|---|---|---|---|\n",
      accel ? "accel" : "gyro");
  double best = 1e300, best_f = 0;
  for (const Point& g : grid) {
    std::printf("| %.3g | %.3f | %.4f | %.3f | %.4f |\n", g.f, g.row.pos_all, g.row.rot_all,
                g.row.pos_gap, g.row.rot_gap);
    const double v = accel ? g.row.pos_all : g.row.rot_all;
    if (v < best) best = v, best_f = g.f;
  }
  const double f_auto = chosen(automatic, accel ? "accel_inflation" : "gyro_inflation");
  const double v = accel ? a.pos_all : a.rot_all;
  std::printf("| **automatic: %.3g** | %.3f | %.4f | %.3f | %.4f |\n", f_auto, a.pos_all, a.rot_all,
              a.pos_gap, a.rot_gap);
  std::printf(
      "\nautomatic %s %.4g vs the best grid point %.4g (at %.3g): %.1f %% worse (target <= 10 %%: "
      "%s)\n",
      accel ? "position" : "rotation", v, best, best_f, 100.0 * (v / best - 1.0),
      v <= 1.1 * best ? "MET" : "NOT MET");
  printCurve(automatic, accel ? "accel_inflation" : "gyro_inflation");
}

/// A synthetic MAV-like recording (fit_synthetic.h): 60 s of smooth motion, the accelerometer
/// vibrating (rotor tones 40-120 Hz) with white noise 20x the ADIS16448 sheet on both sensors,
/// 200 Hz; poses at 30 Hz with 1 mm / 0.3 deg noise, 1 % outliers of 5 cm / 5 deg and dropouts
/// of 0.5, 1 and 2 s. Scored against the truth at 100 Hz (all, and inside the dropouts).
struct Vibrating {
  test::fit::Recording rec;
  fusion::PoseLog input;
  std::vector<double> all, gaps;  // spline seconds
};

Vibrating makeVibrating() {
  Vibrating v;
  const test::fit::RecordingSpec spec = test::fit::vibratingSpec(60.0, 11);
  v.rec = test::fit::makeRecording(spec);
  const double gap[3][2] = {{15.0, 15.5}, {30.0, 31.0}, {45.0, 47.0}};
  auto in_gap = [&](double t) {
    for (const auto& g : gap)
      if (t > g[0] && t < g[1]) return true;
    return false;
  };
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  v.input.path = "vibrating-30Hz";
  for (std::size_t k = 0; k < v.rec.poses.size(); ++k) {
    const double t = test::fit::sec(v.rec.poses.t_ns[k]);
    const bool outlier = u(rng) < 0.01;
    const Eigen::Vector3d od(n(rng), n(rng), n(rng)), oa(n(rng), n(rng), n(rng));
    if (in_gap(t)) continue;
    Eigen::Vector3d p = v.rec.poses.position[k];
    Eigen::Quaterniond q = v.rec.poses.rotation[k];
    if (outlier) {
      p += 0.05 * od.normalized();
      q = (q * dq::quatExp(Eigen::Vector3d(5.0 * M_PI / 180.0 * oa.normalized()))).normalized();
    }
    v.input.t_ns.push_back(v.rec.poses.t_ns[k]);
    v.input.position.push_back(p);
    v.input.rotation.push_back(q);
    v.input.line.push_back(0);
  }
  for (double t = 0.5; t <= 59.5; t += 0.01) (in_gap(t) ? v.gaps : v.all).push_back(t);
  return v;
}

Row vibratingRow(const Vibrating& v, const std::string& name,
                 const std::function<void(fusion::FitOptions*)>& adjust,
                 fusion::FitResult* keep = nullptr) {
  fusion::FitInputs in;
  fusion::PoseStream st;
  st.log = v.input;
  in.streams.push_back(st);
  in.imu = v.rec.imu;
  fusion::FitOptions o;
  o.marker_R_imu = v.rec.truth.marker_R_imu;
  o.marker_p_imu = v.rec.truth.marker_p_imu;
  if (adjust) adjust(&o);
  const auto t0 = std::chrono::steady_clock::now();
  fusion::FitResult r = fusion::fitTrajectory(in, o);
  Row row;
  row.name = name;
  row.seconds = since(t0);
  auto err = [&](const std::vector<double>& t) {
    return test::fit::compare(
        v.rec.truth, [&](double x) { return r.trajectory->evaluate(x, 0); }, t);
  };
  const test::fit::TrajectoryError a = err(v.all), g = err(v.gaps);
  row.pos_all = a.rms_pos * 1e3;
  row.rot_all = a.rms_rot * 180.0 / M_PI;
  row.pos_gap = g.rms_pos * 1e3;
  row.rot_gap = g.rms_rot * 180.0 / M_PI;
  if (keep) *keep = std::move(r);
  return row;
}

void sheetRows(const char* title, const std::vector<Row>& rows) {
  std::printf(
      "\n%s\n\n| IMU noise | pos RMSE all [mm] | rot RMSE all [deg] | pos RMSE gaps [mm] | rot "
      "RMSE gaps [deg] | time [s] |\n"
      "|---|---|---|---|---|---|\n",
      title);
  for (const Row& r : rows)
    std::printf("| %s | %.3f | %.4f | %.3f | %.4f | %.2f |\n", r.name.c_str(), r.pos_all, r.rot_all,
                r.pos_gap, r.rot_gap, r.seconds);
}

void weightSweeps(const Protocol& p, const Settings& s) {
  Settings quiet = s;
  quiet.quiet = true;
  auto real = [&](const std::function<void(fusion::FitOptions*)>& adjust,
                  fusion::FitResult* keep = nullptr) {
    return fitRow(p, "", quiet, true, keep, false, adjust);
  };
  weightGrid("(W1) real MoCap2GT protocol", true, real);
  weightGrid("(W1) real MoCap2GT protocol", false, real);
  std::vector<Row> rows = {real({}), fitRow(p, "", quiet, true, nullptr, true),
                           fitRow(p, "", quiet, true, nullptr, true,
                                  [](fusion::FitOptions* o) { o->inflate_imu_noise = false; })};
  rows[0].name = "estimated (default)";
  rows[1].name = "authors' densities given (inflation chosen)";
  rows[2].name = "authors' densities given, --imu-noise-fixed";
  sheetRows(
      "(W1) real MoCap2GT protocol: given densities (estimator_config.yaml) against the default",
      rows);

  const Vibrating v = makeVibrating();
  auto vib = [&](const std::function<void(fusion::FitOptions*)>& adjust,
                 fusion::FitResult* keep = nullptr) { return vibratingRow(v, "", adjust, keep); };
  std::printf(
      "\n(W2) synthetic vibrating accelerometer: %zu poses (30 Hz, gaps, 1 %% outliers), %zu IMU "
      "samples\n",
      v.input.size(), v.rec.imu.size());
  weightGrid("(W2) synthetic vibrating accelerometer", true, vib);
  weightGrid("(W2) synthetic vibrating accelerometer", false, vib);
  auto sheet = [](fusion::FitOptions* o) {
    o->imu_noise.accel = test::fit::SheetDensities::kAccel;
    o->imu_noise.accel_walk = test::fit::SheetDensities::kAccelWalk;
    o->imu_noise.gyro = test::fit::SheetDensities::kGyro;
    o->imu_noise.gyro_walk = test::fit::SheetDensities::kGyroWalk;
  };
  std::vector<Row> vrows = {
      vibratingRow(v, "estimated (default)", {}),
      vibratingRow(v, "sheet densities given (inflation chosen)", sheet),
      vibratingRow(v, "sheet densities given, --imu-noise-fixed", [&](fusion::FitOptions* o) {
        sheet(o);
        o->inflate_imu_noise = false;
      })};
  sheetRows(
      "(W2) synthetic vibrating accelerometer: the ADIS16448 sheet densities against the default",
      vrows);
}

/// Ours as W_T_I in the IMU clock at the peer's timestamps, against the peer.
void peerRow(const char* name, const fusion::FitResult& fit, const fusion::PoseLog& peer) {
  std::vector<std::int64_t> t_mocap;
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < peer.size(); ++k) {
    const std::int64_t t = peer.t_ns[k] - kToffNs;
    if (t < fit.span_begin_ns || t > fit.span_end_ns) continue;
    t_mocap.push_back(t);
    rows.push_back(k);
  }
  fusion::PoseLog ours = fusion::sampleTrajectory(fit, t_mocap);
  for (std::size_t k = 0; k < ours.size(); ++k) {
    ours.t_ns[k] += kToffNs;
    ours.position[k] += ours.rotation[k] * kPMI;
    ours.rotation[k] = (ours.rotation[k] * kQMI).normalized();
  }
  const fusion::PoseLog ref = subset(peer, rows);
  fusion::EvalOptions eo;
  const fusion::EvalResult e = fusion::evaluate(ref, ours, eo);
  eo.alignment = fusion::Alignment::kSe3;
  const fusion::EvalResult ea = fusion::evaluate(ref, ours, eo);
  std::printf("| %s | %zu | %.3f | %.4f | %.3f | %.4f | %.3f | %.4f |\n", name, e.matches.size(),
              e.ape_translation.rmse * 1e3, e.ape_rotation.rmse, e.ape_translation.max * 1e3,
              e.ape_rotation.max, ea.ape_translation.rmse * 1e3, ea.ape_rotation.rmse);
}

void writeInputs(const Protocol& p, const std::string& dir) {
  fusion::writeTum(dir + "/input_30hz.tum", p.input);
  fusion::writeTum(dir + "/heldout.tum", p.heldout);
  fusion::writeTum(dir + "/heldout_gaps.tum", p.heldout_gap);
  std::ofstream f(dir + "/fuse_flags.txt");
  f << "--imu " << kData << "imu_data.txt --extrinsic " << kPMI.x() << "," << kPMI.y() << ","
    << kPMI.z() << "," << kQMI.x() << "," << kQMI.y() << "," << kQMI.z() << "," << kQMI.w()
    << " --time-offset 1034771.506637179\n";
}

}  // namespace

int main(int argc, char** argv) {
  Settings s;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--knot-dt" && i + 1 < argc)
      s.knot_dt = std::atof(argv[++i]);
    else if (a == "--order" && i + 1 < argc)
      s.order = std::atoi(argv[++i]);
    else if (a == "--rounds" && i + 1 < argc)
      s.rounds = std::atoi(argv[++i]);
    else if (a == "--write-inputs" && i + 1 < argc)
      s.write_inputs = argv[++i];
    else if (a == "--quiet")
      s.quiet = true;
    else if (a == "--weights" && i + 1 < argc)
      s.weights = std::atoi(argv[++i]) != 0;
    else if (a == "--main" && i + 1 < argc)
      s.main_table = std::atoi(argv[++i]) != 0;
    // anything else (e.g. --benchmark_min_time=0.2 from dev.sh bench) is ignored
  }
  const Protocol p = makeProtocol();
  if (!s.main_table) {
    if (s.weights) weightSweeps(p, s);
    return 0;
  }
  if (!s.write_inputs.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(s.write_inputs, ec);
    try {
      writeInputs(p, s.write_inputs);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_fusion_accuracy: %s\n", e.what());
      return 1;
    }
    std::printf("wrote the degraded input, the held-out sets and the fuse flags to %s\n",
                s.write_inputs.c_str());
    return 0;
  }
  std::vector<Row> rows;
  rows.push_back(interpRow(p, "linear + SLERP (interp slerp)", dq::InterpolationMethod::kSlerp));
  rows.push_back(interpRow(p, "SQUAD + cubic (interp squad)", dq::InterpolationMethod::kSquad));
  rows.push_back(interpRow(p, "interpolating B-spline k=4 (interp bspline)",
                           dq::InterpolationMethod::kBSpline));
  fusion::FitResult with_imu;
  rows.push_back(fitRow(p, "fuse, poses only (smoothness prior)", s, false, nullptr));
  rows.push_back(fitRow(p, "fuse, poses + IMU", s, true, &with_imu));
  const std::size_t fused_row = rows.size() - 1, no_imu_rows = rows.size() - 1;
  rows.push_back(fitRow(p, "fuse, poses + IMU, authors' IMU noise given", s, true, nullptr, true));

  std::printf(
      "\n| method | pos RMSE all [mm] | rot RMSE all [deg] | pos RMSE gaps [mm] | rot RMSE gaps "
      "[deg] | "
      "RMS ang. jerk / ref | time [s] |\n|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows)
    std::printf("| %s | %.3f | %.4f | %.3f | %.4f | %.3g | %.3f |\n", r.name.c_str(), r.pos_all,
                r.rot_all, r.pos_gap, r.rot_gap, r.jerk_ratio, r.seconds);
  double best_pos = 1e300, best_rot = 1e300;
  for (std::size_t k = 0; k < no_imu_rows; ++k) {
    best_pos = std::min(best_pos, rows[k].pos_all);
    best_rot = std::min(best_rot, rows[k].rot_all);
  }
  const Row& f = rows[fused_row];
  std::printf(
      "\nTargets (fuse with IMU): pos all %.3f <= 0.5 mm: %s; gaps %.3f <= 3 mm: %s; rot all %.4f "
      "<= 0.05 deg: %s; "
      "gaps %.4f <= 0.1 deg: %s;\n  >= 5x better than the best no-IMU row (pos %.3f mm -> %.1fx, "
      "rot %.4f deg -> "
      "%.1fx): %s; jerk ratio %.3g <= 1: %s\n",
      f.pos_all, f.pos_all <= 0.5 ? "MET" : "not met", f.pos_gap,
      f.pos_gap <= 3.0 ? "MET" : "not met", f.rot_all, f.rot_all <= 0.05 ? "MET" : "not met",
      f.rot_gap, f.rot_gap <= 0.1 ? "MET" : "not met", best_pos, best_pos / f.pos_all, best_rot,
      best_rot / f.rot_all,
      (best_pos / f.pos_all >= 5 && best_rot / f.rot_all >= 5) ? "MET" : "not met", f.jerk_ratio,
      f.jerk_ratio <= 1 ? "MET" : "not met");

  // Peer comparison.
  const fusion::PoseLog peer = fusion::readPoseLog(kData + "mocap2gt_traj.txt");
  fusion::FitInputs full;
  fusion::PoseStream st;
  st.log = p.reference;
  full.streams.push_back(st);
  full.imu = p.imu;
  const auto t0 = std::chrono::steady_clock::now();
  const fusion::FitResult full_fit = fusion::fitTrajectory(full, fitOptions(s, true));
  const double full_s = since(t0);
  if (!s.quiet) std::fputs(fusion::formatFitSummary(full_fit).c_str(), stderr);
  std::printf(
      "\nPeer comparison against MoCap2GT's fused W_T_I (IMU frame, IMU clock, 100 Hz):\n\n"
      "| ours | matched | pos RMS [mm] | rot RMS [deg] | pos max [mm] | rot max [deg] | pos RMS "
      "se3-aligned [mm] | "
      "rot RMS se3-aligned [deg] |\n|---|---|---|---|---|---|---|---|\n");
  peerRow("full 300 Hz mocap + IMU", full_fit, peer);
  peerRow("degraded 30 Hz input + IMU", with_imu, peer);
  std::printf("\n(full-data fit: %.3f s)\n", full_s);
  if (s.weights) weightSweeps(p, s);
  {
    fusion::EvalOptions eo;
    eo.max_dt_ns = 1'000'000;
    const fusion::EvalResult a =
        fusion::evaluate(p.heldout, fusion::sampleTrajectory(full_fit, p.heldout.t_ns), eo);
    const fusion::EvalResult g =
        fusion::evaluate(p.heldout_gap, fusion::sampleTrajectory(full_fit, p.heldout_gap.t_ns), eo);
    std::printf(
        "\nReference floor: the fit on the full 300 Hz mocap + IMU against the reference on the "
        "same held-out rows "
        "(rows it has seen): pos %.3f mm, rot %.4f deg overall; pos %.3f mm, rot %.4f deg in the "
        "gaps\n",
        a.ape_translation.rmse * 1e3, a.ape_rotation.rmse, g.ape_translation.rmse * 1e3,
        g.ape_rotation.rmse);
  }
  return 0;
}
