// The "interpolation only" accuracy baseline on real data (rerunnable; prints a table):
// the 300 Hz MoCap2GT recording (tests/data/mocap2gt/real/mocap_data.txt) thinned to 30 Hz
// (rows 0, 10, 20, ... as keyframes), resampled back at the held-out rows (the other 9 of
// every 10, i.e. 270 of every 300 samples per second, inside the keyframes' span) with every
// method of `dqpose interp`, scored with fusion::evaluate (APE, no alignment: the numbers
// `dqpose eval --ref HELD_OUT --est RESAMPLED` prints).
//
//   build/bin/bench_interp_accuracy [MOCAP_FILE] [--step N]
//
// Other arguments (e.g. the --benchmark_* flags tools/dev.sh passes to every bench_*) are ignored.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "fusion/eval/eval.h"
#include "fusion/interp/interp.h"
#include "fusion/io/pose_log.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

struct Row {
  std::string name;
  dq::PoseInterpolatorOptions options;
};

dq::PoseInterpolatorOptions options(dq::InterpolationMethod m, int order = 4,
                                    dq::PoseCoupling c = dq::PoseCoupling::kSplit) {
  dq::PoseInterpolatorOptions o;
  o.method = m;
  o.order = order;
  o.coupling = c;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = test::sourceDir() + "/tests/data/mocap2gt/real/mocap_data.txt";
  int step = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--step" && i + 1 < argc) {
      step = std::atoi(argv[++i]);
    } else if (a.rfind("--", 0) != 0) {
      path = a;
    }
  }
  if (step < 2) {
    std::fprintf(stderr, "--step must be >= 2\n");
    return 2;
  }
  try {
    using dq::InterpolationMethod;
    const fusion::PoseLog all = fusion::readPoseLog(path);
    fusion::PoseLog keys, held_out;
    keys.path = "keys";
    held_out.path = "held-out";
    const std::size_t last_key =
        (all.size() - 1) / static_cast<std::size_t>(step) * static_cast<std::size_t>(step);
    for (std::size_t i = 0; i <= last_key; ++i) {
      fusion::PoseLog& dst = i % static_cast<std::size_t>(step) == 0 ? keys : held_out;
      dst.t_ns.push_back(all.t_ns[i]);
      dst.rotation.push_back(all.rotation[i]);
      dst.position.push_back(all.position[i]);
    }
    const double span = fusion::secondsSince(keys.t_ns.back(), keys.t_ns.front());
    std::printf(
        "%s\n%zu poses; keyframes every %d rows: %zu (%.1f Hz), held out: %zu, span %.2f s\n\n",
        path.c_str(), all.size(), step, keys.size(), (keys.size() - 1) / span, held_out.size(),
        span);

    std::vector<Row> rows = {
        {"nlerp", options(InterpolationMethod::kNlerp)},
        {"slerp", options(InterpolationMethod::kSlerp)},
        {"sclerp", options(InterpolationMethod::kSclerp)},
        {"dlb", options(InterpolationMethod::kDlb)},
        {"squad", options(InterpolationMethod::kSquad)},
        {"bezier", options(InterpolationMethod::kBezier)},
    };
    for (int k = 2; k <= 8; ++k) {
      rows.push_back(
          {"bspline K" + std::to_string(k) + " split", options(InterpolationMethod::kBSpline, k)});
    }
    for (int k : {3, 4, 5, 6}) {
      rows.push_back(
          {"bspline K" + std::to_string(k) + " dq",
           options(InterpolationMethod::kBSpline, k, dq::PoseCoupling::kDualQuaternion)});
    }

    std::printf("%-20s %12s %12s %12s %12s %10s\n", "method", "pos RMSE mm", "pos max mm",
                "rot RMSE deg", "rot max deg", "time ms");
    for (const Row& r : rows) {
      fusion::InterpOptions io;
      io.curve = r.options;
      const auto start = std::chrono::steady_clock::now();
      const fusion::PoseLog est = fusion::interpolateLog(keys, held_out.t_ns, io);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      const fusion::EvalResult e = fusion::evaluate(held_out, est);
      if (e.matches.size() != held_out.size()) {
        std::fprintf(stderr, "%s: only %zu of %zu samples matched\n", r.name.c_str(),
                     e.matches.size(), held_out.size());
        return 1;
      }
      std::printf("%-20s %12.4f %12.4f %12.5f %12.5f %10.1f\n", r.name.c_str(),
                  1e3 * e.ape_translation.rmse, 1e3 * e.ape_translation.max, e.ape_rotation.rmse,
                  e.ape_rotation.max, ms);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
