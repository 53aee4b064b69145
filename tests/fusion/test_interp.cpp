// Resampling pose logs (fusion/interp/interp.h): epoch-nanosecond logs exact at their keyframes,
// output timestamps exactly the queries in the order given, sign flips in the log never
// changing a bit of the output, out-of-span queries refused with FILE:LINE (or clamped), the
// B-spline's solve checked, and on the real 300 Hz mocap thinned to 30 Hz: zero error at the
// kept keyframes and the smooth methods beating the per-segment ones on the held-out samples.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/pose_interpolator.h"
#include "fusion/eval/eval.h"
#include "fusion/input_error_testing.h"
#include "fusion/interp/interp.h"
#include "fusion/interp/time_grid.h"
#include "fusion/io/pose_log.h"
#include "support/interpolation_names.h"
#include "support/quat_testing.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using dq::InterpolationMethod;
using fusion::InterpOptions;
using fusion::PoseLog;
using ::testing::HasSubstr;

constexpr std::int64_t kEpoch = 1403636580838555648;  // epoch ns: no precision may be lost
const std::string kMocap = test::testDataDir() + "/mocap2gt/real/mocap_data.txt";

using test::inputErrorMessage;

/// n poses every ~33 ms (jittered by odd nanoseconds) from kEpoch, smooth motion, random signs.
PoseLog epochLog(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::int64_t> jitter(-777, 777);
  std::bernoulli_distribution flip(0.5);
  PoseLog log;
  log.path = "keys.tum";
  for (int i = 0; i < n; ++i) {
    const std::int64_t t_ns = kEpoch + 33'333'333LL * i + jitter(rng);
    const double t = 0.0333 * i;
    Eigen::Quaterniond q =
        dq::quatExp(Eigen::Vector3d(std::sin(t), 0.5 * std::cos(1.3 * t), 0.7 * t));
    if (flip(rng)) q = dq::negated(q);
    log.t_ns.push_back(t_ns);
    log.rotation.push_back(q);
    log.position.emplace_back(std::cos(t), std::sin(2 * t), 0.3 * t);
    log.line.push_back(i + 1);
  }
  return log;
}

InterpOptions optionsFor(InterpolationMethod m, int order = 4,
                         dq::PoseCoupling coupling = dq::PoseCoupling::kSplit) {
  InterpOptions o;
  o.curve.method = m;
  o.curve.order = order;
  o.curve.coupling = coupling;
  return o;
}

/// Every method, the B-spline split and dual-quaternion coupled.
std::vector<InterpOptions> configurations() {
  std::vector<InterpOptions> out;
  for (InterpolationMethod m : dq::kInterpolationMethods) out.push_back(optionsFor(m));
  out.push_back(optionsFor(InterpolationMethod::kBSpline, 4, dq::PoseCoupling::kDualQuaternion));
  return out;
}

std::string name(const InterpOptions& o) {
  return std::string(test::methodName(o.curve.method)) +
         (o.curve.method == InterpolationMethod::kBSpline
              ? std::string(" ") + test::couplingName(o.curve.coupling)
              : std::string());
}

TEST(Interp, EpochNanosecondLogExactAtKeysQueriesKeptAsGiven) {
  const PoseLog log = epochLog(60, 1);
  // Keys in shuffled order, duplicates, between-key times, both ends.
  std::vector<std::int64_t> queries(log.t_ns.begin(), log.t_ns.end());
  std::mt19937_64 rng(2);
  std::shuffle(queries.begin(), queries.end(), rng);
  queries.push_back(log.t_ns[7]);
  queries.push_back(log.t_ns[7]);
  for (std::size_t i = 0; i + 1 < log.size(); i += 3)
    queries.push_back(log.t_ns[i] + 1);  // 1 ns after a key
  std::uniform_int_distribution<std::int64_t> any(log.t_ns.front(), log.t_ns.back());
  for (int j = 0; j < 50; ++j) queries.push_back(any(rng));
  for (const InterpOptions& o : configurations()) {
    SCOPED_TRACE(name(o));
    const PoseLog out = fusion::interpolateLog(log, queries, o);
    ASSERT_EQ(out.t_ns, queries);
    ASSERT_EQ(out.rotation.size(), queries.size());
    ASSERT_EQ(out.position.size(), queries.size());
    const dq::PoseInterpolator<double> curve = fusion::makeInterpolator(log, o.curve);
    for (std::size_t k = 0; k < queries.size(); ++k) {
      const auto key = std::find(log.t_ns.begin(), log.t_ns.end(), queries[k]);
      if (key != log.t_ns.end()) {
        const std::size_t i = static_cast<std::size_t>(key - log.t_ns.begin());
        EXPECT_TRUE(test::sameRotation(out.rotation[k], log.rotation[i], 0.0)) << k;
        EXPECT_EQ(out.position[k], log.position[i]) << k;
      }
      // Every row is the dispatcher at the query's seconds since the first keyframe.
      const dq::InterpolatedPose<double> want =
          curve.evaluate(fusion::secondsSince(queries[k], log.t_ns.front()));
      EXPECT_EQ(out.rotation[k].coeffs(), want.rotation.coeffs()) << k;
      EXPECT_EQ(out.position[k], want.position) << k;
      EXPECT_LE(std::abs(out.rotation[k].norm() - 1.0), 1e-15) << k;
    }
    // 1 ns after a key: within a nanosecond's motion of the key (the time offset is not lost).
    for (std::size_t i = 0; i + 1 < log.size(); i += 3) {
      const PoseLog one =
          fusion::interpolateLog(log, std::vector<std::int64_t>{log.t_ns[i] + 1}, o);
      EXPECT_LE(test::angleBetween(one.rotation[0], log.rotation[i]), 1e-8L) << i;
      EXPECT_GT(test::angleBetween(one.rotation[0], log.rotation[i]), 0.0L) << i;
      EXPECT_LE((one.position[0] - log.position[i]).norm(), 1e-8) << i;
    }
  }
}

TEST(Interp, SignFlipsInTheLogNeverChangeTheOutput) {
  const PoseLog log = epochLog(40, 3);
  PoseLog flipped = log;
  for (std::size_t i = 0; i < flipped.size(); i += 2)
    flipped.rotation[i] = dq::negated(flipped.rotation[i]);
  const std::vector<std::int64_t> queries =
      fusion::timeGrid(log.t_ns.front(), log.t_ns.back(), 97.0);
  for (const InterpOptions& o : configurations()) {
    SCOPED_TRACE(name(o));
    EXPECT_EQ(fusion::formatTum(fusion::interpolateLog(log, queries, o)),
              fusion::formatTum(fusion::interpolateLog(flipped, queries, o)));
  }
}

TEST(Interp, OutsideTheSpanNamesTheFirstOffendingTime) {
  const PoseLog log = epochLog(10, 4);
  const test::ScratchDir dir;
  // Data rows 0..3 on lines 3, 4, 6, 7 (a comment and a blank line in between).
  const std::string inside = fusion::formatTimestamp(log.t_ns[2]);
  const std::string late = fusion::formatTimestamp(log.t_ns.back() + 1);
  const std::string early = fusion::formatTimestamp(log.t_ns.front() - 5);
  const std::string path = dir.write(
      "at.txt", "# query times\n" + inside + "\n" + inside + "\n\n" + late + "\n" + early + "\n");
  const std::vector<std::int64_t> queries = fusion::readTimestamps(path);
  const std::string span = "[" + fusion::formatTimestamp(log.t_ns.front()) + ", " +
                           fusion::formatTimestamp(log.t_ns.back()) + "] s of keys.tum (10 poses)";
  const InterpOptions slerp = optionsFor(InterpolationMethod::kSlerp);
  EXPECT_EQ(inputErrorMessage([&] { fusion::interpolateLog(log, queries, slerp, path); }),
            path + ":5: time " + late + " s is outside the span " + span +
                "; use --clamp to clamp query times to the span");
  // Without a file: the query's index.
  EXPECT_EQ(inputErrorMessage([&] { fusion::interpolateLog(log, queries, slerp); }),
            "query time 3: time " + late + " s is outside the span " + span +
                "; use --clamp to clamp query times to the span");
  const std::vector<std::int64_t> before = {log.t_ns.front() - 1};
  const InterpOptions spline = optionsFor(InterpolationMethod::kBSpline);
  EXPECT_THAT(inputErrorMessage([&] { fusion::interpolateLog(log, before, spline); }),
              HasSubstr("time " + fusion::formatTimestamp(log.t_ns.front() - 1) +
                        " s is outside the span"));

  // --clamp: the end poses, bit for bit, on rows that keep their own timestamps.
  InterpOptions clamp = optionsFor(InterpolationMethod::kBezier);
  clamp.clamp = true;
  const PoseLog out = fusion::interpolateLog(log, queries, clamp, path);
  ASSERT_EQ(out.t_ns, queries);
  EXPECT_TRUE(test::sameRotation(out.rotation[2], log.rotation.back(), 0.0));
  EXPECT_EQ(out.position[2], log.position.back());
  EXPECT_TRUE(test::sameRotation(out.rotation[3], log.rotation.front(), 0.0));
  EXPECT_EQ(out.position[3], log.position.front());
}

TEST(Interp, SinglePoseLog) {
  PoseLog log = epochLog(1, 5);
  const std::vector<std::int64_t> at = {log.t_ns[0], log.t_ns[0]};
  for (const InterpOptions& o : configurations()) {
    const PoseLog out = fusion::interpolateLog(log, at, o);
    EXPECT_TRUE(test::sameRotation(out.rotation[1], log.rotation[0], 0.0));
    EXPECT_EQ(out.position[1], log.position[0]);
  }
  const std::vector<std::int64_t> later = {log.t_ns[0] + 1};
  EXPECT_THAT(inputErrorMessage([&] {
                fusion::interpolateLog(log, later, optionsFor(InterpolationMethod::kSlerp));
              }),
              HasSubstr("(1 pose)"));
  InterpOptions clamp = optionsFor(InterpolationMethod::kSquad);
  clamp.clamp = true;
  EXPECT_EQ(fusion::interpolateLog(log, later, clamp).position[0], log.position[0]);
  EXPECT_EQ(fusion::spanGrid(log, 30.0), std::vector<std::int64_t>{log.t_ns[0]});
}

TEST(Interp, SpanGridAndRefusals) {
  const PoseLog log = epochLog(10, 6);
  EXPECT_EQ(fusion::spanGrid(log, 12.5), fusion::timeGrid(log.t_ns.front(), log.t_ns.back(), 12.5));
  EXPECT_EQ(inputErrorMessage([&] { fusion::spanGrid(log, -1.0); }),
            "rate must be a positive number of Hz, got -1");
  EXPECT_EQ(inputErrorMessage([&] {
              fusion::interpolateLog(PoseLog{}, {}, optionsFor(InterpolationMethod::kSlerp));
            }),
            "pose log: no poses");
  PoseLog bad = log;
  bad.t_ns[4] = bad.t_ns[3];
  EXPECT_THROW(fusion::makeInterpolator(bad, {}), std::invalid_argument);
  bad = log;
  bad.position.pop_back();
  EXPECT_THROW(fusion::makeInterpolator(bad, {}), std::invalid_argument);
  // A B-spline whose solve is not allowed to run does not reach the keyframes: refused, not
  // written.
  for (dq::PoseCoupling c : {dq::PoseCoupling::kSplit, dq::PoseCoupling::kDualQuaternion}) {
    InterpOptions stalled = optionsFor(InterpolationMethod::kBSpline, 4, c);
    stalled.curve.solve.max_iterations = 0;
    try {
      fusion::interpolateLog(log, log.t_ns, stalled);
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(
          e.what(),
          HasSubstr("keys.tum: the bspline control-point solve did not reach the keyframes"));
    }
  }
}

TEST(Interp, RealMocapThinnedTo30HzSmoothMethodsBeatPerSegment) {
  // Every 10th row of the 300 Hz recording as keyframes, the other 9 as the held-out truth.
  const PoseLog all = fusion::readPoseLog(kMocap);
  PoseLog keys, truth;
  keys.path = "keys";
  truth.path = "truth";
  const std::size_t last_key = (all.size() - 1) / 10 * 10;
  for (std::size_t i = 0; i <= last_key; ++i) {
    PoseLog& dst = i % 10 == 0 ? keys : truth;
    dst.t_ns.push_back(all.t_ns[i]);
    dst.rotation.push_back(all.rotation[i]);
    dst.position.push_back(all.position[i]);
  }
  auto rmse = [&](const InterpOptions& o, const PoseLog& at) {
    PoseLog est = fusion::interpolateLog(keys, at.t_ns, o);
    const fusion::EvalResult r = fusion::evaluate(at, est);
    EXPECT_EQ(r.matches.size(), at.size());
    return std::make_pair(r.ape_translation.rmse, r.ape_rotation.rmse);
  };
  for (const InterpOptions& o : configurations()) {
    const auto at_keys = rmse(o, keys);
    EXPECT_EQ(at_keys.first, 0.0) << name(o);
    EXPECT_EQ(at_keys.second, 0.0) << name(o);
  }
  const auto slerp = rmse(optionsFor(InterpolationMethod::kSlerp), truth);
  const auto nlerp = rmse(optionsFor(InterpolationMethod::kNlerp), truth);
  for (const InterpOptions& o :
       {optionsFor(InterpolationMethod::kSquad), optionsFor(InterpolationMethod::kBezier),
        optionsFor(InterpolationMethod::kBSpline),
        optionsFor(InterpolationMethod::kBSpline, 4, dq::PoseCoupling::kDualQuaternion)}) {
    SCOPED_TRACE(name(o));
    const auto smooth = rmse(o, truth);
    EXPECT_LT(smooth.first, 0.9 * slerp.first);
    EXPECT_LT(smooth.first, 0.9 * nlerp.first);
    EXPECT_LT(smooth.second, slerp.second);
  }
}

}  // namespace
