// `dqpose interp` throughput: output poses per second of every method of dq::PoseInterpolator
// on a 100k-keyframe log, with baselines in the same run, and the cost of building each curve
// (for the B-spline: the interpolating control-point solve at 100k keyframes).
//
//   build/bin/bench_interp [--benchmark_filter=Evaluate]
//
// Log: 100,000 keyframes at ~100 Hz (times jittered by up to +-1 % of the step, so the knot
// vector is non-uniform), smooth motion (~1 rad/s, ~1 m/s), every other quaternion sign
// flipped. Queries: 300,000 increasing times spread over the span (a 300 Hz camera), so each
// segment sees ~3 queries. Items = output poses.
// Baselines: "Baseline/EigenSlerp+upper_bound" is what research code usually does per query
// (std::upper_bound on the key times, Eigen's Quaternion::slerp, linear position);
// "Baseline/copy" writes the nearest key (the memory-traffic floor of producing a pose).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dq/pose_interpolator.h"
#include "fusion/interp/interp.h"
#include "fusion/io/pose_log.h"

using namespace dqpose;

namespace {

using dq::InterpolationMethod;
using dq::PoseCoupling;

constexpr int kKeys = 100000;
constexpr int kQueries = 300000;

struct Data {
  std::vector<double> t;
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  std::vector<double> queries;         // increasing
  std::vector<double> shuffled;        // the same, random order
  fusion::PoseLog log;                 // the same keyframes in ns from an epoch origin
  std::vector<std::int64_t> query_ns;  // the queries in ns

  Data() {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> jitter(-0.01, 0.01);
    log.path = "bench";
    const std::int64_t origin = 1403636580838555648;
    for (int i = 0; i < kKeys; ++i) {
      const double ti = 0.01 * (i + jitter(rng));
      const Eigen::Vector3d phi(std::sin(1.1 * ti) + 0.3 * ti, 0.8 * std::cos(0.7 * ti),
                                0.5 * std::sin(1.9 * ti));
      Eigen::Quaterniond qi = dq::quatExp(phi);
      if (i % 2 == 1) qi = dq::negated(qi);
      t.push_back(ti);
      q.push_back(qi);
      p.emplace_back(std::sin(0.9 * ti), std::cos(1.3 * ti) - 1.0,
                     0.4 * std::sin(0.1 * ti) + 0.2 * std::sin(2.3 * ti));
      log.t_ns.push_back(origin + static_cast<std::int64_t>(std::llround(ti * 1e9)));
      log.rotation.push_back(qi);
      log.position.push_back(p.back());
    }
    for (int k = 0; k < kQueries; ++k) {
      queries.push_back(t.front() + (t.back() - t.front()) * (k + 0.5) / kQueries);
      query_ns.push_back(log.t_ns.front() +
                         (log.t_ns.back() - log.t_ns.front()) * (k + 1) / (kQueries + 1));
    }
    shuffled = queries;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
  }
};

const Data& data() {
  static const Data d;
  return d;
}

dq::PoseInterpolatorOptions options(InterpolationMethod m, int order = 4,
                                    PoseCoupling c = PoseCoupling::kSplit) {
  dq::PoseInterpolatorOptions o;
  o.method = m;
  o.order = order;
  o.coupling = c;
  return o;
}

void BM_Evaluate(benchmark::State& state, dq::PoseInterpolatorOptions o, int derivatives,
                 bool shuffled) {
  const Data& d = data();
  const dq::PoseInterpolator<double> f(d.t, d.q, d.p, o);
  const std::vector<double>& queries = shuffled ? d.shuffled : d.queries;
  std::vector<dq::InterpolatedPose<double>> out(queries.size());
  for (auto _ : state) {
    if (shuffled) {
      for (std::size_t k = 0; k < queries.size(); ++k) out[k] = f.evaluate(queries[k], derivatives);
    } else {
      f.evaluate(queries, out, derivatives);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(queries.size()));
}

void BM_BaselineEigenSlerp(benchmark::State& state) {
  const Data& d = data();
  std::vector<Eigen::Quaterniond> rot(d.queries.size());
  std::vector<Eigen::Vector3d> pos(d.queries.size());
  for (auto _ : state) {
    for (std::size_t k = 0; k < d.queries.size(); ++k) {
      const double x = d.queries[k];
      const std::size_t i = std::min<std::size_t>(
          static_cast<std::size_t>(std::upper_bound(d.t.begin(), d.t.end(), x) - d.t.begin()) - 1,
          d.t.size() - 2);
      const double u = (x - d.t[i]) / (d.t[i + 1] - d.t[i]);
      rot[k] = d.q[i].slerp(u, d.q[i + 1]);
      pos[k] = (1 - u) * d.p[i] + u * d.p[i + 1];
    }
    benchmark::DoNotOptimize(rot.data());
    benchmark::DoNotOptimize(pos.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(d.queries.size()));
}

void BM_BaselineCopy(benchmark::State& state) {
  const Data& d = data();
  std::vector<dq::InterpolatedPose<double>> out(d.queries.size());
  for (auto _ : state) {
    std::size_t i = 0;
    for (std::size_t k = 0; k < d.queries.size(); ++k) {
      while (i + 1 < d.t.size() && d.t[i + 1] <= d.queries[k]) ++i;
      out[k].rotation = d.q[i];
      out[k].position = d.p[i];
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(d.queries.size()));
}

void BM_Build(benchmark::State& state, dq::PoseInterpolatorOptions o) {
  const Data& d = data();
  for (auto _ : state) {
    dq::PoseInterpolator<double> f(d.t, d.q, d.p, o);
    benchmark::DoNotOptimize(&f);
    if (o.method == InterpolationMethod::kBSpline) {
      state.counters["newton_iterations"] = f.solveReport().iterations;
      state.counters["max_rot_residual"] = f.solveReport().max_rotation_error;
    }
  }
  state.counters["keyframes"] = kKeys;
}

/// fusion::interpolateLog end to end (int64 ns in and out, build + evaluate), as `dqpose interp`
/// runs it between reading and writing.
void BM_InterpolateLog(benchmark::State& state, dq::PoseInterpolatorOptions o) {
  const Data& d = data();
  fusion::InterpOptions io;
  io.curve = o;
  for (auto _ : state) {
    fusion::PoseLog out = fusion::interpolateLog(d.log, d.query_ns, io);
    benchmark::DoNotOptimize(out.position.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(d.query_ns.size()));
}

void registerAll() {
  struct Config {
    const char* name;
    dq::PoseInterpolatorOptions o;
  };
  const std::vector<Config> configs = {
      {"nlerp", options(InterpolationMethod::kNlerp)},
      {"slerp", options(InterpolationMethod::kSlerp)},
      {"sclerp", options(InterpolationMethod::kSclerp)},
      {"dlb", options(InterpolationMethod::kDlb)},
      {"squad", options(InterpolationMethod::kSquad)},
      {"bezier", options(InterpolationMethod::kBezier)},
      {"bspline/split/K4", options(InterpolationMethod::kBSpline, 4)},
      {"bspline/split/K6", options(InterpolationMethod::kBSpline, 6)},
      {"bspline/dq/K4", options(InterpolationMethod::kBSpline, 4, PoseCoupling::kDualQuaternion)},
  };
  benchmark::RegisterBenchmark("Baseline/EigenSlerp+upper_bound", BM_BaselineEigenSlerp)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Baseline/copy-nearest-key", BM_BaselineCopy)
      ->Unit(benchmark::kMillisecond);
  for (const Config& c : configs) {
    benchmark::RegisterBenchmark((std::string("Evaluate/") + c.name).c_str(), BM_Evaluate, c.o, 0,
                                 false)
        ->Unit(benchmark::kMillisecond);
  }
  for (const Config& c : configs) {
    benchmark::RegisterBenchmark((std::string("Evaluate+velocities/") + c.name).c_str(),
                                 BM_Evaluate, c.o, 1, false)
        ->Unit(benchmark::kMillisecond);
  }
  for (const char* n : {"slerp", "bspline/split/K4"}) {
    for (const Config& c : configs) {
      if (std::string(c.name) != n) continue;
      benchmark::RegisterBenchmark((std::string("Evaluate/random-order/") + c.name).c_str(),
                                   BM_Evaluate, c.o, 0, true)
          ->Unit(benchmark::kMillisecond);
    }
  }
  for (const Config& c : configs) {
    benchmark::RegisterBenchmark((std::string("Build/") + c.name).c_str(), BM_Build, c.o)
        ->Unit(benchmark::kMillisecond);
  }
  for (const Config& c : configs) {
    if (std::string(c.name) != "slerp" && std::string(c.name) != "bspline/split/K4") continue;
    benchmark::RegisterBenchmark((std::string("InterpolateLog/") + c.name).c_str(),
                                 BM_InterpolateLog, c.o)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  registerAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
