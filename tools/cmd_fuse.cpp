// dqpose fuse --poses FILE [--poses FILE ...] [--orientations FILE ...] [--imu FILE]
//             (--rate HZ | --at FILE) -o OUT [--pose-noise ROT_RAD,TRANS_M ...]
//             [--orientation-noise ROT_RAD ...] [--imu-noise ACC,ACC_RW,GYR,GYR_RW] [--gravity MAG]
//             [--knot-dt S] [--order K] [--coupling split|dq] [--robust none|huber|cauchy]
//             [--solver banded|ceres]
//             [--extrinsic px,py,pz,qx,qy,qz,qw] [--time-offset S] [--estimate LIST]
//             [--calibration FILE.yaml ...] [--calibration-out FILE.yaml]
//             [--smoothness LAMBDA] [--imu-noise-fixed] [--clamp] [--report FILE.json] [--quiet]
//
// Fits one continuous trajectory to all inputs (fusion/fit/fit.h) and writes it sampled at the
// query times, in the first pose stream's clock and frame. This file only parses and delegates.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "fusion/calib/fuse_calibration.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_sanity.h"
#include "fusion/interp/time_grid.h"
#include "fusion/io/calibration_file.h"
#include "fusion/io/input_error.h"
#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"
#include "tools/cli_parse.h"
#include "tools/commands.h"

namespace dqpose::tools {
namespace {

struct FuseArgs {
  std::vector<std::string> poses, orientations, pose_noise, orientation_noise;
  std::string imu, at, out, imu_noise, extrinsic, time_offset, report;
  std::vector<std::string> calibration;
  std::string calibration_out;
  double rate_hz = 0.0;
  double gravity = 9.81;
  double knot_dt = 0.0;
  int order = 4;
  std::string coupling = "split", robust = "cauchy", solver = "banded", estimate = "biases,gravity";
  double smoothness = -1.0;
  bool quiet = false, clamp = false, imu_noise_fixed = false;
};

double positive(const std::optional<double>& v, const char* flag) {
  if (!v || !(*v > 0.0) || !std::isfinite(*v))
    throw CLI::ValidationError(std::string(flag) + ": values must be > 0");
  return *v;
}

/// Per-stream noise: none, one for all streams, or one per stream (in order).
std::vector<std::string> perStream(const std::vector<std::string>& given, std::size_t streams,
                                   const char* flag) {
  if (given.empty()) return std::vector<std::string>(streams);
  if (given.size() == 1) return std::vector<std::string>(streams, given[0]);
  if (given.size() != streams)
    throw CLI::ValidationError(std::string(flag) + " given " + std::to_string(given.size()) +
                               " times for " + std::to_string(streams) +
                               " streams (give it once for all, or once per stream)");
  return given;
}

void runFuse(const CLI::App& cmd, const FuseArgs& args) {
  if (cmd.count("--at") + cmd.count("--rate") != 1)
    throw CLI::ValidationError("give exactly one of --at FILE or --rate HZ");
  fusion::FitOptions options;
  options.order = args.order;
  if (cmd.count("--knot-dt")) options.knot_dt_s = args.knot_dt;
  options.coupling =
      args.coupling == "dq" ? fusion::Coupling::kDualQuaternion : fusion::Coupling::kSplit;
  options.robust = args.robust == "none"    ? fusion::RobustLoss::kNone
                   : args.robust == "huber" ? fusion::RobustLoss::kHuber
                                            : fusion::RobustLoss::kCauchy;
  options.solver = args.solver == "ceres" ? fusion::FitSolver::kCeres : fusion::FitSolver::kBanded;
  options.gravity_magnitude = args.gravity;
  if (cmd.count("--smoothness")) options.smoothness = args.smoothness;
  if (!args.imu_noise.empty()) {
    const auto v = parseOptionalNumberList(args.imu_noise, 4, "--imu-noise");
    for (const auto& x : v)
      if (x) positive(x, "--imu-noise");
    options.imu_noise = {v[0], v[1], v[2], v[3]};
  }
  if (args.imu_noise_fixed) {
    if (args.imu_noise.empty()) throw CLI::ValidationError("--imu-noise-fixed needs --imu-noise");
    options.inflate_imu_noise = false;
  }
  if (!args.extrinsic.empty()) {
    const auto v = parseOptionalNumberList(args.extrinsic, 7, "--extrinsic");
    for (const auto& x : v)
      if (!x || !std::isfinite(*x))
        throw CLI::ValidationError("--extrinsic: 7 numbers px,py,pz,qx,qy,qz,qw");
    options.marker_p_imu = Eigen::Vector3d(*v[0], *v[1], *v[2]);
    const Eigen::Vector4d q(*v[3], *v[4], *v[5], *v[6]);
    if (std::fabs(q.norm() - 1.0) > 0.1)
      throw CLI::ValidationError(
          "--extrinsic: the quaternion is not unit (norm outside [0.9, 1.1])");
    options.marker_R_imu = dq::quatFromCoeffs(Eigen::Vector4d(q.normalized()));
  }
  if (!args.time_offset.empty()) {
    std::int64_t ns = 0;
    if (fusion::text::parseSecondsToNs(fusion::text::trim(args.time_offset), ns) !=
        fusion::text::NumberStatus::kOk)
      throw CLI::ValidationError("--time-offset: '" + args.time_offset +
                                 "' is not a number of seconds");
    options.time_offset_ns = ns;
  }
  fusion::calib::FuseCalibrationRequest calibration_request{{},
                                                            args.calibration,
                                                            !args.time_offset.empty(),
                                                            !args.extrinsic.empty(),
                                                            !args.calibration_out.empty()};
  try {
    calibration_request.estimate = fusion::calib::parseEstimateList(args.estimate);
  } catch (const fusion::calib::UnknownEstimateItem& e) {
    throw CLI::ValidationError(e.what());
  }

  // Outputs are opened before any work: an unwritable -o or --report fails now, not after the
  // fit. Both are written completely before either appears under its name (no --report after a
  // failed fuse).
  fusion::OutputFile output(args.out, /*allow_stdout=*/true);
  std::optional<fusion::OutputFile> report;
  if (!args.report.empty()) {
    if (args.report == "-")
      throw CLI::ValidationError("--report: give a file name (standard output is for -o -)");
    report.emplace(args.report);
  }
  std::optional<fusion::OutputFile> calibration_out;
  if (!args.calibration_out.empty()) calibration_out.emplace(args.calibration_out);

  fusion::FitInputs inputs;
  const auto pose_noise = perStream(args.pose_noise, args.poses.size(), "--pose-noise");
  for (std::size_t k = 0; k < args.poses.size(); ++k) {
    fusion::PoseStream s;
    s.log = fusion::readPoseLog(args.poses[k]);
    printWarnings(s.log.warnings, args.quiet);
    if (!pose_noise[k].empty()) {
      const auto v = parseOptionalNumberList(pose_noise[k], 2, "--pose-noise");
      s.rotation_noise_rad = positive(v[0], "--pose-noise");
      s.translation_noise_m = positive(v[1], "--pose-noise");
    }
    inputs.streams.push_back(std::move(s));
  }
  const auto orientation_noise =
      perStream(args.orientation_noise, args.orientations.size(), "--orientation-noise");
  for (std::size_t k = 0; k < args.orientations.size(); ++k) {
    fusion::PoseStream s;
    s.log = fusion::readPoseLog(args.orientations[k]);
    printWarnings(s.log.warnings, args.quiet);
    s.rotation_only = true;
    if (!orientation_noise[k].empty())
      s.rotation_noise_rad =
          positive(parseOptionalNumberList(orientation_noise[k], 1, "--orientation-noise")[0],
                   "--orientation-noise");
    inputs.streams.push_back(std::move(s));
  }
  if (!args.imu.empty()) {
    inputs.imu = fusion::readImuLog(args.imu);
    printWarnings(inputs.imu->warnings, args.quiet);
  }
  const bool progress = !args.quiet && ::isatty(STDERR_FILENO) == 1;
  if (progress)
    options.progress = [](const std::string& line) {
      std::fprintf(stderr, "fuse: %s\n", line.c_str());
    };
  if (std::getenv("DQPOSE_FIT_DEBUG") != nullptr)
    options.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  // A bad --at file fails before any work; the query times are made and checked against the
  // fitted span (which an estimated time offset moves) after the calibration, before the fit.
  std::vector<std::int64_t> times;
  if (!args.at.empty()) times = fusion::readTimestamps(args.at);

  fusion::calib::FuseCalibration calibration =
      fusion::calib::prepareFuseCalibration(inputs, calibration_request, &options);
  printWarnings(calibration.warnings, args.quiet);
  if (!args.quiet) std::fputs(calibration.summary.c_str(), stderr);
  const fusion::TimeSpan span = fusion::fitSpan(inputs, options);
  if (args.at.empty()) times = fusion::timeGrid(span.begin_ns, span.end_ns, args.rate_hz);
  if (!args.clamp) fusion::checkQueryTimes(times, span, args.at);
  const fusion::FitResult result = fusion::calib::fitWithCalibration(inputs, options, &calibration);
  if (result.status != fusion::FitStatus::kOk)
    throw fusion::InputError("the solver failed: " + result.status_message);
  // Else no -o, --report or --calibration-out.
  fusion::requireConsistentFit(inputs, result,
                               fusion::calib::imuModelObservable(calibration.calibration));
  const fusion::PoseLog out = fusion::sampleTrajectory(result, times, args.clamp);
  fusion::writeTum(output, out);
  if (report) {
    report->write(
        fusion::calib::reportWithCalibration(fusion::formatFitReportJson(result), calibration));
    report->close();
  }
  if (calibration_out) {
    calibration_out->write(fusion::formatCalibrationYaml(calibration.calibration));
    calibration_out->close();
  }
  output.commit();
  if (report) report->commit();
  if (calibration_out) calibration_out->commit();
  if (!args.quiet) std::fputs(fusion::formatFitSummary(result).c_str(), stderr);
  printWarnings(result.warnings, args.quiet);
}

}  // namespace

void addFuseCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "fuse",
      "fit one continuous-time trajectory (cumulative B-spline, Ceres) to pose streams and an IMU");
  auto args = std::make_shared<FuseArgs>();
  cmd->add_option("--poses", args->poses,
                  "pose stream world_T_body (TUM, EuRoC CSV); repeatable; the first sets the "
                  "output clock and frame")
      ->required()
      ->type_name("FILE");
  cmd->add_option("--orientations", args->orientations,
                  "rotation-only stream (same world, body, clock); repeatable")
      ->type_name("FILE");
  cmd->add_option("--imu", args->imu, "IMU log t[ns], wx, wy, wz [rad/s], ax, ay, az [m/s^2]")
      ->type_name("FILE");
  CLI::Option* at = cmd->add_option("--at", args->at,
                                    "query times: first column of FILE (seconds, or any pose log)")
                        ->type_name("FILE");
  CLI::Option* rate = cmd->add_option("--rate", args->rate_hz,
                                      "query times every 1/HZ s over the fitted span (the union of "
                                      "the pose streams and the IMU's coverage)")
                          ->check(CLI::PositiveNumber)
                          ->type_name("HZ");
  at->excludes(rate);
  cmd->add_option("-o,--output", args->out,
                  "output TUM file, replaced atomically (a symlink: its target); a FIFO or device "
                  "is written straight through; '-': standard output")
      ->required()
      ->type_name("OUT");
  cmd->add_option(
         "--pose-noise", args->pose_noise,
         "discrete noise std per axis of --poses [rad,m]; once for all streams or once per stream; "
         "default: estimated from the data")
      ->type_name("ROT_RAD,TRANS_M");
  cmd->add_option("--orientation-noise", args->orientation_noise,
                  "noise std of --orientations [rad]; default: estimated")
      ->type_name("ROT_RAD");
  cmd->add_option(
         "--imu-noise", args->imu_noise,
         "continuous densities (Kalibr): acc [m/s^2/sqrt(Hz)], acc bias walk [m/s^3/sqrt(Hz)], "
         "gyro "
         "[rad/s/sqrt(Hz)], gyro bias walk [rad/s^2/sqrt(Hz)], the sensor's own (data sheet, "
         "Kalibr "
         "imu.yaml); an empty field is not given: white noise estimated, walks default 6e-3 / 4e-5")
      ->type_name("ACC,ACC_RW,GYR,GYR_RW");
  cmd->add_flag("--imu-noise-fixed", args->imu_noise_fixed,
                "weight the IMU with the given --imu-noise densities as they are (default: they "
                "are the white "
                "noise, and the model-error inflation on top is still chosen from the data)");
  cmd->add_flag(
      "--clamp", args->clamp,
      "clamp query times outside the fitted span to it (default: refuse them before fitting)");
  cmd->add_option("--gravity", args->gravity, "gravity magnitude [m/s^2]")
      ->check(CLI::PositiveNumber)
      ->type_name("MAG")
      ->capture_default_str();
  cmd->add_option("--knot-dt", args->knot_dt,
                  "knot spacing [s]; default: with IMU 10 ms (>= 4 IMU periods), without IMU the "
                  "pose period "
                  "clamped to [2.5, 50] ms")
      ->check(CLI::PositiveNumber)
      ->type_name("SECONDS");
  cmd->add_option("--order", args->order, "spline order K (C^(K-2))")
      ->check(CLI::Range(3, 6))
      ->type_name("K")
      ->capture_default_str();
  cmd->add_option("--coupling", args->coupling,
                  "split (R3 x SO3) or dq (coupled dual-quaternion spline)")
      ->check(CLI::IsMember({"split", "dq"}))
      ->type_name("MODE")
      ->capture_default_str();
  cmd->add_option("--robust", args->robust,
                  "robust loss on pose residuals (Cauchy scale 4 sigma, Huber 3 sigma)")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}))
      ->type_name("LOSS")
      ->capture_default_str();
  cmd->add_option(
         "--solver", args->solver,
         "banded: Levenberg-Marquardt on the banded normal equations, structure analysed once; "
         "ceres: ceres::Solve (SPARSE_NORMAL_CHOLESKY) every round; same objective and result")
      ->check(CLI::IsMember({"banded", "ceres"}))
      ->type_name("SOLVER")
      ->capture_default_str();
  cmd->add_option("--extrinsic", args->extrinsic,
                  "marker_T_imu: position [m], quaternion x,y,z,w (the IMU frame in the first "
                  "stream's body frame)")
      ->type_name("px,py,pz,qx,qy,qz,qw");
  cmd->add_option("--time-offset", args->time_offset, "t_imu = t_pose + S [s] (exact decimal)")
      ->type_name("SECONDS");
  cmd->add_option(
         "--estimate", args->estimate,
         "what to estimate: any of biases, gravity, imu-intrinsics (scale-misalignment M_g, M_a), "
         "time-offset, extrinsic (these two from nothing by the calibration initializer and held "
         "at its "
         "values in the fit, which refines only gravity and the biases, when listed); what the "
         "motion does not "
         "excite keeps its prior, with a warning; or none")
      ->type_name("LIST")
      ->capture_default_str();
  cmd->add_option("--smoothness", args->smoothness,
                  "lambda of lambda * integral |p''|^2 [s^3/m^2] and of |alpha|^2 [s^3/rad^2] (0: "
                  "off); default: "
                  "estimated (white-noise-acceleration prior, REML-type)")
      ->check(CLI::NonNegativeNumber)
      ->type_name("LAMBDA");
  cmd->add_option("--calibration", args->calibration,
                  "calibration YAML (dqpose's, Kalibr camchain T_cam_imu/timeshift_cam_imu or "
                  "imu.yaml noise, MoCap2GT): "
                  "the start, and the values of what --estimate does not list; repeatable (later "
                  "files override); "
                  "--time-offset, --extrinsic, --imu-noise override it")
      ->type_name("FILE.yaml");
  cmd->add_option("--calibration-out", args->calibration_out,
                  "write the calibration (estimates, observability, standard deviations) as dqpose "
                  "calibration YAML")
      ->type_name("FILE.yaml");
  cmd->add_option(
         "--report", args->report,
         "write a JSON report (iterations, costs, noise, biases, gravity, calibration, runtime)")
      ->type_name("FILE.json");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or summary on standard error");
  cmd->callback([cmd, args] { runFuse(*cmd, *args); });
}

}  // namespace dqpose::tools
