// dqpose plot [LOG ...] [--raw FILE ...] [--ref REF] [--errors FILE.csv ...] -o OUT.png|.svg|.pdf
//             [--start S] [--end S] [--max-dt S] [--delta S] [--align none|se3|sim3]
//             [--title TEXT] [--width PX] [--height PX] [--log-errors] [--quiet]
//
// Figures of pose logs: position per axis, rotation angle and axis, angular velocity (analytic
// from the interpolating B-spline through a LOG, finite differences for --raw streams and the
// reference), a top view, and the errors of every LOG and --raw stream against --ref over time
// (fusion::evaluate, as `dqpose eval`), or from `dqpose eval --errors` tables, with gaps shaded.
// The data are prepared by render/plot/plot_data.h and drawn by gnuplot (render/plot/figure.h);
// this file only parses and delegates.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "fusion/eval/eval.h"
#include "fusion/eval/pose_errors.h"
#include "fusion/io/pose_log.h"
#include "render/plot/figure.h"
#include "render/plot/plot_data.h"
#include "tools/cli_parse.h"
#include "tools/commands.h"

namespace dqpose::tools {
namespace {

struct PlotArgs {
  std::vector<std::string> logs, raw, errors;
  std::string ref, out, start, end, title;
  std::string max_dt = "0.001";
  std::string delta = "1";
  std::string align = "none";
  int width = 1800;
  int height = 0;
  bool log_errors = false;
  bool quiet = false;
};

/// Legend labels: each file's name without its extension, made unique with " (2)", " (3)" ...
class Labels {
 public:
  std::string operator()(const std::string& path) {
    const std::string stem = std::filesystem::path(path).stem().string();
    std::string label = stem;
    for (int k = 2; !used_.insert(label).second; ++k) label = stem + " (" + std::to_string(k) + ")";
    return label;
  }

 private:
  std::set<std::string> used_;
};

void runPlot(const PlotArgs& args) {
  if (args.logs.empty() && args.raw.empty() && args.ref.empty() && args.errors.empty()) {
    throw CLI::ValidationError(
        "nothing to plot: give pose logs (LOG, --raw, --ref) or --errors tables");
  }
  if (!render::plot::imageFormatFromPath(args.out)) {
    throw CLI::ValidationError("-o " + args.out + ": the plot is written as .png, .svg or .pdf");
  }
  render::plot::requireGnuplot();  // fail before reading anything

  Labels labels;
  render::plot::FigureInputs inputs;
  for (const std::string& path : args.logs)
    inputs.curves.push_back({labels(path), fusion::readPoseLog(path)});
  for (const std::string& path : args.raw)
    inputs.raw.push_back({labels(path), fusion::readPoseLog(path)});
  if (!args.ref.empty())
    inputs.reference = render::plot::LabelledLog{labels(args.ref), fusion::readPoseLog(args.ref)};
  for (const std::string& path : args.errors)
    inputs.errors.push_back({labels(path), fusion::readPoseErrorsCsv(path)});
  inputs.eval.alignment = fusion::parseAlignment(args.align).value_or(fusion::Alignment::kNone);
  inputs.eval.max_dt_ns = secondsToNs(args.max_dt);
  inputs.eval.rpe_delta_ns = secondsToNs(args.delta);
  if (!args.start.empty()) inputs.start_ns = secondsToNs(args.start);
  if (!args.end.empty()) inputs.end_ns = secondsToNs(args.end);

  const render::plot::FigureData figure = render::plot::prepareFigure(inputs);
  if (!args.quiet) {
    for (const std::string& w : figure.warnings)
      std::fprintf(stderr, "dqpose: warning: %s\n", w.c_str());
  }
  render::plot::FigureOptions options;
  options.width_px = args.width;
  options.height_px = args.height;
  options.title = args.title;
  options.log_errors = args.log_errors;
  render::plot::drawFigure(figure, options, args.out);
}

}  // namespace

void addPlotCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("plot",
                                     "draw pose logs (position, rotation angle and axis, angular "
                                     "velocity, top view) and their errors over time "
                                     "(gnuplot)");
  auto args = std::make_shared<PlotArgs>();
  cmd->add_option("LOG", args->logs,
                  "trajectories (TUM, EuRoC CSV): interpolated or fused; drawn as lines, angular "
                  "velocity analytic "
                  "from the interpolating cubic B-spline through their poses")
      ->type_name("FILE");
  cmd->add_option("--raw", args->raw,
                  "measured pose stream (repeatable): drawn as points, angular velocity by finite "
                  "differences")
      ->type_name("FILE");
  cmd->add_option("--ref", args->ref,
                  "reference poses: drawn as a grey line; every LOG and --raw stream is scored "
                  "against it (APE, RPE "
                  "as dqpose eval)")
      ->type_name("FILE");
  cmd->add_option("--errors", args->errors,
                  "per-pose errors written by dqpose eval --errors (repeatable)")
      ->type_name("FILE.csv");
  cmd->add_option("-o,--output", args->out, "the figure: .png, .svg or .pdf (written atomically)")
      ->required()
      ->type_name("OUT");
  cmd->add_option("--start", args->start,
                  "first time shown [s] on the logs' clock (default: everything)")
      ->type_name("SECONDS")
      ->check(secondsValidator(SecondsRange::kAny));
  cmd->add_option("--end", args->end,
                  "last time shown [s] on the logs' clock (default: everything)")
      ->type_name("SECONDS")
      ->check(secondsValidator(SecondsRange::kAny));
  cmd->add_option("--max-dt", args->max_dt, "errors: largest |t_est - t_ref| of a matched pair [s]")
      ->type_name("SECONDS")
      ->check(secondsValidator(SecondsRange::kNonNegative))
      ->capture_default_str();
  cmd->add_option("--delta", args->delta, "errors: RPE interval [s]")
      ->type_name("SECONDS")
      ->check(secondsValidator(SecondsRange::kPositive))
      ->capture_default_str();
  cmd->add_option("--align", args->align,
                  "errors: map each log onto --ref first (Umeyama): none, se3 or sim3")
      ->check(CLI::IsMember({"none", "se3", "sim3"}))
      ->type_name("METHOD")
      ->capture_default_str();
  cmd->add_option("--title", args->title, "a title above the legend")->type_name("TEXT");
  cmd->add_option("--width", args->width, "figure width [px] (PDF: points)")
      ->check(CLI::Range(400, 20000))
      ->type_name("PX")
      ->capture_default_str();
  cmd->add_option("--height", args->height,
                  "figure height [px] (PDF: points; default: 340 per row of panels)")
      ->check(CLI::Range(200, 20000))
      ->type_name("PX");
  cmd->add_flag("--log-errors", args->log_errors, "logarithmic error axes");
  cmd->add_flag("-q,--quiet", args->quiet, "no warnings on standard error");
  cmd->callback([args] { runPlot(*args); });
}

}  // namespace dqpose::tools
