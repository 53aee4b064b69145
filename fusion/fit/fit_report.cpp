// The `dqpose fuse --report FILE.json` object and the stderr summary (fit.h).
//
// JSON keys (stable; seconds, metres, radians unless the key says otherwise):
//   trajectory   {coupling, order, knot_dt_s, knot_dt_default, control_points,
//                 span_s: [begin, end] (pose clock, seconds), origin_s}
//   solver       {linear_solver, rounds: [{iterations, initial_cost, final_cost, seconds,
//   termination}],
//                 iterations, initial_cost, final_cost}
//   runtime      {wall_s, cpu_s}
//   streams      [{path, kind: poses|orientations|gyro|accel, samples, rejected,
//                  noise: {rotation_rad, translation_m} (poses) | {discrete, density,
//                  white_discrete,
//                         inflation, whiteness_rho} (IMU: the weight used = white level x
//                         inflation; rho: lag-one autocorrelation of the pose residuals, a
//                         diagnostic), estimated,
//                  residual_rms: {rotation_rad, translation_m} (poses, inliers) | value (IMU),
//                  leverage}]
//   smoothness   {lambda_position_s3_per_m2, lambda_rotation_s3_per_rad2, estimated}
//   imu          (with --imu) {samples, repeats_dropped, outside_span_dropped,
//                 bias_walk: {accel, gyro, given}, bias_knots_s: [..], gyro_bias: [[3]..],
//                 accel_bias: [[3]..], gravity_m_s2: [3], gravity_magnitude, estimated: [..]}
//   extrinsic    {marker_p_imu_m: [3], marker_q_imu_xyzw: [4]}  (given, not estimated)
//   time_offset_s  t_imu = t_pose + time_offset_s (given, not estimated)
//   weight_selection [{parameter: accel_inflation|gyro_inflation, chosen,
//                      held_out_poses, curve: [{weight, score}]}]  (cross-validation,
//                      fit_weight_selection.h)
//   warnings     [..] given noise levels the residuals contradict by more than 3x (fitWarnings)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fusion/fit/fit.h"

namespace dqpose::fusion {

namespace {
nlohmann::json vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}
const char* couplingName(Coupling c) { return c == Coupling::kSplit ? "split" : "dq"; }
}  // namespace

std::string formatFitReportJson(const FitResult& r) {
  using nlohmann::json;
  json j;
  j["trajectory"] = {{"coupling", couplingName(r.coupling)},
                     {"order", r.order},
                     {"knot_dt_s", r.knot_dt_s},
                     {"knot_dt_default", r.knot_dt_default},
                     {"control_points", r.num_control_points},
                     {"span_s", json::array({static_cast<double>(r.span_begin_ns) * 1e-9,
                                             static_cast<double>(r.span_end_ns) * 1e-9})},
                     {"origin_s", static_cast<double>(r.origin_ns) * 1e-9}};
  json rounds = json::array();
  for (const RoundReport& rr : r.rounds)
    rounds.push_back({{"iterations", rr.iterations},
                      {"initial_cost", rr.initial_cost},
                      {"final_cost", rr.final_cost},
                      {"seconds", rr.seconds},
                      {"termination", rr.termination}});
  j["solver"] = {{"linear_solver", r.linear_solver},
                 {"rounds", rounds},
                 {"iterations", r.iterations},
                 {"initial_cost", r.initial_cost},
                 {"final_cost", r.final_cost}};
  j["runtime"] = {{"wall_s", r.wall_seconds}, {"cpu_s", r.cpu_seconds}};
  json streams = json::array();
  for (const StreamReport& s : r.streams) {
    json o = {{"path", s.path},
              {"kind", s.kind},
              {"samples", s.samples},
              {"estimated", s.estimated},
              {"leverage", s.leverage}};
    if (s.kind == "poses" || s.kind == "orientations") {
      o["rejected"] = s.rejected;
      o["noise"] = {{"rotation_rad", s.rotation_sigma}};
      o["residual_rms"] = {{"rotation_rad", s.rotation_rms}};
      if (s.kind == "poses") {
        o["noise"]["translation_m"] = s.translation_sigma;
        o["residual_rms"]["translation_m"] = s.translation_rms;
      }
    } else {
      o["noise"] = {{"discrete", s.sigma},
                    {"density", s.density},
                    {"white_discrete", s.white_sigma},
                    {"inflation", s.inflation},
                    {"whiteness_rho", s.whiteness_rho}};
      o["residual_rms"] = s.rms;
    }
    streams.push_back(o);
  }
  j["streams"] = streams;
  j["smoothness"] = {{"lambda_position_s3_per_m2", r.lambda_position},
                     {"lambda_rotation_s3_per_rad2", r.lambda_rotation},
                     {"estimated", r.smoothness_estimated}};
  if (r.has_imu) {
    json gb = json::array(), ab = json::array();
    for (const auto& b : r.gyro_bias) gb.push_back(vec(b));
    for (const auto& b : r.accel_bias) ab.push_back(vec(b));
    j["imu"] = {
        {"samples", r.imu_samples},
        {"repeats_dropped", r.imu_repeats_dropped},
        {"outside_span_dropped", r.imu_outside_dropped},
        {"bias_walk", {{"accel", r.accel_walk}, {"gyro", r.gyro_walk}, {"given", r.walk_given}}},
        {"bias_knots_s", r.bias_knot_times_s},
        {"gyro_bias", gb},
        {"accel_bias", ab},
        {"gravity_m_s2", vec(r.gravity)},
        {"gravity_magnitude", r.gravity.norm()},
        {"estimated", r.estimated}};
  }
  const Eigen::Quaterniond& q = r.marker_R_imu;
  j["extrinsic"] = {{"marker_p_imu_m", vec(r.marker_p_imu)},
                    {"marker_q_imu_xyzw", json::array({q.x(), q.y(), q.z(), q.w()})}};
  j["time_offset_s"] = static_cast<double>(r.time_offset_ns) * 1e-9;
  json sel = json::array();
  for (const WeightSelection& w : r.weight_selection) {
    json curve = json::array();
    for (const CvPoint& c : w.curve)
      curve.push_back(
          {{"weight", w.reference * std::pow(10.0, c.log10_weight)}, {"score", c.score}});
    sel.push_back({{"parameter", w.parameter},
                   {"chosen", w.chosen},
                   {"held_out_poses", w.held_out},
                   {"curve", curve}});
  }
  j["weight_selection"] = sel;
  j["warnings"] = r.warnings;
  return j.dump(2) + "\n";
}

std::vector<std::string> fitWarnings(const FitResult& r) {
  constexpr double kFactor = 3.0;
  std::vector<std::string> out;
  char buf[768];
  // residual (leverage-corrected) against the given level; a line when off by more than 3x.
  auto check = [&](const std::string& path, const char* what, double residual, double given,
                   const char* unit, double scale, const char* flag, const char* hint_high,
                   const char* hint_low) {
    if (!(given > 0.0) || !(residual > 0.0)) return;
    const double ratio = residual / given;
    if (ratio <= kFactor && ratio >= 1.0 / kFactor) return;
    const bool high = ratio > kFactor;
    std::snprintf(
        buf, sizeof buf,
        "%s: the %s residuals (RMS %.3g %s per axis) are %.3gx %s the given noise %.3g %s (%s); %s",
        path.c_str(), what, residual * scale, unit, high ? ratio : 1.0 / ratio,
        high ? "above" : "below", given * scale, unit, flag, high ? hint_high : hint_low);
    out.emplace_back(buf);
  };
  for (const StreamReport& s : r.streams) {
    const double h = std::sqrt(std::max(1.0 - s.leverage, 0.1));
    if (s.kind == "poses" || s.kind == "orientations") {
      const char* flag = s.kind == "poses" ? "--pose-noise" : "--orientation-noise";
      if (s.rotation_given)
        check(s.path, "rotation", s.rotation_rms / h, s.rotation_sigma, "mrad", 1e3, flag,
              "the stream gets more weight than it deserves (and good samples may be rejected as "
              "outliers): give a "
              "larger noise, or leave it out to have it estimated",
              "the stream gets less weight than it deserves: give a smaller noise, or leave it out "
              "to have it estimated");
      if (s.translation_given)
        check(s.path, "translation", s.translation_rms / h, s.translation_sigma, "mm", 1e3, flag,
              "the stream gets more weight than it deserves (and good samples may be rejected as "
              "outliers): give a "
              "larger noise, or leave it out to have it estimated",
              "the stream gets less weight than it deserves: give a smaller noise, or leave it out "
              "to have it estimated");
    } else if (!s.estimated) {
      const bool gyro = s.kind == "gyro";
      char what[64];
      std::snprintf(what, sizeof what, "%s", gyro ? "gyroscope" : "accelerometer");
      char hint[512];
      std::snprintf(hint, sizeof hint,
                    "the density is taken as the sensor's white noise and the fit %s (x%.3g, model "
                    "error: vibration, "
                    "scale, misalignment, timing); check the units, the rate and the extrinsic, or "
                    "leave the density "
                    "out to have it estimated",
                    s.inflation > 1.0 ? "inflated it" : "used it as given (--imu-noise-fixed)",
                    s.inflation);
      check(s.path, what, s.rms, s.white_sigma, gyro ? "rad/s" : "m/s^2", 1.0,
            "--imu-noise, as a discrete std", hint,
            "the IMU gets less weight than it deserves: give a smaller density, or leave it out to "
            "have it estimated");
    }
  }
  return out;
}

std::string formatFitSummary(const FitResult& r) {
  std::string out;
  char buf[512];
  std::snprintf(
      buf, sizeof buf, "fuse: %s order %d, knot dt %.4g s%s, %d control points, %.2f s span\n",
      couplingName(r.coupling), r.order, r.knot_dt_s, r.knot_dt_default ? " (default)" : "",
      r.num_control_points, static_cast<double>(r.span_end_ns - r.span_begin_ns) * 1e-9);
  out += buf;
  for (const StreamReport& s : r.streams) {
    const char* est = s.estimated ? "estimated" : "given";
    if (s.kind == "poses") {
      std::snprintf(buf, sizeof buf,
                    "  %-12s %zu samples (%zu rejected), noise %.3g mrad / %.3g mm (%s), rms %.3g "
                    "mrad / %.3g mm\n",
                    s.kind.c_str(), s.samples, s.rejected, s.rotation_sigma * 1e3,
                    s.translation_sigma * 1e3, est, s.rotation_rms * 1e3, s.translation_rms * 1e3);
    } else if (s.kind == "orientations") {
      std::snprintf(buf, sizeof buf,
                    "  %-12s %zu samples (%zu rejected), noise %.3g mrad (%s), rms %.3g mrad\n",
                    s.kind.c_str(), s.samples, s.rejected, s.rotation_sigma * 1e3, est,
                    s.rotation_rms * 1e3);
    } else {
      std::snprintf(buf, sizeof buf, "  %-12s %zu samples, noise %.3g %s (density %.3g, %s",
                    s.kind.c_str(), s.samples, s.sigma, s.kind == "gyro" ? "rad/s" : "m/s^2",
                    s.density, est);
      out += buf;
      if (s.inflation != 1.0) {
        std::snprintf(buf, sizeof buf,
                      ": white %.3g x %.3g model-error inflation, pose residual lag-1 rho %.2f",
                      s.white_sigma, s.inflation, s.whiteness_rho);
        out += buf;
      }
      std::snprintf(buf, sizeof buf, "), rms %.3g\n", s.rms);
    }
    out += buf;
  }
  if (r.has_imu) {
    const Eigen::Vector3d& g = r.gravity;
    std::snprintf(buf, sizeof buf,
                  "  gravity      [%.4f %.4f %.4f] m/s^2; %zu bias knots; biases at start g [%.3g "
                  "%.3g %.3g] a [%.3g %.3g %.3g]\n",
                  g.x(), g.y(), g.z(), r.gyro_bias.size(), r.gyro_bias.front().x(),
                  r.gyro_bias.front().y(), r.gyro_bias.front().z(), r.accel_bias.front().x(),
                  r.accel_bias.front().y(), r.accel_bias.front().z());
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "  smoothness   lambda %.3g s^3/m^2, %.3g s^3/rad^2 (%s)\n",
                r.lambda_position, r.lambda_rotation,
                r.smoothness_estimated ? "estimated" : "given");
  out += buf;
  for (const WeightSelection& w : r.weight_selection) {
    std::snprintf(buf, sizeof buf,
                  "  weights      %s %.4g (cross-validation: %zu candidates, %d held-out poses)\n",
                  w.parameter.c_str(), w.chosen, w.curve.size(), w.held_out);
    out += buf;
  }
  std::snprintf(
      buf, sizeof buf,
      "  solver       %zu rounds, %d iterations, cost %.6g -> %.6g, %.3f s wall, %.3f s cpu\n",
      r.rounds.size(), r.iterations, r.initial_cost, r.final_cost, r.wall_seconds, r.cpu_seconds);
  out += buf;
  return out;
}

}  // namespace dqpose::fusion
