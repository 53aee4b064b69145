// Rotation interpolation benchmarks, with Eigen's Quaternion::slerp as the baseline measured in
// the same run. Prints first the SLERP accuracy table (max rotation-angle error in eps against a
// long double reference, per decade of the angle between the inputs, ours and Eigen's), then the
// benchmarks, then every benchmark's time as a ratio to Eigen's slerp on the same inputs.
//
// Inputs are precomputed arrays of 1024 cases (random unit quaternions, random t in [0, 1]); each
// iteration takes the next case so the work cannot be hoisted, and every result goes through
// benchmark::DoNotOptimize. Two input sets: "uniform" (independent uniform rotations, angles up
// to pi) and "small" (theta <= 0.3 rad, as between consecutive poses of a log).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "dq/average.h"
#include "dq/bezier.h"
#include "dq/nlerp.h"
#include "dq/slerp.h"
#include "dq/squad.h"
#include "support/rotation_reference.h"

using namespace dqpose;

namespace {

using Qd = Eigen::Quaterniond;
constexpr std::size_t kCases = 1024;
constexpr std::size_t kMask = kCases - 1;

struct Pair {
  Qd a, b;
  double t;
};

Eigen::Vector3d randomUnitVector(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v / v.norm();
}

Qd step(const Qd& q, double angle, std::mt19937_64& rng) {
  Qd r = q * dq::quatExp(Eigen::Vector3d(angle * randomUnitVector(rng)));
  r.coeffs() /= r.coeffs().norm();
  return r;
}

// max_angle < 0: independent uniform rotations.
const std::vector<Pair>& pairs(double max_angle) {
  static std::map<double, std::vector<Pair>> cache;
  std::vector<Pair>& out = cache[max_angle];
  if (!out.empty()) return out;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < kCases; ++i) {
    const Qd a = test::randomUnitQuat(rng);
    Qd b = max_angle < 0 ? test::randomUnitQuat(rng) : step(a, max_angle * u(rng), rng);
    if (u(rng) < 0.5) b = dq::negated(b);
    out.push_back({a, b, u(rng)});
  }
  return out;
}

double maxAngle(const benchmark::State& state) { return state.range(0) == 0 ? -1.0 : 0.3; }

void setLabel(benchmark::State& state) {
  state.SetLabel(state.range(0) == 0 ? "uniform" : "small");
}

void BM_EigenSlerp(benchmark::State& state) {
  const std::vector<Pair>& p = pairs(maxAngle(state));
  std::size_t i = 0;
  for (auto _ : state) {
    const Pair& c = p[i++ & kMask];
    Qd r = c.a.slerp(c.t, c.b);
    benchmark::DoNotOptimize(r);
  }
  setLabel(state);
}

void BM_Slerp(benchmark::State& state) {
  const std::vector<Pair>& p = pairs(maxAngle(state));
  std::size_t i = 0;
  for (auto _ : state) {
    const Pair& c = p[i++ & kMask];
    Qd r = dq::slerp(c.a, c.b, c.t);
    benchmark::DoNotOptimize(r);
  }
  setLabel(state);
}

void BM_ExpLogSlerp(benchmark::State& state) {  // q0 (q0^-1 q1)^t with dq::quatPow, for reference
  const std::vector<Pair>& p = pairs(maxAngle(state));
  std::size_t i = 0;
  for (auto _ : state) {
    const Pair& c = p[i++ & kMask];
    Qd r = c.a * dq::quatPow(Qd(c.a.conjugate() * c.b), c.t);
    benchmark::DoNotOptimize(r);
  }
  setLabel(state);
}

void BM_Nlerp(benchmark::State& state) {
  const std::vector<Pair>& p = pairs(maxAngle(state));
  std::size_t i = 0;
  for (auto _ : state) {
    const Pair& c = p[i++ & kMask];
    Qd r = dq::nlerp(c.a, c.b, c.t);
    benchmark::DoNotOptimize(r);
  }
  setLabel(state);
}

void BM_SlerpWithAngularVelocity(benchmark::State& state) {
  const std::vector<Pair>& p = pairs(maxAngle(state));
  std::size_t i = 0;
  for (auto _ : state) {
    const Pair& c = p[i++ & kMask];
    dq::RotationState<double> r = dq::slerpState(c.a, c.b, c.t, 0.01);
    benchmark::DoNotOptimize(r);
  }
  setLabel(state);
}

// SQUAD / Bézier segments: random walks of 4 keys with steps up to 0.5 rad.
struct Segment {
  Qd q0, q1, s0, s1;
  dq::BezierQuaternionSegment<double, 3> cubic;
  double u;
};

const std::vector<Segment>& segments() {
  static std::vector<Segment> out;
  if (!out.empty()) return out;
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < kCases; ++i) {
    std::vector<Qd> k = {test::randomUnitQuat(rng)};
    for (int j = 0; j < 3; ++j) k.push_back(step(k.back(), 0.5 * u(rng), rng));
    const std::vector<Qd> s = dq::squadInnerPoints(std::span<const Qd>(k));
    const std::array<Qd, 4> cp = {k[0], k[1], k[2], k[3]};
    out.push_back({k[1], k[2], s[1], s[2], dq::BezierQuaternionSegment<double, 3>(cp), u(rng)});
  }
  return out;
}

void BM_Squad(benchmark::State& state) {
  const std::vector<Segment>& s = segments();
  std::size_t i = 0;
  for (auto _ : state) {
    const Segment& c = s[i++ & kMask];
    Qd r = dq::squad(c.q0, c.q1, c.s0, c.s1, c.u);
    benchmark::DoNotOptimize(r);
  }
}

void BM_SquadWithDerivatives(benchmark::State& state) {
  const std::vector<Segment>& s = segments();
  std::size_t i = 0;
  for (auto _ : state) {
    const Segment& c = s[i++ & kMask];
    dq::RotationState<double> r = dq::squadState(c.q0, c.q1, c.s0, c.s1, c.u, 0.01);
    benchmark::DoNotOptimize(r);
  }
}

void BM_BezierCubicSegment(benchmark::State& state) {
  const std::vector<Segment>& s = segments();
  std::size_t i = 0;
  for (auto _ : state) {
    const Segment& c = s[i++ & kMask];
    Qd r = c.cubic.evaluate(c.u);
    benchmark::DoNotOptimize(r);
  }
}

void BM_BezierCubicSegmentWithDerivatives(benchmark::State& state) {
  const std::vector<Segment>& s = segments();
  std::size_t i = 0;
  for (auto _ : state) {
    const Segment& c = s[i++ & kMask];
    dq::RotationState<double> r = c.cubic.state(c.u, 0.01);
    benchmark::DoNotOptimize(r);
  }
}

// Degree-5 Bézier quaternion curves: fixed degree with precomputed logs, and the runtime-degree
// function that takes the 6 control points and computes the logs on each call.
struct Quintic {
  std::array<Qd, 6> cp;
  dq::BezierQuaternionSegment<double, 5> seg;
  double u;
};

const std::vector<Quintic>& quintics() {
  static std::vector<Quintic> out;
  if (!out.empty()) return out;
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < kCases; ++i) {
    std::array<Qd, 6> cp;
    cp[0] = test::randomUnitQuat(rng);
    for (int j = 1; j < 6; ++j) cp[j] = step(cp[j - 1], 0.5 * u(rng), rng);
    out.push_back({cp, dq::BezierQuaternionSegment<double, 5>(cp), u(rng)});
  }
  return out;
}

void BM_BezierDegree5(benchmark::State& state) {
  const std::vector<Quintic>& s = quintics();
  std::size_t i = 0;
  for (auto _ : state) {
    const Quintic& c = s[i++ & kMask];
    Qd r = c.seg.evaluate(c.u);
    benchmark::DoNotOptimize(r);
  }
}

void BM_BezierDegree5FromControlPoints(benchmark::State& state) {
  const std::vector<Quintic>& s = quintics();
  std::size_t i = 0;
  for (auto _ : state) {
    const Quintic& c = s[i++ & kMask];
    Qd r = dq::bezierQuaternion(std::span<const Qd>(c.cp.data(), 6), c.u);
    benchmark::DoNotOptimize(r);
  }
}

// Means of 10 rotations within 0.8 rad of a random centre (random signs).
const std::vector<std::vector<Qd>>& clusters() {
  static std::vector<std::vector<Qd>> out;
  if (!out.empty()) return out;
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < 256; ++i) {
    const Qd c = test::randomUnitQuat(rng);
    std::vector<Qd> qs;
    for (int j = 0; j < 10; ++j) {
      const Qd q = step(c, 0.8 * u(rng), rng);
      qs.push_back(u(rng) < 0.5 ? dq::negated(q) : q);
    }
    out.push_back(qs);
  }
  return out;
}

void BM_MarkleyMean10(benchmark::State& state) {
  const std::vector<std::vector<Qd>>& s = clusters();
  std::size_t i = 0;
  for (auto _ : state) {
    dq::MeanResult<double> r = dq::markleyMean(std::span<const Qd>(s[i++ & 255]));
    benchmark::DoNotOptimize(r);
  }
}

void BM_KarcherMean10(benchmark::State& state) {
  const std::vector<std::vector<Qd>>& s = clusters();
  std::size_t i = 0;
  long iterations = 0;
  for (auto _ : state) {
    dq::MeanResult<double> r = dq::karcherMean(std::span<const Qd>(s[i++ & 255]));
    iterations += r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["iters"] =
      benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kAvgIterations);
}

BENCHMARK(BM_EigenSlerp)->Arg(0)->Arg(1);
BENCHMARK(BM_Slerp)->Arg(0)->Arg(1);
BENCHMARK(BM_ExpLogSlerp)->Arg(0)->Arg(1);
BENCHMARK(BM_Nlerp)->Arg(0)->Arg(1);
BENCHMARK(BM_SlerpWithAngularVelocity)->Arg(0)->Arg(1);
BENCHMARK(BM_Squad);
BENCHMARK(BM_SquadWithDerivatives);
BENCHMARK(BM_BezierCubicSegment);
BENCHMARK(BM_BezierCubicSegmentWithDerivatives);
BENCHMARK(BM_BezierDegree5);
BENCHMARK(BM_BezierDegree5FromControlPoints);
BENCHMARK(BM_MarkleyMean10);
BENCHMARK(BM_KarcherMean10);

// Console output as usual, plus the CPU time of each benchmark (the median when repeated): the
// benchmarks are single-threaded, and CPU time is what stays comparable on a shared machine.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const bool aggregate = r.run_type == Run::RT_Aggregate;
      if (aggregate && r.aggregate_name != "median") continue;
      const std::string name = r.run_name.str();
      if (!aggregate && medians_.count(name)) continue;
      times_[name] = r.GetAdjustedCPUTime();
      if (aggregate) medians_[name] = true;
    }
  }
  void printRatios() const {
    std::printf(
        "\nCPU time per evaluation, ratio to Eigen's Quaternion::slerp on the same inputs\n");
    std::printf("%-46s %10s %10s\n", "benchmark", "ns", "ratio");
    for (const auto& [name, ns] : times_) {
      const std::string set = name.size() > 2 && name.substr(name.size() - 2) == "/1" ? "/1" : "/0";
      const auto base = times_.find("BM_EigenSlerp" + set);
      const double ratio = base == times_.end() ? 0.0 : ns / base->second;
      std::printf("%-46s %10.1f %10.2f\n", name.c_str(), ns, ratio);
    }
    std::printf(
        "(/0: uniform random rotations, /1: theta <= 0.3 rad; benchmarks without a set are\n"
        " compared with the uniform Eigen slerp)\n");
  }

 private:
  std::map<std::string, double> times_;
  std::map<std::string, bool> medians_;
};

void printAccuracyTable() {
  const auto ours = test::slerpAccuracyTable(
      [](const Qd& a, const Qd& b, double t) { return dq::slerp(a, b, t); });
  const auto eigen =
      test::slerpAccuracyTable([](const Qd& a, const Qd& b, double t) { return a.slerp(t, b); });
  std::printf(
      "SLERP accuracy: max rotation-angle error [eps = 2.2e-16] vs a long double reference\n");
  std::printf("(%ld samples per bin, random axes, signs and t)\n", ours[0].samples);
  std::printf("%-24s %10s %10s\n", "theta", "dq::slerp", "Eigen");
  double worst_ours = 0, worst_eigen = 0;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    std::printf("[%8.1e, %8.2e) %10.2f %10.2f\n", ours[i].theta_lo, ours[i].theta_hi,
                ours[i].max_error_eps, eigen[i].max_error_eps);
    worst_ours = std::max(worst_ours, ours[i].max_error_eps);
    worst_eigen = std::max(worst_eigen, eigen[i].max_error_eps);
  }
  std::printf("%-24s %10.2f %10.2f\n\n", "worst", worst_ours, worst_eigen);
}

}  // namespace

int main(int argc, char** argv) {
  printAccuracyTable();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.printRatios();
  benchmark::Shutdown();
  return 0;
}
