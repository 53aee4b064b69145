// Cumulative B-splines on SO3 / R3: cost per evaluation against Eigen's Quaternion::slerp
// (the baseline, same run), and the 100k-keyframe interpolation solve.
//
// Inputs are precomputed and varied (kInputs sets, cycled): control points form random walks
// with steps of 0 .. 1 rad (typical spline spacing; the exp/log series and closed-form branches
// are both hit) and random times in the segment. "Segment" benchmarks start from the K control
// points (what a Ceres residual does: K-1 logs, K-1 exps); "Spline" benchmarks use the
// user-facing class, which caches the logs.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "dq/dual_quaternion.h"
#include "dq/spline/basis.h"
#include "dq/spline/interpolate.h"
#include "dq/spline/pose_spline.h"
#include "dq/spline/r3_segment.h"
#include "dq/spline/segment.h"

using namespace dqpose;

namespace {

constexpr int kInputs = 1024;

Eigen::Vector3d randomVector(std::mt19937_64& rng, double max_norm) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized() * (max_norm * u(rng));
}

template <int K>
struct So3Inputs {
  std::vector<std::array<Eigen::Quaterniond, K>> ctrl;
  std::vector<double> u;
  So3Inputs() {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> ud(0.0, 1.0);
    for (int i = 0; i < kInputs; ++i) {
      std::array<Eigen::Quaterniond, K> c;
      c[0] = dq::quatExp(randomVector(rng, 3.1));
      for (int j = 1; j < K; ++j) c[j] = c[j - 1] * dq::quatExp(randomVector(rng, 1.0));
      ctrl.push_back(c);
      u.push_back(ud(rng));
    }
  }
};

void BM_EigenSlerp(benchmark::State& state) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  std::vector<Eigen::Quaterniond> a, b;
  std::vector<double> t;
  for (int i = 0; i < kInputs; ++i) {
    a.push_back(dq::quatExp(randomVector(rng, 3.1)));
    b.push_back(a.back() * dq::quatExp(randomVector(rng, 1.0)));
    t.push_back(ud(rng));
  }
  int i = 0;
  for (auto _ : state) {
    Eigen::Quaterniond q = a[i].slerp(t[i], b[i]);
    benchmark::DoNotOptimize(q);
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_EigenSlerp);

/// Segment from K control points; derivatives 0/1/2; with or without Jacobians.
template <int K, int kDerivatives, bool kJacobians>
void BM_So3Segment(benchmark::State& state) {
  static const So3Inputs<K> in;
  const double inv_dt = 10.0;
  int i = 0;
  for (auto _ : state) {
    const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(in.u[i], inv_dt, kDerivatives);
    if constexpr (kJacobians) {
      dq::So3Jacobians<K, double> jac;
      dq::So3Sample<double> s =
          dq::segmentEvaluate<dq::So3Group<double>, K>(in.ctrl[i], b, kDerivatives, &jac);
      benchmark::DoNotOptimize(s);
      benchmark::DoNotOptimize(jac);
    } else {
      dq::So3Sample<double> s =
          dq::segmentEvaluate<dq::So3Group<double>, K>(in.ctrl[i], b, kDerivatives);
      benchmark::DoNotOptimize(s);
    }
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_So3Segment<4, 0, false>)->Name("So3Segment/K4/value");
BENCHMARK(BM_So3Segment<4, 1, false>)->Name("So3Segment/K4/value+omega");
BENCHMARK(BM_So3Segment<4, 2, false>)->Name("So3Segment/K4/value+omega+alpha");
BENCHMARK(BM_So3Segment<4, 0, true>)->Name("So3Segment/K4/value/jacobians");
BENCHMARK(BM_So3Segment<4, 1, true>)->Name("So3Segment/K4/value+omega/jacobians");
BENCHMARK(BM_So3Segment<4, 2, true>)->Name("So3Segment/K4/value+omega+alpha/jacobians");
BENCHMARK(BM_So3Segment<3, 2, false>)->Name("So3Segment/K3/value+omega+alpha");
BENCHMARK(BM_So3Segment<5, 2, false>)->Name("So3Segment/K5/value+omega+alpha");
BENCHMARK(BM_So3Segment<6, 2, false>)->Name("So3Segment/K6/value+omega+alpha");
BENCHMARK(BM_So3Segment<3, 2, true>)->Name("So3Segment/K3/value+omega+alpha/jacobians");
BENCHMARK(BM_So3Segment<5, 2, true>)->Name("So3Segment/K5/value+omega+alpha/jacobians");
BENCHMARK(BM_So3Segment<6, 2, true>)->Name("So3Segment/K6/value+omega+alpha/jacobians");

/// The user-facing class (cached increments, segment lookup, runtime-order dispatch).
void BM_RotationSpline(benchmark::State& state) {
  const int order = static_cast<int>(state.range(0));
  const int derivatives = static_cast<int>(state.range(1));
  const bool uniform = state.range(2) != 0;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  const int n = 2000;
  std::vector<Eigen::Quaterniond> ctrl{dq::quatExp(randomVector(rng, 3.1))};
  for (int i = 1; i < n; ++i) ctrl.push_back(ctrl.back() * dq::quatExp(randomVector(rng, 1.0)));
  dq::KnotVector knots = dq::KnotVector::uniform(order, 0.0, 0.1, n);
  if (!uniform) {
    std::vector<double> k{0.0};
    for (int i = 1; i < n + order; ++i) k.push_back(k.back() + 0.05 + 0.1 * ud(rng));
    knots = dq::KnotVector::nonUniform(order, k);
  }
  const dq::RotationSpline<double> spline(knots, ctrl);
  std::vector<double> t;
  for (int i = 0; i < kInputs; ++i)
    t.push_back(spline.tMin() + (spline.tMax() - spline.tMin()) * ud(rng));
  int i = 0;
  for (auto _ : state) {
    dq::So3Sample<double> s = spline.evaluate(t[i], derivatives);
    benchmark::DoNotOptimize(s);
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_RotationSpline)
    ->ArgNames({"order", "derivs", "uniform"})
    ->Args({4, 0, 1})
    ->Args({4, 2, 1})
    ->Args({4, 2, 0});

template <int K>
void BM_R3Segment(benchmark::State& state) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  std::vector<std::array<Eigen::Vector3d, K>> ctrl(kInputs);
  std::vector<double> u(kInputs);
  for (int i = 0; i < kInputs; ++i) {
    for (int j = 0; j < K; ++j) ctrl[i][j] = randomVector(rng, 10.0);
    u[i] = ud(rng);
  }
  int i = 0;
  for (auto _ : state) {
    const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(u[i], 10.0, 2);
    dq::R3Sample<double> s = dq::r3SegmentEvaluate<K, double>(ctrl[i], b, 2);
    benchmark::DoNotOptimize(s);
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_R3Segment<4>)->Name("R3Segment/K4/pos+vel+acc");

template <int K>
void BM_NonUniformBasis(benchmark::State& state) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  std::vector<std::array<double, 2 * K - 2>> knots(kInputs);
  std::vector<double> t(kInputs);
  for (int i = 0; i < kInputs; ++i) {
    double x = 0.0;
    for (double& k : knots[i]) k = (x += 0.1 + ud(rng));
    t[i] = knots[i][K - 2] + ud(rng) * (knots[i][K - 1] - knots[i][K - 2]);
  }
  int i = 0;
  for (auto _ : state) {
    dq::CumulativeBasis<K> b = dq::nonUniformCumulativeBasis<K>(knots[i].data(), t[i], 2);
    benchmark::DoNotOptimize(b);
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_NonUniformBasis<4>)->Name("Basis/K4/non-uniform(de Boor)");

template <int K>
void BM_UniformBasis(benchmark::State& state) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  std::vector<double> u(kInputs);
  for (double& x : u) x = ud(rng);
  int i = 0;
  for (auto _ : state) {
    dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(u[i], 10.0, 2);
    benchmark::DoNotOptimize(b);
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_UniformBasis<4>)->Name("Basis/K4/uniform(matrix)");

/// 100k keyframes of a smooth random motion (100 Hz with jitter, so non-uniform knots).
void BM_InterpolatePoses(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int order = static_cast<int>(state.range(1));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<double> t(n);
  std::vector<Eigen::Quaterniond> q(n);
  std::vector<Eigen::Vector3d> p(n);
  Eigen::Quaterniond r = dq::quatIdentity<double>();
  Eigen::Vector3d w(0.3, 0.1, 0.0), x(0, 0, 0), v(1, 0, 0);
  for (int i = 0; i < n; ++i) {
    t[i] = 0.01 * i + 1e-4 * nd(rng);
    q[i] = (i % 7 == 3) ? dq::negated(r) : r;
    p[i] = x;
    w = 0.999 * w + 0.02 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    r = r * dq::quatExp(Eigen::Vector3d(0.01 * w));
    v = 0.999 * v + 0.01 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    x += 0.01 * v;
  }
  dq::InterpolationReport report;
  for (auto _ : state) {
    dq::PoseSpline<double> s = dq::interpolatePoses<double>(order, t, q, p, {}, &report);
    benchmark::DoNotOptimize(s);
  }
  state.counters["iterations"] = report.iterations;
  state.counters["max_rot_err"] = report.max_rotation_error;
  state.counters["max_pos_err"] = report.max_position_error;
}
BENCHMARK(BM_InterpolatePoses)
    ->ArgNames({"keyframes", "order"})
    ->Args({100000, 4})
    ->Unit(benchmark::kMillisecond);

}  // namespace

// ---------------------------------------------------------------------------------------
// Coupled SE3 (dual-quaternion) cumulative B-spline: segments from K control poses (K-1 DQ logs
// and exps, what a Ceres residual does), the class (cached twists), and the 100k-keyframe
// interpolation solve. Control poses: random walks with rotation steps 0 .. 1 rad and
// translation steps up to 0.5 m per axis. Baseline: BM_EigenSlerp above (same run).
namespace {

dq::DualQuaterniond randomStep(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> s(-0.5, 0.5);
  Eigen::Matrix<double, 6, 1> xi;
  xi << s(rng), s(rng), s(rng), randomVector(rng, 1.0);
  return dq::DualQuaterniond::exp(xi);
}

template <int K>
struct Se3Inputs {
  std::vector<std::array<dq::DualQuaterniond, K>> ctrl;
  std::vector<double> u;
  Se3Inputs() {
    std::mt19937_64 rng(43);
    std::uniform_real_distribution<double> ud(0.0, 1.0);
    for (int i = 0; i < kInputs; ++i) {
      std::array<dq::DualQuaterniond, K> c;
      c[0] = dq::DualQuaterniond::fromRotationTranslation(dq::quatExp(randomVector(rng, 3.1)),
                                                          randomVector(rng, 10.0));
      for (int j = 1; j < K; ++j) c[j] = c[j - 1] * randomStep(rng);
      ctrl.push_back(c);
      u.push_back(ud(rng));
    }
  }
};

/// Segment from K control poses; derivatives 0/1/2; with or without Jacobians.
template <int K, int kDerivatives, bool kJacobians>
void BM_Se3Segment(benchmark::State& state) {
  static const Se3Inputs<K> in;
  const double inv_dt = 10.0;
  int i = 0;
  for (auto _ : state) {
    const dq::CumulativeBasis<K> b = dq::uniformCumulativeBasis<K>(in.u[i], inv_dt, kDerivatives);
    if constexpr (kJacobians) {
      dq::Se3Jacobians<K, double> jac;
      dq::Se3Sample<double> s =
          dq::segmentEvaluate<dq::Se3Group<double>, K>(in.ctrl[i], b, kDerivatives, &jac);
      benchmark::DoNotOptimize(s);
      benchmark::DoNotOptimize(jac);
    } else {
      dq::Se3Sample<double> s =
          dq::segmentEvaluate<dq::Se3Group<double>, K>(in.ctrl[i], b, kDerivatives);
      benchmark::DoNotOptimize(s);
    }
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_Se3Segment<4, 0, false>)->Name("Se3Segment/K4/pose");
BENCHMARK(BM_Se3Segment<4, 1, false>)->Name("Se3Segment/K4/pose+twist");
BENCHMARK(BM_Se3Segment<4, 2, false>)->Name("Se3Segment/K4/pose+twist+rate");
BENCHMARK(BM_Se3Segment<4, 0, true>)->Name("Se3Segment/K4/pose/jacobians");
BENCHMARK(BM_Se3Segment<4, 2, true>)->Name("Se3Segment/K4/pose+twist+rate/jacobians");
BENCHMARK(BM_Se3Segment<3, 2, false>)->Name("Se3Segment/K3/pose+twist+rate");
BENCHMARK(BM_Se3Segment<6, 2, false>)->Name("Se3Segment/K6/pose+twist+rate");
BENCHMARK(BM_Se3Segment<6, 2, true>)->Name("Se3Segment/K6/pose+twist+rate/jacobians");

/// The user-facing class (cached twists, segment lookup, runtime-order dispatch).
void BM_DualQuaternionSpline(benchmark::State& state) {
  const int order = static_cast<int>(state.range(0));
  const int derivatives = static_cast<int>(state.range(1));
  const bool uniform = state.range(2) != 0;
  const bool jacobians = state.range(3) != 0;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  const int n = 2000;
  std::vector<dq::DualQuaterniond> ctrl{
      dq::DualQuaterniond::exp(Eigen::Matrix<double, 6, 1>::Zero())};
  for (int i = 1; i < n; ++i) ctrl.push_back(ctrl.back() * randomStep(rng));
  dq::KnotVector knots = dq::KnotVector::uniform(order, 0.0, 0.1, n);
  if (!uniform) {
    std::vector<double> k{0.0};
    for (int i = 1; i < n + order; ++i) k.push_back(k.back() + 0.05 + 0.1 * ud(rng));
    knots = dq::KnotVector::nonUniform(order, k);
  }
  const dq::DualQuaternionSpline<double> spline(knots, ctrl);
  std::vector<double> t;
  for (int i = 0; i < kInputs; ++i)
    t.push_back(spline.tMin() + (spline.tMax() - spline.tMin()) * ud(rng));
  int i = 0;
  dq::Se3SplineJacobians<double> jac;
  for (auto _ : state) {
    dq::Se3Sample<double> s = spline.evaluate(t[i], derivatives, jacobians ? &jac : nullptr);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(jac);
    i = (i + 1) & (kInputs - 1);
  }
}
BENCHMARK(BM_DualQuaternionSpline)
    ->ArgNames({"order", "derivs", "uniform", "jac"})
    ->Args({4, 0, 1, 0})
    ->Args({4, 2, 1, 0})
    ->Args({4, 2, 0, 0})
    ->Args({4, 2, 1, 1});

/// 100k keyframes of a smooth random motion (100 Hz with jitter, so non-uniform knots), the
/// same motion as BM_InterpolatePoses (split) above, coupled.
void BM_InterpolateDualQuaternions(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int order = static_cast<int>(state.range(1));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<double> t(n);
  std::vector<dq::DualQuaterniond> x(n);
  Eigen::Quaterniond r = dq::quatIdentity<double>();
  Eigen::Vector3d w(0.3, 0.1, 0.0), p(0, 0, 0), v(1, 0, 0);
  for (int i = 0; i < n; ++i) {
    t[i] = 0.01 * i + 1e-4 * nd(rng);
    x[i] = dq::DualQuaterniond::fromRotationTranslation((i % 7 == 3) ? dq::negated(r) : r, p);
    w = 0.999 * w + 0.02 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    r = (r * dq::quatExp(Eigen::Vector3d(0.01 * w)))
            .normalized();  // unit, so positions compare to ulp
    v = 0.999 * v + 0.01 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    p += 0.01 * v;
  }
  dq::InterpolationReport report;
  for (auto _ : state) {
    dq::DualQuaternionSpline<double> s =
        dq::interpolateSpline<dq::Se3Group<double>>(order, t, x, {}, &report);
    benchmark::DoNotOptimize(s);
  }
  state.counters["iterations"] = report.iterations;
  state.counters["max_rot_err"] = report.max_rotation_error;
  state.counters["max_pos_err"] = report.max_position_error;
}
BENCHMARK(BM_InterpolateDualQuaternions)
    ->ArgNames({"keyframes", "order"})
    ->Args({100000, 4})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
