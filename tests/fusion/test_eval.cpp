// Trajectory evaluation: association, Umeyama alignment, APE / RPE against hand-computed
// values, statistics, JSON / table output.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/eval/eval.h"
#include "fusion/input_error_testing.h"
#include "fusion/io/pose_log.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using fusion::Alignment;
using fusion::EvalOptions;
using fusion::EvalResult;
using fusion::MatchedPair;
using fusion::PoseLog;
using ::testing::HasSubstr;

constexpr double kDeg = 180.0 / M_PI;
constexpr std::int64_t kEpoch = 1403636580000000000;  // epoch ns: no precision may be lost

using test::inputErrorMessage;

Eigen::Vector3d pathPosition(double t) { return {std::cos(t), std::sin(2 * t), 0.3 * t}; }
Eigen::Quaterniond pathRotation(double t) {
  return dq::quatExp(Eigen::Vector3d(0.5 * std::sin(0.7 * t), 0.3 * std::cos(0.4 * t), 0.9 * t));
}

/// A smooth, non-planar trajectory sampled at rate_hz from kEpoch.
PoseLog makeLog(int n, double rate_hz, const std::string& name = "ref") {
  PoseLog log;
  log.path = name;
  for (int k = 0; k < n; ++k) {
    const std::int64_t t_ns = kEpoch + std::llround(k * 1e9 / rate_hz);
    const double t = fusion::secondsSince(t_ns, kEpoch);
    log.t_ns.push_back(t_ns);
    log.rotation.push_back(pathRotation(t));
    log.position.push_back(pathPosition(t));
    log.line.push_back(0);
  }
  return log;
}

/// Applies p -> s R p + t, q -> R q to every pose (a left-multiplied similarity).
PoseLog transformed(const PoseLog& in, const Eigen::Quaterniond& r, const Eigen::Vector3d& t,
                    double s, const std::string& name = "est") {
  PoseLog out = in;
  out.path = name;
  for (std::size_t i = 0; i < out.size(); ++i) {
    out.rotation[i] = r * in.rotation[i];
    out.position[i] = s * (r * in.position[i]) + t;
  }
  return out;
}

// ---------------------------------------------------------------- statistics

TEST(ErrorStats, HandComputed) {
  const fusion::ErrorStats s = fusion::errorStats({4, 1, 3, 2});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.stddev, std::sqrt(1.25));  // population std (numpy / evo)
  EXPECT_EQ(s.min, 1);
  EXPECT_EQ(s.max, 4);
  EXPECT_EQ(s.sse, 30);
  EXPECT_EQ(fusion::errorStats({5, 1, 3}).median, 3);
  const fusion::ErrorStats one = fusion::errorStats({2});
  EXPECT_EQ(one.rmse, 2);
  EXPECT_EQ(one.stddev, 0);
  const fusion::ErrorStats none = fusion::errorStats({});
  EXPECT_EQ(none.count, 0u);
  EXPECT_TRUE(std::isnan(none.rmse) && std::isnan(none.median) && std::isnan(none.max));
}

// ---------------------------------------------------------------- association

TEST(Associate, EachEstUsedOnceNearestFirst) {
  // ref 3 takes est 2 (dt 1) first; ref 0 then falls back to est 10 if allowed.
  EXPECT_EQ(fusion::associateTimestamps({0, 3}, {2, 10}, 10),
            (std::vector<MatchedPair>{{0, 1}, {1, 0}}));
  EXPECT_EQ(fusion::associateTimestamps({0, 3}, {2, 10}, 5), (std::vector<MatchedPair>{{1, 0}}));
  // Ties: the earlier est row for one ref; the earlier ref row for one est.
  EXPECT_EQ(fusion::associateTimestamps({0}, {-5, 5}, 5), (std::vector<MatchedPair>{{0, 0}}));
  EXPECT_EQ(fusion::associateTimestamps({0, 10}, {5}, 5), (std::vector<MatchedPair>{{0, 0}}));
  EXPECT_EQ(fusion::associateTimestamps({0, 10}, {5}, 4), std::vector<MatchedPair>{});
  EXPECT_EQ(fusion::associateTimestamps({}, {1, 2}, 4), std::vector<MatchedPair>{});
  EXPECT_EQ(fusion::associateTimestamps({1, 2}, {1, 2}, 0),
            (std::vector<MatchedPair>{{0, 0}, {1, 1}}));
  EXPECT_THROW(fusion::associateTimestamps({1, 1}, {1}, 4), std::invalid_argument);
  EXPECT_THROW(fusion::associateTimestamps({1}, {2, 1}, 4), std::invalid_argument);
  EXPECT_THROW(fusion::associateTimestamps({1}, {1}, -1), std::invalid_argument);
}

TEST(Associate, JitteredTimestamps) {
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::int64_t> jitter(-400000, 400000);  // +-0.4 ms at 100 Hz
  std::vector<std::int64_t> ref, est;
  for (int k = 0; k < 2000; ++k) {
    ref.push_back(kEpoch + k * 10000000LL);
    est.push_back(ref.back() + jitter(rng));
  }
  const std::vector<MatchedPair> m = fusion::associateTimestamps(ref, est, 1000000);
  ASSERT_EQ(m.size(), ref.size());
  for (std::size_t k = 0; k < m.size(); ++k) EXPECT_EQ(m[k], (MatchedPair{k, k}));
}

TEST(Associate, GapsAndDifferentRates) {
  std::vector<std::int64_t> ref, est;
  for (int k = 0; k < 900; ++k) ref.push_back(kEpoch + std::llround(k * 1e9 / 300.0));  // 300 Hz
  for (int k = 0; k < 300; ++k) {
    if (k >= 100 && k < 150) continue;  // a 0.5 s gap in the 100 Hz estimate
    est.push_back(kEpoch + k * 10000000LL);
  }
  const std::vector<MatchedPair> m = fusion::associateTimestamps(ref, est, 1000000);
  ASSERT_EQ(m.size(), est.size());
  for (const MatchedPair& p : m) {
    EXPECT_EQ(p.ref % 3, 0u);
    EXPECT_EQ(ref[p.ref], est[p.est]);
  }
}

// ---------------------------------------------------------------- Umeyama

TEST(Umeyama, RecoversAKnownSim3) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Quaterniond r = test::randomQuat(rng);
    const Eigen::Vector3d t(n(rng), n(rng), n(rng));
    const double s = std::exp(0.5 * n(rng));
    std::vector<Eigen::Vector3d> x, y;
    for (int k = 0; k < 30; ++k) {
      x.emplace_back(n(rng), n(rng), n(rng));
      y.push_back(s * (r * x.back()) + t);
    }
    const fusion::Sim3 sim3 = fusion::umeyamaAlignment(x, y, true);
    EXPECT_TRUE(test::sameRotation(sim3.rotation, r, 1e-12));
    EXPECT_LT((sim3.translation - t).norm(), 1e-12 * (1 + t.norm()));
    EXPECT_NEAR(sim3.scale, s, 1e-12 * s);
    const fusion::Sim3 se3 = fusion::umeyamaAlignment(x, y, false);
    EXPECT_EQ(se3.scale, 1.0);
    EXPECT_TRUE(
        test::sameRotation(se3.rotation, r, 1e-12));  // rotation does not depend on the scale
  }
}

TEST(Umeyama, PlanarPointsAndDegenerateSets) {
  // Points in a plane (third singular value 0): still unique, the det(U)det(V) rule keeps R proper.
  const Eigen::Quaterniond r = dq::quatExp(Eigen::Vector3d(0.3, -1.2, 2.0));
  const Eigen::Vector3d t(1, 2, 3);
  std::vector<Eigen::Vector3d> x = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {1, 1, 0}, {-1, 3, 0}}, y;
  for (const auto& p : x) y.push_back(r * p + t);
  const fusion::Sim3 a = fusion::umeyamaAlignment(x, y, false);
  EXPECT_TRUE(test::sameRotation(a.rotation, r, 1e-12));
  EXPECT_LT((a.translation - t).norm(), 1e-12);

  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  EXPECT_EQ(inputErrorMessage([&] { fusion::umeyamaAlignment(line, line, false); }),
            "alignment is degenerate: the 4 matched positions do not span a plane (all on one line "
            "or one point)");
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(inputErrorMessage([&] { fusion::umeyamaAlignment(two, two, true); }),
            "alignment needs at least 3 matched positions, got 2");
}

// ---------------------------------------------------------------- APE

TEST(Evaluate, IdenticalLogsGiveZeroErrors) {
  const PoseLog ref = makeLog(1000, 100.0);
  PoseLog est = ref;
  for (std::size_t i = 0; i < est.size(); i += 2)
    est.rotation[i] = dq::negated(est.rotation[i]);  // q ~ -q
  const EvalResult r = fusion::evaluate(ref, est);
  EXPECT_EQ(r.matches.size(), 1000u);
  EXPECT_EQ(r.max_abs_dt_ns, 0);
  EXPECT_EQ(r.ape_translation.max, 0.0);
  EXPECT_EQ(r.ape_rotation.max, 0.0);
  EXPECT_EQ(r.rpe_translation.max, 0.0);
  EXPECT_EQ(r.rpe_rotation.max, 0.0);
  EXPECT_EQ(r.rpe_pairs.size(), 900u);  // 1 s at 100 Hz
  for (Alignment a : {Alignment::kSe3, Alignment::kSim3}) {
    EvalOptions options;
    options.alignment = a;
    const EvalResult aligned = fusion::evaluate(ref, est, options);
    EXPECT_LT(aligned.ape_translation.max, 1e-14);
    EXPECT_LT(aligned.ape_rotation.max, 1e-12);
    EXPECT_NEAR(aligned.alignment.scale, 1.0, 1e-14);
  }
}

TEST(Evaluate, KnownConstantOffset) {
  const PoseLog ref = makeLog(500, 50.0);
  const Eigen::Vector3d offset(0.1, -0.2, 0.3);
  const PoseLog est = transformed(ref, Eigen::Quaterniond::Identity(), offset, 1.0);
  const EvalResult r = fusion::evaluate(ref, est);
  const double e = std::sqrt(0.14);
  // (p + offset) - p rounds at the ulp of |p| <= 4 m: a few 1e-16 per component.
  const double tol = 16 * std::numeric_limits<double>::epsilon() * 4.0;
  for (double v : {r.ape_translation.rmse, r.ape_translation.mean, r.ape_translation.median,
                   r.ape_translation.min, r.ape_translation.max}) {
    EXPECT_NEAR(v, e, tol);
  }
  EXPECT_LT(r.ape_translation.stddev, tol);
  EXPECT_EQ(r.ape_rotation.max, 0.0);
  EXPECT_LT(r.rpe_translation.max, 1e-14);  // a world offset cancels in relative poses
  EXPECT_EQ(r.rpe_rotation.max, 0.0);

  EvalOptions se3;
  se3.alignment = Alignment::kSe3;
  const EvalResult a = fusion::evaluate(ref, est, se3);
  EXPECT_LT((a.alignment.translation + offset).norm(), 1e-14);
  EXPECT_TRUE(test::sameRotation(a.alignment.rotation, Eigen::Quaterniond::Identity(), 1e-15));
  EXPECT_LT(a.ape_translation.max, 1e-14);
}

TEST(Evaluate, KnownSe3AlignmentRecovered) {
  const PoseLog ref = makeLog(800, 100.0);
  const Eigen::Quaterniond r = dq::quatExp(Eigen::Vector3d(0.4, -0.9, 1.7));
  const Eigen::Vector3d t(2.0, -1.0, 0.5);
  const PoseLog est = transformed(ref, r, t, 1.0);  // est = T ref  =>  ref = T^-1 est

  // Without alignment every rotation error is the angle of R (conjugation keeps the angle).
  const EvalResult raw = fusion::evaluate(ref, est);
  const double angle_deg = dq::rotationAngle(r) * kDeg;
  for (double v : raw.ape_rotation_deg) ASSERT_NEAR(v, angle_deg, 1e-12);
  EXPECT_GT(raw.ape_translation.min, 0.1);
  // RPE is invariant under a left-multiplied rigid transform.
  EXPECT_LT(raw.rpe_translation.max, 1e-13);
  EXPECT_LT(raw.rpe_rotation.max, 1e-11);

  EvalOptions options;
  options.alignment = Alignment::kSe3;
  const EvalResult res = fusion::evaluate(ref, est, options);
  EXPECT_TRUE(test::sameRotation(res.alignment.rotation, r.conjugate(), 1e-12));
  EXPECT_LT((res.alignment.translation - (-(r.conjugate() * t))).norm(), 1e-12);
  EXPECT_EQ(res.alignment.scale, 1.0);
  EXPECT_LT(res.ape_translation.max, 1e-12);
  EXPECT_LT(res.ape_rotation.max, 1e-12);
}

TEST(Evaluate, KnownSim3AlignmentRecovered) {
  const PoseLog ref = makeLog(800, 100.0);
  const Eigen::Quaterniond r = dq::quatExp(Eigen::Vector3d(-2.0, 0.3, 0.8));
  const Eigen::Vector3d t(-3.0, 4.0, 1.5);
  const double s = 2.5;
  const PoseLog est = transformed(ref, r, t, s);

  EvalOptions options;
  options.alignment = Alignment::kSim3;
  const EvalResult res = fusion::evaluate(ref, est, options);
  EXPECT_NEAR(res.alignment.scale, 1.0 / s, 1e-12);
  EXPECT_TRUE(test::sameRotation(res.alignment.rotation, r.conjugate(), 1e-12));
  EXPECT_LT((res.alignment.translation - (-(r.conjugate() * t) / s)).norm(), 1e-12);
  EXPECT_LT(res.ape_translation.max, 1e-12);
  EXPECT_LT(res.ape_rotation.max, 1e-12);
  EXPECT_LT(res.rpe_translation.max, 1e-12);  // RPE uses the aligned (rescaled) estimate

  options.alignment = Alignment::kSe3;  // without the scale the error stays
  EXPECT_GT(fusion::evaluate(ref, est, options).ape_translation.rmse, 0.1);
}

TEST(Evaluate, RotationErrorOfAKnownRotation) {
  const PoseLog ref = makeLog(300, 100.0);
  std::mt19937_64 rng(8);
  for (double theta : {1e-8, 1e-4, 0.5, 3.0, M_PI - 1e-6}) {
    SCOPED_TRACE(theta);
    const Eigen::Vector3d axis = test::randomUnit(rng);
    PoseLog est = ref;
    for (std::size_t i = 0; i < est.size(); ++i) {
      est.rotation[i] =
          ref.rotation[i] * dq::quatExp(Eigen::Vector3d(theta * axis));  // body-frame error
      if (i % 3 == 0) est.rotation[i] = dq::negated(est.rotation[i]);
    }
    const EvalResult r = fusion::evaluate(ref, est);
    for (double v : r.ape_rotation_deg)
      ASSERT_NEAR(v, theta * kDeg, 1e-13 * kDeg + 1e-9 * theta * kDeg);
    EXPECT_EQ(r.ape_translation.max, 0.0);
  }
}

TEST(Evaluate, RpeOfAKnownDrift) {
  // Translation drift v [m/s] in the world: every relative error is |v| * delta.
  const PoseLog ref = makeLog(1000, 100.0);
  const Eigen::Vector3d v(0.01, -0.02, 0.005);
  PoseLog est = ref;
  for (std::size_t i = 0; i < est.size(); ++i)
    est.position[i] += v * fusion::secondsSince(est.t_ns[i], kEpoch);
  EvalOptions options;
  options.rpe_delta_ns = 500000000;  // 0.5 s
  const EvalResult r = fusion::evaluate(ref, est, options);
  ASSERT_EQ(r.rpe_pairs.size(), 950u);
  for (double e : r.rpe_translation_m) ASSERT_NEAR(e, v.norm() * 0.5, 1e-14);
  EXPECT_EQ(r.rpe_rotation.max, 0.0);

  // Rotation drift w [rad/s] about z of a body that only turns about z: angle w * delta.
  PoseLog spin = makeLog(1000, 100.0);
  PoseLog drift = spin;
  const double w = 0.05;
  for (std::size_t i = 0; i < spin.size(); ++i) {
    const double t = fusion::secondsSince(spin.t_ns[i], kEpoch);
    spin.rotation[i] = dq::quatExp(Eigen::Vector3d(0, 0, 0.8 * t + 0.2 * std::sin(t)));
    spin.position[i] = Eigen::Vector3d(1, 2, 3);
    drift.rotation[i] = spin.rotation[i] * dq::quatExp(Eigen::Vector3d(0, 0, w * t));
    drift.position[i] = spin.position[i];
  }
  options.rpe_delta_ns = 2000000000;  // 2 s
  const EvalResult d = fusion::evaluate(spin, drift, options);
  ASSERT_EQ(d.rpe_pairs.size(), 800u);
  for (double e : d.rpe_rotation_deg) ASSERT_NEAR(e, w * 2.0 * kDeg, 1e-11);
  EXPECT_EQ(d.rpe_translation.max, 0.0);
}

TEST(Evaluate, RpeDeltaInSecondsIsEvoFramesAtAConstantRate) {
  // At 50 Hz, delta 0.2 s pairs frame i with frame i + 10 (evo_rpe --delta 10 --delta_unit f).
  const PoseLog ref = makeLog(400, 50.0);
  EvalOptions options;
  options.rpe_delta_ns = 200000000;
  const EvalResult all = fusion::evaluate(ref, ref, options);
  ASSERT_EQ(all.rpe_pairs.size(), 390u);
  for (std::size_t k = 0; k < all.rpe_pairs.size(); ++k) {
    EXPECT_EQ(all.rpe_pairs[k].first, k);
    EXPECT_EQ(all.rpe_pairs[k].second, k + 10);
  }
  options.rpe_all_pairs = false;  // evo's default: (0, 10), (10, 20), ...
  const EvalResult step = fusion::evaluate(ref, ref, options);
  ASSERT_EQ(step.rpe_pairs.size(), 39u);
  for (std::size_t k = 0; k < step.rpe_pairs.size(); ++k) {
    EXPECT_EQ(step.rpe_pairs[k].first, 10 * k);
    EXPECT_EQ(step.rpe_pairs[k].second, 10 * k + 10);
  }
  // A partner farther than max_dt from t_i + delta is skipped (here: the gap).
  PoseLog gap = ref;
  gap.t_ns.erase(gap.t_ns.begin() + 100, gap.t_ns.begin() + 110);
  gap.rotation.erase(gap.rotation.begin() + 100, gap.rotation.begin() + 110);
  gap.position.erase(gap.position.begin() + 100, gap.position.begin() + 110);
  gap.line.erase(gap.line.begin() + 100, gap.line.begin() + 110);
  options.rpe_all_pairs = true;
  const EvalResult holes = fusion::evaluate(gap, gap, options);
  EXPECT_EQ(holes.rpe_pairs.size(), 390u - 20u);  // 10 poses gone, 10 more lose their partner
}

TEST(Evaluate, JitterAndGapsInTheEstimate) {
  const PoseLog ref = makeLog(600, 100.0);
  std::mt19937_64 rng(2);
  std::uniform_int_distribution<std::int64_t> jitter(-300000, 300000);
  PoseLog est;
  est.path = "est";
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (i >= 200 && i < 260) continue;
    const std::int64_t t_ns = ref.t_ns[i] + jitter(rng);
    est.t_ns.push_back(t_ns);
    est.rotation.push_back(pathRotation(fusion::secondsSince(t_ns, kEpoch)));
    est.position.push_back(pathPosition(fusion::secondsSince(t_ns, kEpoch)));
    est.line.push_back(0);
  }
  const EvalResult r = fusion::evaluate(ref, est);
  EXPECT_EQ(r.matches.size(), 540u);
  EXPECT_LE(r.max_abs_dt_ns, 300000);
  // The error is the motion during the jitter: below 0.3 ms * peak speed (|p'| < 2.3 m/s).
  EXPECT_LT(r.ape_translation.max, 0.3e-3 * 2.3);
  EXPECT_GT(r.ape_translation.max, 0.0);
}

TEST(Evaluate, RefusesWhatCannotBeEvaluated) {
  const PoseLog ref = makeLog(100, 100.0);
  PoseLog late = ref;
  late.path = "late";
  for (std::int64_t& t : late.t_ns) t += 2000000;  // 2 ms later than every ref time
  EXPECT_EQ(
      inputErrorMessage([&] { fusion::evaluate(ref, late); }),
      "no timestamps of late match ref within max-dt 0.001 s (ref spans [1403636580.000000000, "
      "1403636580.990000000] s, est spans [1403636580.002000000, 1403636580.992000000] s)");
  EvalOptions wide;
  wide.max_dt_ns = 3000000;
  EXPECT_EQ(fusion::evaluate(ref, late, wide).matches.size(), 100u);

  PoseLog line = ref;
  for (std::size_t i = 0; i < line.size(); ++i) line.position[i] = Eigen::Vector3d(0.1 * i, 0, 0);
  EvalOptions se3;
  se3.alignment = Alignment::kSe3;
  EXPECT_EQ(inputErrorMessage([&] { fusion::evaluate(line, line, se3); }),
            "cannot align ref to ref (se3): alignment is degenerate: the 100 matched positions do "
            "not span a plane "
            "(all on one line or one point)");

  EvalOptions bad;
  bad.max_dt_ns = -1;
  EXPECT_THROW(fusion::evaluate(ref, ref, bad), std::invalid_argument);
  bad = {};
  bad.rpe_delta_ns = 0;
  EXPECT_THROW(fusion::evaluate(ref, ref, bad), std::invalid_argument);
  PoseLog ragged = ref;
  ragged.position.pop_back();
  EXPECT_THROW(fusion::evaluate(ref, ragged), std::invalid_argument);
}

// ---------------------------------------------------------------- output

TEST(EvalOutput, JsonKeysAndValues) {
  const PoseLog ref = makeLog(50, 100.0);  // 0.49 s: no RPE pair at the default delta of 1 s
  const PoseLog est =
      transformed(ref, Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.25), 1.0);
  const nlohmann::json j =
      nlohmann::json::parse(fusion::formatEvalJson(fusion::evaluate(ref, est)));
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_THAT(keys, ::testing::UnorderedElementsAre("ref", "est", "max_dt_s", "matched",
                                                    "max_abs_dt_s", "alignment", "ape", "rpe"));
  EXPECT_EQ(j["ref"]["path"], "ref");
  EXPECT_EQ(j["est"]["poses"], 50);
  EXPECT_EQ(j["matched"], 50);
  EXPECT_EQ(j["max_dt_s"], 0.001);
  EXPECT_EQ(j["alignment"]["method"], "none");
  EXPECT_EQ(j["alignment"]["rotation_xyzw"], nlohmann::json({0.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(j["alignment"]["scale"], 1.0);
  const nlohmann::json& ape = j["ape"]["translation_m"];
  for (const char* k : {"count", "rmse", "mean", "median", "std", "min", "max", "sse"})
    EXPECT_TRUE(ape.contains(k)) << k;
  EXPECT_DOUBLE_EQ(ape["rmse"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(ape["max"].get<double>(), 0.25);
  EXPECT_EQ(j["ape"]["rotation_deg"]["max"], 0.0);
  EXPECT_EQ(j["rpe"]["delta_s"], 1.0);
  EXPECT_EQ(j["rpe"]["all_pairs"], true);
  EXPECT_EQ(j["rpe"]["pairs"], 0);
  EXPECT_TRUE(j["rpe"]["translation_m"]["rmse"].is_null());
  EXPECT_EQ(j["rpe"]["rotation_deg"]["count"], 0);
}

TEST(EvalOutput, Table) {
  const PoseLog ref = makeLog(300, 100.0);
  EvalOptions options;
  options.alignment = Alignment::kSim3;
  const std::string table = fusion::formatEvalTable(fusion::evaluate(ref, ref, options));
  EXPECT_THAT(table, HasSubstr("matched    300 pairs within max-dt 0.001 s"));
  EXPECT_THAT(table, HasSubstr("alignment  sim3: est -> ref  scale 1"));
  EXPECT_THAT(table, HasSubstr("APE trans [m]        300"));
  EXPECT_THAT(table, HasSubstr("RPE rot [deg]        200"));
  EXPECT_THAT(table, HasSubstr("rmse        mean      median         std         min         max"));
  EXPECT_EQ(fusion::parseAlignment("sim3"), Alignment::kSim3);
  EXPECT_EQ(fusion::parseAlignment("SE3"), std::nullopt);
  for (Alignment a : {Alignment::kNone, Alignment::kSe3, Alignment::kSim3}) {
    EXPECT_EQ(fusion::parseAlignment(fusion::alignmentName(a)), a);
  }
}

}  // namespace
