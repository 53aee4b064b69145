// dqpose interp POSES (--at FILE | --rate HZ) --method M [-o OUT] [--order K] [--coupling split|dq]
//               [--clamp] [--format F] [--times FILE | --poses-rate HZ] [--quiet]
//
// Resamples a pose log at query times (DESIGN.md "The dqpose command line"): one TUM row per
// query time, in the order given, timestamps exactly the query times. The methods and their
// conventions are in dq/pose_interpolator.h, the time handling in fusion/interp/interp.h. This file
// only parses and delegates.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "fusion/interp/interp.h"
#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "tools/cli_parse.h"
#include "tools/commands.h"

namespace dqpose::tools {
namespace {

struct InterpArgs {
  std::string poses;
  std::string at;
  double rate_hz = 0.0;
  std::string method;
  std::string out;
  int order = 4;
  std::string coupling = "split";
  bool clamp = false;
  std::string format = "auto";
  std::string times;
  double poses_rate_hz = 0.0;
  bool quiet = false;
};

void runInterp(const CLI::App& cmd, const InterpArgs& args) {
  if (cmd.count("--at") + cmd.count("--rate") != 1) {
    throw CLI::ValidationError("give exactly one of --at FILE or --rate HZ");
  }
  const dq::PoseInterpolatorOptions curve =
      curveOptions(cmd, args.method, args.order, args.coupling);

  const auto start = std::chrono::steady_clock::now();
  // Opened first: an unwritable -o fails before any work ("-" and no -o: standard output).
  fusion::OutputFile output(args.out.empty() ? std::string("-") : args.out, /*allow_stdout=*/true);
  fusion::PoseReadOptions read;
  read.format = fusion::parsePoseFormat(args.format).value_or(fusion::PoseFormat::kAuto);
  if (!args.times.empty()) read.kitti_times_path = args.times;
  if (args.poses_rate_hz > 0.0) read.kitti_rate_hz = args.poses_rate_hz;
  const fusion::PoseLog log = fusion::readPoseLog(args.poses, read);
  printWarnings(log.warnings, args.quiet);
  const std::vector<std::int64_t> queries =
      args.at.empty() ? fusion::spanGrid(log, args.rate_hz) : fusion::readTimestamps(args.at);

  fusion::InterpOptions options;
  options.curve = curve;
  options.clamp = args.clamp;
  const fusion::PoseLog result = fusion::interpolateLog(log, queries, options, args.at);

  fusion::writeTum(output, result);
  output.commit();
  if (!args.quiet && ::isatty(STDERR_FILENO) == 1) {
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "interp: %zu poses from %zu keyframes (%s) in %.3f s\n", result.size(),
                 log.size(), args.method.c_str(), seconds);
  }
}

}  // namespace

void addInterpCommand(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("interp", "resample a pose log at given times (--at) or a rate (--rate)");
  auto args = std::make_shared<InterpArgs>();
  cmd->add_option("POSES", args->poses, "pose log to resample (TUM, EuRoC CSV or KITTI)")
      ->required()
      ->type_name("FILE");
  CLI::Option* at =
      cmd->add_option("--at", args->at,
                      "query times: the first column of FILE (a list of seconds, or any pose log "
                      "in its own time unit), in the order given")
          ->type_name("FILE");
  CLI::Option* rate =
      addNumberOption(*cmd, "--rate", &args->rate_hz,
                      "query times every 1/HZ s over the log's span", NumberRule::kPositive)
          ->type_name("HZ");
  at->excludes(rate);
  const std::vector<std::string> methods = interpolationMethodNames();
  cmd->add_option(
         "--method", args->method,
         "nlerp, slerp, sclerp, dlb, squad, bezier or bspline (see dq/pose_interpolator.h)")
      ->required()
      ->check(CLI::IsMember(methods))
      ->type_name("METHOD");
  cmd->add_option("-o,--output", args->out,
                  "output TUM file, replaced atomically (a symlink: its target); a FIFO or device "
                  "is written "
                  "straight through; '-': standard output (the default)")
      ->type_name("OUT");
  addBsplineOptions(*cmd, &args->order, &args->coupling);
  cmd->add_flag("--clamp", args->clamp,
                "clamp query times outside the log's span to it (default: refuse them)");
  cmd->add_option("--format", args->format, "format of POSES: auto, tum, euroc, kitti")
      ->check(CLI::IsMember({"auto", "tum", "euroc", "kitti"}))
      ->type_name("FORMAT")
      ->capture_default_str();
  CLI::Option* times =
      cmd->add_option("--times", args->times, "KITTI POSES: file of timestamps [s], one per pose")
          ->type_name("FILE");
  CLI::Option* poses_rate =
      addNumberOption(*cmd, "--poses-rate", &args->poses_rate_hz,
                      "KITTI POSES: pose rate [Hz] (t_k = k / rate)", NumberRule::kPositive)
          ->type_name("HZ");
  times->excludes(poses_rate);
  cmd->add_flag("-q,--quiet", args->quiet, "no summary on standard error");
  cmd->callback([cmd, args] { runInterp(*cmd, *args); });
}

}  // namespace dqpose::tools
