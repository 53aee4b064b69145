// The calibration refined in the fit against known answers (issue 10): the MoCap2GT simulated
// recording against its truth (simulator_config.yaml) and the real recording against the authors'
// calibration (mocap2gt_calib.yaml). For each, the initializer's start (prepareFuseCalibration)
// and fitWithCalibration with a set of border blocks refined, their errors and the fit's 1-sigma.
// Plain program printing Markdown; `tools/dev.sh bench calib_refine` runs it.
//
// The IMU is cut to the poses' span less 0.5 s at both ends (pose clock, by the reference offset),
// so the fitted span and its knots do not move with the offset under test.
// Options: --seconds S (the first S seconds of each recording; default all), --only
// sim|real|synthetic, --variants LIST (comma-separated names of the table rows; default all),
// --start MS,PPM (synthetic: the start's offset and drift errors; default 1,-15).
// Experiment switches (environment; the issue-10 diagnosis in the report was made with them):
//   SENSOR=gyro|accel  real/sim: the other sensor weighted ~1e-6 (density x1000, no inflation)
//   SENSORSCAN=MS      real/sim: the offset held at the initializer's + k MS, k = -4..6: per-sensor
//   RMS synthetic only: FIXED=1 (noise levels given, no inflation), SCAN=MS (offset held, costs),
//   RESTARTS=N (refit from the refined values), TORDER=K (truth spline order, default 4),
//   NOISE=F (all noise x F), KNOT=S, SMOOTH=L, NOROBUST=1, NOBIAS=1, NOGRAV=1 (truth, held),
//   FTOL=T, NUMERIC=1, CERES=1, LOG=1.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/calib/fuse_calibration.h"
#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "fusion/io/calibration_file.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

constexpr double kDeg = M_PI / 180.0;

double cpuNow() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Variant {
  const char* name;
  bool offset, rotation, lever, gravity, drift;
};

const Variant kVariants[] = {
    {"initializer", false, false, false, true, false},
    {"offset", true, false, false, true, false},
    {"extrinsic", false, true, true, true, false},
    {"offset+extrinsic", true, true, true, true, false},
    {"offset+drift+extrinsic", true, true, true, true, true},
};

/// Which of the times lie in [lo, hi].
std::vector<char> rowsWithin(const std::vector<std::int64_t>& t, std::int64_t lo, std::int64_t hi) {
  std::vector<char> keep(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) keep[k] = t[k] >= lo && t[k] <= hi;
  return keep;
}
/// The entries of v where keep is set, in order.
template <class T>
void keepRows(std::vector<T>* v, const std::vector<char>& keep) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < v->size(); ++k)
    if (keep[k]) (*v)[n++] = (*v)[k];
  v->resize(n);
}

double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

void run(const char* title, const std::string& dir, const char* reference_file, double g,
         double seconds, const std::string& variants) {
  fusion::PoseLog poses = fusion::readPoseLog(dir + "mocap_data.txt");
  fusion::ImuLog imu = fusion::readImuLog(dir + "imu_data.txt");
  fusion::CalibrationReadOptions ro;
  ro.gravity_magnitude = g;
  const fusion::calib::Calibration ref =
      fusion::readCalibrationFile(dir + reference_file, ro).calibration;
  {  // the first `seconds` of poses; the IMU inside the poses' span less half a second at both ends
    // (pose clock, by the reference offset), so the fitted span and its knots do not move with the
    // offset
    const std::int64_t end = seconds > 0
                                 ? poses.t_ns.front() + static_cast<std::int64_t>(seconds * 1e9)
                                 : poses.t_ns.back();
    const std::vector<char> pose_rows = rowsWithin(poses.t_ns, poses.t_ns.front(), end);
    keepRows(&poses.t_ns, pose_rows);
    keepRows(&poses.rotation, pose_rows);
    keepRows(&poses.position, pose_rows);
    keepRows(&poses.line, pose_rows);
    const std::vector<char> imu_rows =
        rowsWithin(imu.t_ns, poses.t_ns.front() + ref.time_offset_ns + 500'000'000,
                   poses.t_ns.back() + ref.time_offset_ns - 500'000'000);
    keepRows(&imu.t_ns, imu_rows);
    keepRows(&imu.gyro, imu_rows);
    keepRows(&imu.accel, imu_rows);
    keepRows(&imu.line, imu_rows);
  }
  fusion::FitInputs in;
  fusion::PoseStream st;
  st.log = poses;
  in.streams.push_back(st);
  in.imu = imu;
  // fuse's calibration from nothing (the initializer's start) and the fit options it sets
  auto startFromNothing = [&](fusion::FitOptions* options) {
    fusion::calib::FuseCalibrationRequest request;
    request.estimate = fusion::calib::parseEstimateList("time-offset,extrinsic,gravity,biases");
    options->gravity_magnitude = g;
    return fusion::calib::prepareFuseCalibration(in, request, options);
  };
  std::printf("\n### %s (%zu poses, %.1f s)\n\n", title, poses.size(),
              static_cast<double>(poses.t_ns.back() - poses.t_ns.front()) * 1e-9);
  std::printf(
      "| refined | offset err [ms] (1-sigma) | drift [ppm] (1-sigma) | rotation err [deg] "
      "(1-sigma) | lever err [mm] "
      "(1-sigma) | gravity err [deg] (1-sigma) | max shift [ms] | CPU [s] "
      "|\n|---|---|---|---|---|---|---|---|\n");
  if (std::getenv(
          "SENSORSCAN")) {  // offset held at the initializer's + k * step: per-sensor residual RMS
    fusion::FitOptions options;
    fusion::calib::FuseCalibration fc = startFromNothing(&options);
    const double step = std::atof(std::getenv("SENSORSCAN"));
    std::printf(
        "| offset - authors' [ms] | gyro RMS [rad/s] | accel RMS [m/s^2] | pose rot RMS [deg] | "
        "pose pos RMS [mm] | cost |\n|---|---|---|---|---|---|\n");
    for (int k = -4; k <= 6; ++k) {
      fusion::FitOptions q = options;
      q.time_offset_ns = fc.calibration.time_offset_ns + std::llround(k * step * 1e6);
      q.inflate_imu_noise = false;
      const fusion::FitResult r = fusion::fitTrajectory(in, q);
      double grms = 0, arms = 0;
      for (const auto& st : r.streams) {
        if (st.kind == "gyro") grms = st.rms;
        if (st.kind == "accel") arms = st.rms;
      }
      std::printf("| %+.3f | %.6f | %.6f | %.5f | %.4f | %.2f |\n",
                  static_cast<double>(q.time_offset_ns - ref.time_offset_ns) * 1e-6, grms, arms,
                  r.streams[0].rotation_rms / kDeg, 1e3 * r.streams[0].translation_rms,
                  r.final_cost);
      std::printf(
          "   span %.6f %.6f knot %.8f ncp %d imu %zu out %zu rep %zu lambda %.3g %.3g noise g "
          "%.3g a %.3g\n",
          (r.span_begin_ns - r.origin_ns) * 1e-9, (r.span_end_ns - r.origin_ns) * 1e-9, r.knot_dt_s,
          r.num_control_points, r.imu_samples, r.imu_outside_dropped, r.imu_repeats_dropped,
          r.lambda_position, r.lambda_rotation, r.streams[1].sigma, r.streams[2].sigma);
      std::fflush(stdout);
    }
    return;
  }
  for (const Variant& v : kVariants) {
    if (!variants.empty() &&
        ("," + variants + ",").find("," + std::string(v.name) + ",") == std::string::npos)
      continue;
    const double c0 = cpuNow();
    fusion::FitOptions options;
    fusion::calib::FuseCalibration fc = startFromNothing(&options);
    options.estimate_time_offset = v.offset;
    options.estimate_extrinsic_rotation = v.rotation;
    options.estimate_lever_arm = v.lever;
    options.estimate_time_drift = v.drift;
    // SENSOR=gyro|accel: the other sensor weighted 1e-6 (its density x1000, no inflation): the
    // offset from one sensor's residuals alone.
    if (const char* only_sensor = std::getenv("SENSOR")) {
      options.inflate_imu_noise = false;
      options.imu_noise.gyro = 1.7e-4 * (std::strcmp(only_sensor, "accel") == 0 ? 1e3 : 1.0);
      options.imu_noise.accel = 2.0e-3 * (std::strcmp(only_sensor, "gyro") == 0 ? 1e3 : 1.0);
    }
    const fusion::FitResult r = fusion::calib::fitWithCalibration(in, options, &fc);
    const double cpu = cpuNow() - c0;
    const fusion::calib::Calibration& c = fc.calibration;
    const fusion::FitResult::CalibrationSigma& s = r.calibration_sigma;
    std::printf(
        "| %s | %+.4f (%.4f) | %+.2f (%.2f) | %.4f (%.4f) | %.3f (%.3f) | %.4f (%.4f) | %.3f | "
        "%.2f |\n",
        v.name, static_cast<double>(c.time_offset_ns - ref.time_offset_ns) * 1e-6,
        s.time_offset_s * 1e3, c.time_drift.value_or(0.0) * 1e6, s.time_drift * 1e6,
        c.marker_R_imu.angularDistance(ref.marker_R_imu) / kDeg, s.rotation_rad.norm() / kDeg,
        1e3 * (c.marker_p_imu - ref.marker_p_imu).norm(), 1e3 * s.lever_arm_m.norm(),
        angle(c.gravity_world, ref.gravity_world) / kDeg, s.gravity_direction_rad / kDeg,
        r.max_time_shift_s * 1e3, cpu);
    for (const std::string& w : r.warnings) std::printf("  (warning: %s)\n", w.c_str());
    std::fflush(stdout);
  }
}

/// The DISABLED FitCalibration test's recording: 16 s synthetic, t_imu = t_pose + 3 ms + 20 ppm
/// (t_pose - t0), fitTrajectory started off the truth (1 ms, -15 ppm, 0.27 deg, 4.7 mm).
void synthetic(double seconds, const std::string& variants, double off_ms, double drift_ppm) {
  test::fit::RecordingSpec spec;
  spec.duration_s = seconds > 0 ? seconds : 16.0;
  spec.seed = 31;
  if (std::getenv("NOISE")) {
    const double f = std::atof(std::getenv("NOISE"));
    spec.pose_rot_sigma *= f;
    spec.pose_pos_sigma *= f;
    spec.gyro_sigma *= f;
    spec.accel_sigma *= f;
  }
  test::fit::Recording rec = test::fit::makeRecording(spec);
  if (const char* order =
          std::getenv("TORDER")) {  // the truth's spline order (makeRecording's is 4)
    rec.truth = test::fit::makeTruth(std::atoi(order), 0.1, std::ceil(spec.duration_s + 1.0),
                                     spec.seed, 0.04, 0.03, 1e-3);
    test::fit::setExtrinsic(&rec.truth);
    rec.poses =
        test::fit::samplePoses(rec.truth, test::fit::rateGrid(spec.pose_hz, 0.0, spec.duration_s),
                               spec.pose_rot_sigma, spec.pose_pos_sigma, spec.seed + 1);
    rec.imu =
        test::fit::sampleImu(rec.truth, test::fit::rateGrid(spec.imu_hz, 0.0, spec.duration_s),
                             spec.gyro_sigma, spec.accel_sigma, spec.seed + 2);
  }
  const std::int64_t kOff = 3'000'000;
  const double kDrift = 20e-6;
  for (std::int64_t& t : rec.imu.t_ns)
    t += kOff + std::llround(kDrift * static_cast<double>(t - test::fit::kOrigin));
  const fusion::FitInputs in = test::fit::fitInputs(rec);
  std::printf("\n### synthetic %.0f s, truth 3 ms / 20 ppm, start %+.2f ms / %+.1f ppm off\n\n",
              spec.duration_s, off_ms, drift_ppm);
  std::printf(
      "| refined | offset err [ms] (1-sigma) | drift err [ppm] (1-sigma) | rotation err [deg] | "
      "lever err [mm] | max shift [ms] | iterations |\n|---|---|---|---|---|---|---|\n");
  for (const Variant& v : kVariants) {
    if (!variants.empty() &&
        ("," + variants + ",").find("," + std::string(v.name) + ",") == std::string::npos)
      continue;
    fusion::FitOptions o;
    o.marker_R_imu = rec.truth.marker_R_imu * dq::quatExp(Eigen::Vector3d(0.003, -0.003, 0.002));
    o.marker_p_imu = rec.truth.marker_p_imu + Eigen::Vector3d(0.003, -0.002, 0.003);
    o.time_offset_ns = kOff + std::llround(off_ms * 1e6);
    o.time_drift = kDrift + drift_ppm * 1e-6;
    o.estimate_time_offset = v.offset;
    o.estimate_extrinsic_rotation = v.rotation;
    o.estimate_lever_arm = v.lever;
    o.estimate_time_drift = v.drift;
    if (std::getenv("FIXED")) {
      o.imu_noise.gyro = spec.gyro_sigma / std::sqrt(spec.imu_hz);
      o.imu_noise.accel = spec.accel_sigma / std::sqrt(spec.imu_hz);
      o.inflate_imu_noise = false;
      fusion::FitInputs* mut = const_cast<fusion::FitInputs*>(&in);
      mut->streams[0].rotation_noise_rad = spec.pose_rot_sigma;
      mut->streams[0].translation_noise_m = spec.pose_pos_sigma;
      if (std::getenv("ROUNDS")) o.rounds = std::atoi(std::getenv("ROUNDS"));
    }
    if (std::getenv("KNOT")) o.knot_dt_s = std::atof(std::getenv("KNOT"));
    if (std::getenv("NOROBUST")) o.robust = fusion::RobustLoss::kNone;
    if (std::getenv("SMOOTH")) o.smoothness = std::atof(std::getenv("SMOOTH"));
    if (std::getenv("NOBIAS"))
      o.estimate_biases = false, o.gyro_bias = rec.truth.gyro_bias,
      o.accel_bias = rec.truth.accel_bias;
    if (std::getenv("NOGRAV")) o.estimate_gravity = false, o.gravity_world = rec.truth.gravity;
    if (std::getenv("LOG"))
      o.log = [](const std::string& s) { std::printf("log: %s\n", s.c_str()); };
    if (std::getenv("FTOL"))
      o.function_tolerance = std::atof(std::getenv("FTOL")), o.max_iterations = 200;
    if (std::getenv("NUMERIC")) o.differentiation = fusion::Differentiation::kNumeric;
    if (std::getenv("CERES")) o.solver = fusion::FitSolver::kCeres;
    if (std::getenv("SCAN")) {  // the offset held at start + k * SCAN ms: the final cost
      for (int k = -4; k <= 4; ++k) {
        fusion::FitOptions q = o;
        q.estimate_time_offset = false;
        q.time_offset_ns = kOff + std::llround(k * std::atof(std::getenv("SCAN")) * 1e6);
        const fusion::FitResult rq = fusion::fitTrajectory(in, q);
        std::printf(
            "scan offset err %+.3f ms: cost %.6g imu %zu rep %zu out %zu lambda %.3g %.3g\n",
            static_cast<double>(q.time_offset_ns - kOff) * 1e-6, rq.final_cost, rq.imu_samples,
            rq.imu_repeats_dropped, rq.imu_outside_dropped, rq.lambda_position, rq.lambda_rotation);
        std::printf("   knot %.5f ncp %d span %lld %lld shift %.3g iters %d\n", rq.knot_dt_s,
                    rq.num_control_points, (long long)(rq.span_begin_ns - test::fit::kOrigin),
                    (long long)(rq.span_end_ns - test::fit::kOrigin), rq.max_time_shift_s,
                    rq.iterations);
        for (const auto& st : rq.streams)
          std::printf("   %s n %zu rej %zu rms %.4g %.4g %.4g\n", st.kind.c_str(), st.samples,
                      st.rejected, st.rotation_rms, st.translation_rms, st.rms);
      }
    }
    fusion::FitResult r = fusion::fitTrajectory(in, o);
    for (int k = 0; std::getenv("RESTARTS") && k < std::atoi(std::getenv("RESTARTS")); ++k) {
      o.time_offset_ns = r.time_offset_ns;
      o.time_drift = r.time_drift;
      o.marker_R_imu = r.marker_R_imu;
      o.marker_p_imu = r.marker_p_imu;
      r = fusion::fitTrajectory(in, o);
      std::printf("restart %d: offset err %+.4f ms drift err %+.2f ppm\n", k,
                  static_cast<double>(r.time_offset_ns - kOff) * 1e-6,
                  (r.time_drift - kDrift) * 1e6);
    }
    std::printf("final cost %.6g, rounds %zu\n", r.final_cost, r.rounds.size());
    const auto& s = r.calibration_sigma;
    std::printf("| %s | %+.4f (%.4f) | %+.2f (%.2f) | %.4f | %.3f | %.3f | %d |\n", v.name,
                static_cast<double>(r.time_offset_ns - kOff) * 1e-6, s.time_offset_s * 1e3,
                (r.time_drift - kDrift) * 1e6, s.time_drift * 1e6,
                r.marker_R_imu.angularDistance(rec.truth.marker_R_imu) / kDeg,
                1e3 * (r.marker_p_imu - rec.truth.marker_p_imu).norm(), r.max_time_shift_s * 1e3,
                r.iterations);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 0;
  std::string only, variants;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (a == "--only" && i + 1 < argc)
      only = argv[++i];
    else if (a == "--variants" && i + 1 < argc)
      variants = argv[++i];
  }
  double off_ms = 1.0, drift_ppm = -15.0;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--start") == 0)
      std::sscanf(argv[i + 1], "%lf,%lf", &off_ms, &drift_ppm);
  }
  if (only == "synthetic") {
    synthetic(seconds, variants, off_ms, drift_ppm);
    return 0;
  }
  const std::string data = test::testDataDir() + "/mocap2gt/";
  if (only.empty() || only == "sim")
    run("simulated vs truth (simulator_config.yaml)", data + "simulated/", "simulator_config.yaml",
        9.81, seconds, variants);
  if (only.empty() || only == "real")
    run("real vs the authors' calibration (mocap2gt_calib.yaml)", data + "real/",
        "mocap2gt_calib.yaml", 9.8, seconds, variants);
  return 0;
}
