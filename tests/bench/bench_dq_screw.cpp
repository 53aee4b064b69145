// Dual-quaternion screw operations: ns per evaluation, with Eigen's Quaternion::slerp as the
// baseline of the same run and a textbook ScLERP (matrices, acos, dense V / V^-1) as a second.
// Inputs are precomputed and varied (1024 of each, cycled); every result goes through
// benchmark::DoNotOptimize. At exit a table prints each benchmark's time / Eigen slerp's.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "dq/dlb.h"
#include "dq/dq_average.h"
#include "dq/dual_quaternion.h"
#include "dq/sclerp.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr std::size_t kN = 1024;  // power of two: index with & (kN - 1)
constexpr std::size_t kGroups = 64;
constexpr std::size_t kGroupSize = 10;

Eigen::Quaterniond randomQuat(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = 2 * M_PI * u(rng), u3 = 2 * M_PI * u(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return dq::quatFromXyzw(a * std::sin(u2), a * std::cos(u2), b * std::sin(u3), b * std::cos(u3));
}

struct Inputs {
  std::vector<Eigen::Quaterniond> qa, qb;
  std::vector<DualQuaterniond> a, b;
  std::vector<Vector6d> xi;
  std::vector<double> t;
  std::vector<std::vector<DualQuaterniond>> groups;
  // Nearby pairs (consecutive trajectory samples): relative rotation <= 0.1 rad, <= 0.1 m.
  std::vector<Eigen::Quaterniond> near_qa, near_qb;
  std::vector<DualQuaterniond> near_a, near_b;

  Inputs() {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0), ut(0.0, 1.0);
    for (std::size_t i = 0; i < kN; ++i) {
      qa.push_back(randomQuat(rng));
      qb.push_back(randomQuat(rng));
      a.push_back(DualQuaterniond::fromRotationTranslation(
          qa.back(), 5.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))));
      b.push_back(DualQuaterniond::fromRotationTranslation(
          qb.back(), 5.0 * Eigen::Vector3d(u(rng), u(rng), u(rng))));
      Vector6d x;
      x << 3.0 * u(rng), 3.0 * u(rng), 3.0 * u(rng), 1.8 * u(rng), 1.8 * u(rng), 1.8 * u(rng);
      xi.push_back(x);
      t.push_back(ut(rng));
    }
    for (std::size_t i = 0; i < kN; ++i) {
      Vector6d x;
      x << 0.06 * u(rng), 0.06 * u(rng), 0.06 * u(rng), 0.06 * u(rng), 0.06 * u(rng), 0.06 * u(rng);
      near_a.push_back(a[i]);
      near_b.push_back(a[i] * DualQuaterniond::exp(x));
      near_qa.push_back(near_a.back().real());
      near_qb.push_back(near_b.back().real());
    }
    for (std::size_t g = 0; g < kGroups; ++g) {
      std::vector<DualQuaterniond> group;
      const DualQuaterniond centre = a[g];
      for (std::size_t k = 0; k < kGroupSize; ++k) {
        Vector6d x;
        x << u(rng), u(rng), u(rng), 0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng);
        group.push_back(centre * DualQuaterniond::exp(x));
      }
      groups.push_back(group);
    }
  }
};

const Inputs& inputs() {
  static const Inputs in;
  return in;
}

// ---------------------------------------------------------------------------------------
// Textbook ScLERP: exp(t log(a^-1 b)) through 4x4 matrices, acos, Rodrigues and dense V, V^-1.

Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return Eigen::Vector3d(m(2, 1), m(0, 2), m(1, 0)); }

DualQuaterniond naiveSclerp(const DualQuaterniond& a, const DualQuaterniond& b, double t) {
  const Eigen::Matrix4d D = a.matrix().inverse() * b.matrix();
  const Eigen::Matrix3d R = D.topLeftCorner<3, 3>();
  const Eigen::Vector3d p = D.topRightCorner<3, 1>();
  const double cos_th = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const double th = std::acos(cos_th);
  const double sin_th = std::sin(th);
  const Eigen::Vector3d w = th < 1e-8
                                ? Eigen::Vector3d(0.5 * vee(R - R.transpose()))
                                : Eigen::Vector3d(th / (2.0 * sin_th) * vee(R - R.transpose()));
  const Eigen::Matrix3d W = dq::hat(w);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d V_inv =
      th < 1e-8 ? Eigen::Matrix3d(I - 0.5 * W + W * W / 12.0)
                : Eigen::Matrix3d(I - 0.5 * W +
                                  (1.0 - th * sin_th / (2.0 * (1.0 - cos_th))) / (th * th) * W * W);
  const Eigen::Vector3d v = V_inv * p;
  const Eigen::Vector3d wt = t * w, vt = t * v;
  const double tht = t * th;
  const Eigen::Matrix3d Wt = dq::hat(wt);
  Eigen::Matrix3d Rt, Vt;
  if (tht < 1e-8) {
    Rt = I + Wt;
    Vt = I + 0.5 * Wt;
  } else {
    const double th2 = tht * tht;
    Rt = I + std::sin(tht) / tht * Wt + (1.0 - std::cos(tht)) / th2 * Wt * Wt;
    Vt = I + (1.0 - std::cos(tht)) / th2 * Wt + (tht - std::sin(tht)) / (th2 * tht) * Wt * Wt;
  }
  return a * DualQuaterniond::fromRotationTranslation(Eigen::Quaterniond(Rt), Vt * vt);
}

// ---------------------------------------------------------------------------------------

void BM_EigenSlerp(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Quaterniond q = in.qa[i].slerp(in.t[i], in.qb[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_EigenSlerp);

void BM_DqProduct(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    DualQuaterniond q = in.a[i] * in.b[i];
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_DqProduct);

void BM_DqExp(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    DualQuaterniond q = DualQuaterniond::exp(in.xi[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_DqExp);

void BM_DqLog(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    Vector6d xi = in.a[i].log();
    benchmark::DoNotOptimize(xi);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_DqLog);

void BM_Sclerp(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    DualQuaterniond q = dq::sclerp(in.a[i], in.b[i], in.t[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_Sclerp);

void BM_EigenSlerpNearby(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Quaterniond q = in.near_qa[i].slerp(in.t[i], in.near_qb[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_EigenSlerpNearby);

void BM_SclerpNearby(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    DualQuaterniond q = dq::sclerp(in.near_a[i], in.near_b[i], in.t[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_SclerpNearby);

void BM_SclerpPrecomputedEval(benchmark::State& state) {
  // ScrewInterpolator built once per pair (outside the loop); one evaluation per iteration.
  const Inputs& in = inputs();
  std::vector<dq::ScrewInterpolator<double>> paths;
  for (std::size_t k = 0; k < kN; ++k) paths.emplace_back(in.a[k], in.b[k]);
  std::size_t i = 0;
  for (auto _ : state) {
    DualQuaterniond q = paths[i](in.t[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_SclerpPrecomputedEval);

void BM_NaiveSclerp(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    DualQuaterniond q = naiveSclerp(in.a[i], in.b[i], in.t[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_NaiveSclerp);

void BM_DlbTwoPose(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    DualQuaterniond q = dq::dlb(in.a[i], in.b[i], in.t[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kN - 1);
  }
}
BENCHMARK(BM_DlbTwoPose);

void BM_DqAverage10(benchmark::State& state) {
  const Inputs& in = inputs();
  std::size_t i = 0;
  int iterations = 0;
  std::size_t calls = 0;
  for (auto _ : state) {
    dq::DqAverageResult<double> r = dq::dqAverage(std::span<const DualQuaterniond>(in.groups[i]));
    benchmark::DoNotOptimize(r);
    iterations += r.iterations;
    ++calls;
    i = (i + 1) & (kGroups - 1);
  }
  state.counters["refine_iters"] =
      calls ? static_cast<double>(iterations) / static_cast<double>(calls) : 0.0;
}
BENCHMARK(BM_DqAverage10);

// Console output plus, at the end, each benchmark's CPU time and its ratio to BM_EigenSlerp's.
// CPU time, not wall time: on a shared machine wall time includes time-slicing. With
// --benchmark_repetitions the medians are used (pair with --benchmark_enable_random_interleaving).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const std::string name = r.run_name.function_name;
      if (r.run_type == Run::RT_Iteration) {
        iterations_[name].push_back(r.GetAdjustedCPUTime());
      } else if (r.aggregate_name == "median") {
        medians_[name] = r.GetAdjustedCPUTime();
      }
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const auto time_of = [&](const std::string& name) {
      if (medians_.count(name)) return medians_[name];
      std::vector<double> v = iterations_[name];
      std::sort(v.begin(), v.end());
      return v.empty() ? 0.0 : v[v.size() / 2];
    };
    const double base = time_of("BM_EigenSlerp");
    if (base <= 0) return;
    std::printf("\n%-28s %12s %14s\n", "benchmark", "CPU ns", "/ Eigen slerp");
    for (const char* name : kOrder) {
      if (!iterations_.count(name) && !medians_.count(name)) continue;
      std::printf("%-28s %12.1f %14.2f\n", name, time_of(name), time_of(name) / base);
    }
  }

 private:
  static constexpr const char* kOrder[] = {
      "BM_EigenSlerp",  "BM_EigenSlerpNearby", "BM_DqProduct",    "BM_DqExp",
      "BM_DqLog",       "BM_Sclerp",           "BM_SclerpNearby", "BM_SclerpPrecomputedEval",
      "BM_NaiveSclerp", "BM_DlbTwoPose",       "BM_DqAverage10"};
  std::map<std::string, std::vector<double>> iterations_;
  std::map<std::string, double> medians_;
};

}  // namespace

int main(int argc, char** argv) {
  // The baselines compute the same thing: report how far they are from ours on these inputs.
  double naive_diff = 0;
  const Inputs& in = inputs();
  for (std::size_t i = 0; i < kN; ++i) {
    const DualQuaterniond ours = dq::sclerp(in.a[i], in.b[i], in.t[i]);
    const DualQuaterniond naive = naiveSclerp(in.a[i], in.b[i], in.t[i]);
    naive_diff = std::max(naive_diff, (ours.matrix() - naive.matrix()).cwiseAbs().maxCoeff());
  }
  std::printf("max |sclerp - naive sclerp| over the inputs (4x4 matrix entries): %.3g\n",
              naive_diff);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
