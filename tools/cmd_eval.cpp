// dqpose eval --ref FILE --est FILE [--align none|se3|sim3] [--max-dt S] [--delta S] [--json]
//             [--errors FILE.csv] [--ref-format F] [--est-format F] [--ref-times FILE]
//             [--est-times FILE] [--ref-rate HZ] [--est-rate HZ]
//
// Absolute pose error (APE) and relative pose error (RPE, over --delta seconds) of an
// estimate against a reference, on timestamps matched within --max-dt seconds; definitions
// (the same as evo's) in fusion/eval/eval.h. This file only parses and delegates.
//
// --json prints one object with these keys (stable; times in seconds, lengths in metres,
// angles in degrees; statistics of an empty set are null):
//   ref                {path, poses}
//   est                {path, poses}
//   max_dt_s           association tolerance
//   matched            number of matched (ref, est) pairs
//   max_abs_dt_s       largest |t_est - t_ref| among them
//   alignment          {method: "none"|"se3"|"sim3", rotation_xyzw: [4], translation_m: [3], scale}
//                      the similarity mapping est onto ref: p_ref ~= scale * R p_est + t
//   ape                {translation_m: STATS, rotation_deg: STATS}
//   rpe                {delta_s, all_pairs, pairs, translation_m: STATS, rotation_deg: STATS}
//   STATS              {count, rmse, mean, median, std, min, max, sse}
//
// --errors FILE.csv writes the per-pose errors (one row per matched pose; columns in
// fusion/eval/pose_errors.h), atomically, before the statistics are printed.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "fusion/eval/eval.h"
#include "fusion/eval/pose_errors.h"
#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"
#include "tools/cli_parse.h"
#include "tools/commands.h"

namespace dqpose::tools {
namespace {

struct EvalArgs {
  std::string ref, est;
  std::string align = "none";
  std::string max_dt = "0.001";
  std::string delta = "1";
  bool json = false;
  std::string errors;
  std::string ref_format = "auto", est_format = "auto";
  std::string ref_times, est_times;
  double ref_rate = 0.0, est_rate = 0.0;
};

fusion::PoseReadOptions readOptions(const std::string& format, const std::string& times,
                                    double rate) {
  fusion::PoseReadOptions options;
  options.format = fusion::parsePoseFormat(format).value_or(fusion::PoseFormat::kAuto);
  if (!times.empty()) options.kitti_times_path = times;
  if (rate > 0.0) options.kitti_rate_hz = rate;
  return options;
}

/// Statistics that overflowed are an error, never printed as inf with exit 0.
void checkFinite(const fusion::ErrorStats& stats, const char* what) {
  if (stats.count == 0) return;
  for (double v : {stats.rmse, stats.mean, stats.max, stats.sse}) {
    if (!std::isfinite(v)) {
      throw std::runtime_error(std::string("eval: the ") + what + " errors are not finite (RMSE " +
                               fusion::text::messageNumber(stats.rmse) +
                               "): the logs are too far apart to compare");
    }
  }
}

void runEval(const EvalArgs& args) {
  fusion::OutputFile output(
      "-", /*allow_stdout=*/true);  // a closed standard output fails before the work
  std::optional<fusion::OutputFile>
      errors;  // --errors: opened now, so an unwritable name fails before the work
  if (!args.errors.empty()) errors.emplace(args.errors);
  const fusion::PoseLog ref =
      fusion::readPoseLog(args.ref, readOptions(args.ref_format, args.ref_times, args.ref_rate));
  printWarnings(ref.warnings, false);
  const fusion::PoseLog est =
      fusion::readPoseLog(args.est, readOptions(args.est_format, args.est_times, args.est_rate));
  printWarnings(est.warnings, false);
  fusion::EvalOptions options;
  options.alignment = fusion::parseAlignment(args.align).value_or(fusion::Alignment::kNone);
  options.max_dt_ns = secondsToNs(args.max_dt);
  options.rpe_delta_ns = secondsToNs(args.delta);
  const fusion::EvalResult result = fusion::evaluate(ref, est, options);
  checkFinite(result.ape_translation, "APE translation");
  checkFinite(result.ape_rotation, "APE rotation");
  checkFinite(result.rpe_translation, "RPE translation");
  checkFinite(result.rpe_rotation, "RPE rotation");
  if (errors) {
    fusion::writePoseErrorsCsv(*errors, fusion::poseErrors(result, ref));
    errors->commit();
  }
  output.write(args.json ? fusion::formatEvalJson(result) : fusion::formatEvalTable(result));
  output.commit();
}

}  // namespace

void addEvalCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("eval",
                                     "absolute (APE) and relative (RPE) pose error of an estimate "
                                     "against a reference (evo definitions)");
  auto args = std::make_shared<EvalArgs>();
  const auto formats = CLI::IsMember({"auto", "tum", "euroc", "kitti"});
  cmd->add_option("--ref", args->ref, "reference pose log (TUM, EuRoC CSV or KITTI)")
      ->required()
      ->type_name("FILE");
  cmd->add_option("--est", args->est, "estimated pose log (TUM, EuRoC CSV or KITTI)")
      ->required()
      ->type_name("FILE");
  cmd->add_option("--align", args->align,
                  "map est onto ref before measuring (Umeyama): none, se3 or sim3")
      ->check(CLI::IsMember({"none", "se3", "sim3"}))
      ->type_name("METHOD")
      ->capture_default_str();
  cmd->add_option("--max-dt", args->max_dt, "largest |t_est - t_ref| of a matched pair [s]")
      ->check(secondsValidator(SecondsRange::kNonNegative))
      ->type_name("SECONDS")
      ->capture_default_str();
  cmd->add_option(
         "--delta", args->delta,
         "RPE interval [s] (evo counts frames: at a constant rate r, evo's --delta is this * r)")
      ->check(secondsValidator(SecondsRange::kPositive))
      ->type_name("SECONDS")
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "print one JSON object instead of the table");
  cmd->add_option("--errors", args->errors,
                  "also write the per-pose errors as CSV: t_s, APE translation [m] and rotation "
                  "[deg], the RPE "
                  "pair's end time [s] and its translation [m] and rotation [deg] (dqpose plot "
                  "--errors draws it)")
      ->type_name("FILE.csv");
  cmd->add_option("--ref-format", args->ref_format, "format of --ref: auto, tum, euroc, kitti")
      ->check(formats)
      ->type_name("FORMAT")
      ->capture_default_str();
  cmd->add_option("--est-format", args->est_format, "format of --est: auto, tum, euroc, kitti")
      ->check(formats)
      ->type_name("FORMAT")
      ->capture_default_str();
  cmd->add_option("--ref-times", args->ref_times,
                  "KITTI --ref: file of timestamps [s], one per pose")
      ->type_name("FILE");
  cmd->add_option("--est-times", args->est_times,
                  "KITTI --est: file of timestamps [s], one per pose")
      ->type_name("FILE");
  addNumberOption(*cmd, "--ref-rate", &args->ref_rate,
                  "KITTI --ref: pose rate [Hz] (t_k = k / rate)", NumberRule::kPositive)
      ->type_name("HZ");
  addNumberOption(*cmd, "--est-rate", &args->est_rate,
                  "KITTI --est: pose rate [Hz] (t_k = k / rate)", NumberRule::kPositive)
      ->type_name("HZ");
  cmd->callback([args] { runEval(*args); });
}

}  // namespace dqpose::tools
