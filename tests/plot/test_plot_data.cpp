// The data tables of `dqpose plot` (render/plot/plot_data.h) on trajectories whose angle, axis
// and angular velocity are known in closed form: identity, tiny, near-pi and through-pi angles,
// antipodal input signs, finite differences and the spline's analytic rate, gaps, the time
// origin, the window and the errors against a reference.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/input_error_testing.h"
#include "render/plot/plot_data.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using test::inputErrorMessage;
using ::testing::HasSubstr;

constexpr double kDeg = 180.0 / M_PI;
constexpr std::int64_t kEpoch = 1403636580000000000;

/// A log of n poses at rate_hz from t0_ns: rotation q(t) = q0 exp(t * omega / 2) about a fixed
/// body axis (constant body rate omega), position (t, 2t, 0).
fusion::PoseLog constantRateLog(int n, double rate_hz, std::int64_t t0_ns,
                                const Eigen::Quaterniond& q0, const Eigen::Vector3d& omega) {
  fusion::PoseLog log;
  log.path = "constant";
  for (int k = 0; k < n; ++k) {
    const std::int64_t dt_ns = std::llround(k / rate_hz * 1e9);
    const double t = static_cast<double>(dt_ns) * 1e-9;  // the time the file holds, to the ns
    log.t_ns.push_back(t0_ns + dt_ns);
    log.rotation.push_back(q0 * dq::quatExp(Eigen::Vector3d(t * omega)));
    log.position.push_back(Eigen::Vector3d(t, 2 * t, 0));
  }
  return log;
}

TEST(PlotRotation, IdentityTinyNearPiAndThroughPiAboutOneAxis) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  const std::vector<double> angles = {0.0,  1e-8,       0.5,           M_PI - 1e-6,
                                      M_PI, M_PI + 0.5, 2 * M_PI - 0.2};
  std::vector<Eigen::Quaterniond> q;
  for (double a : angles)
    q.push_back(dq::quatExp(Eigen::Vector3d(a * axis)));  // exp folds a > pi to -q
  const render::plot::RotationTable t = render::plot::rotationAngleAxis(q);
  ASSERT_EQ(t.angle_deg.size(), angles.size());
  for (std::size_t k = 0; k < angles.size(); ++k) {
    SCOPED_TRACE(angles[k]);
    EXPECT_NEAR(t.angle_deg[k], angles[k] * kDeg, 1e-9);  // continuous through 180 deg
    if (angles[k] < render::plot::kAxisMinAngleRad) {
      EXPECT_TRUE(std::isnan(t.axis[k].x()));  // no axis to speak of
    } else {
      EXPECT_LT((t.axis[k] - axis).norm(), 1e-9);  // never flips
    }
  }
}

TEST(PlotRotation, AntipodalInputSignsGiveTheSameTable) {
  std::mt19937_64 rng(7);
  std::vector<Eigen::Quaterniond> q, flipped;
  Eigen::Quaterniond r = test::randomQuat(rng);
  std::normal_distribution<double> step(0.0, 0.05);
  for (int k = 0; k < 200; ++k) {
    r = r * dq::quatExp(Eigen::Vector3d(step(rng), step(rng), step(rng)));
    q.push_back(r);
    flipped.push_back(k % 3 == 0 ? dq::negated(r) : r);
  }
  const render::plot::RotationTable a = render::plot::rotationAngleAxis(q),
                                    b = render::plot::rotationAngleAxis(flipped);
  for (std::size_t k = 0; k < q.size(); ++k) {
    EXPECT_NEAR(a.angle_deg[k], b.angle_deg[k], 1e-12);
    EXPECT_LT((a.axis[k] - b.axis[k]).norm(), 1e-12);
    // The angle is that of the rotation (mod 360, either sign of the quaternion).
    const double angle = dq::rotationAngle(q[k]) * kDeg;
    EXPECT_NEAR(std::min(a.angle_deg[k], 360.0 - a.angle_deg[k]), angle, 1e-9);
    if (k > 0) {
      EXPECT_LT(std::fabs(a.angle_deg[k] - a.angle_deg[k - 1]), 30.0);  // no jumps
    }
  }
}

TEST(PlotAngularVelocity, FiniteDifferencesOfAConstantRateAreExactAtMidSteps) {
  std::mt19937_64 rng(3);
  for (const Eigen::Vector3d& omega :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e-8, 0, 0), Eigen::Vector3d(0.3, -1.2, 2.5),
        Eigen::Vector3d(0, 0, 0.99 * M_PI * 30)}) {
    SCOPED_TRACE(omega.transpose());
    fusion::PoseLog log = constantRateLog(60, 30.0, kEpoch, test::randomQuat(rng), omega);
    for (std::size_t k = 0; k < log.size(); k += 2)
      log.rotation[k] = dq::negated(log.rotation[k]);  // antipodal
    const render::plot::AngularVelocityTable w =
        render::plot::finiteDifferenceAngularVelocity(log, kEpoch);
    EXPECT_EQ(w.source, render::plot::AngularVelocitySource::kFiniteDifference);
    ASSERT_EQ(w.t_s.size(), log.size() - 1);
    for (std::size_t k = 0; k < w.t_s.size(); ++k) {
      EXPECT_NEAR(w.t_s[k], (k + 0.5) / 30.0, 1e-9);
      EXPECT_LT((w.omega_body_rad_s[k] - omega).norm(), 1e-9 * std::max(1.0, omega.norm()));
    }
  }
  EXPECT_TRUE(
      render::plot::finiteDifferenceAngularVelocity(
          constantRateLog(1, 30, 0, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Ones()), 0)
          .t_s.empty());
}

TEST(PlotAngularVelocity, SplineRateMatchesTheTrueRateAndIsSampledDensely) {
  // q(t) = exp(a sin(t) e1) exp(b t e3): body rate omega(t) = R3(-bt) a cos(t) e1 + b e3.
  const double a = 0.8, b = 1.5;
  fusion::PoseLog log;
  log.path = "smooth";
  for (int k = 0; k <= 300; ++k) {  // 100 Hz, 3 s
    const double t = k / 100.0;
    log.t_ns.push_back(std::llround(t * 1e9));
    log.rotation.push_back(dq::quatExp(Eigen::Vector3d(a * std::sin(t), 0, 0)) *
                           dq::quatExp(Eigen::Vector3d(0, 0, b * t)));
    log.position.push_back(Eigen::Vector3d(std::cos(t), std::sin(t), t));
  }
  const render::plot::AngularVelocityTable w = render::plot::splineAngularVelocity(log, 0);
  EXPECT_EQ(w.source, render::plot::AngularVelocitySource::kSpline);
  ASSERT_EQ(w.t_s.size(), 2u * 300u + 1u);  // 100 Hz keys -> 2 samples per step for >= 200 Hz
  double worst = 0.0;
  for (std::size_t k = 0; k < w.t_s.size(); ++k) {
    const double t = w.t_s[k];
    const Eigen::Vector3d truth =
        dq::quatExp(Eigen::Vector3d(0, 0, -b * t)) * Eigen::Vector3d(a * std::cos(t), 0, 0) +
        Eigen::Vector3d(0, 0, b);
    if (t > 0.1 && t < 2.9)
      worst = std::max(worst, (w.omega_body_rad_s[k] - truth).norm());  // away from the ends
  }
  EXPECT_LT(worst, 2e-5);  // cubic interpolation at 100 Hz of a ~1.5 rad/s motion
  EXPECT_GT(worst, 0.0);
  // The finite differences of the same log are only second-order accurate at mid-steps.
  const render::plot::AngularVelocityTable fd =
      render::plot::finiteDifferenceAngularVelocity(log, 0);
  EXPECT_EQ(fd.t_s.size(), 300u);
}

TEST(PlotGaps, DropoutsOfAStreamAreFoundExactly) {
  std::vector<std::int64_t> t;
  for (int k = 0; k < 100; ++k) t.push_back(kEpoch + 10'000'000LL * k);  // 100 Hz for 1 s
  for (int k = 0; k < 50; ++k)
    t.push_back(kEpoch + 1'500'000'000LL + 10'000'000LL * k);  // 0.51 s later
  const std::vector<render::plot::Interval> gaps = render::plot::findGaps(t, kEpoch);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_DOUBLE_EQ(gaps[0].begin_s, 0.99);
  EXPECT_DOUBLE_EQ(gaps[0].end_s, 1.5);
  EXPECT_EQ(render::plot::gapSteps({0.0, 0.01, 0.02, 0.035, 0.04}),
            std::vector<std::size_t>{});  // 1.5x: jitter
  EXPECT_EQ(render::plot::gapSteps({0.0, 0.01, 0.02, 0.061, 0.071}),
            std::vector<std::size_t>{2});  // > 4x
  EXPECT_TRUE(render::plot::gapSteps({0.0, 1.0}).empty());
}

TEST(PlotFigure, TimeOriginWindowErrorsAndWarnings) {
  const fusion::PoseLog ref =
      constantRateLog(301, 100.0, kEpoch, Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1));
  fusion::PoseLog est = ref;
  for (Eigen::Vector3d& p : est.position) p.x() += 0.002;  // 2 mm off
  fusion::PoseLog raw;  // 10 Hz, between the reference's times: nothing matches within 1 ms
  for (std::size_t k = 0; k + 1 < ref.size(); k += 10) {
    raw.t_ns.push_back(ref.t_ns[k] + 5'000'000);
    raw.rotation.push_back(ref.rotation[k]);
    raw.position.push_back(ref.position[k]);
  }
  render::plot::FigureInputs in;
  in.curves.push_back({"est", est});
  in.raw.push_back({"raw", raw});
  in.reference = render::plot::LabelledLog{"ref", ref};
  in.start_ns = kEpoch + 1'000'000'000;
  in.end_ns = kEpoch + 2'000'000'000;
  EXPECT_EQ(render::plot::chooseTimeOrigin(in),
            kEpoch);  // an epoch clock: times since its first stamp
  const render::plot::FigureData fig = render::plot::prepareFigure(in);
  EXPECT_EQ(fig.origin_ns, kEpoch);
  ASSERT_EQ(fig.poses.size(), 3u);
  EXPECT_EQ(fig.poses[0].role, render::plot::SeriesRole::kCurve);
  EXPECT_EQ(fig.poses[0].angular_velocity.source, render::plot::AngularVelocitySource::kSpline);
  EXPECT_EQ(fig.poses[1].role, render::plot::SeriesRole::kRaw);
  EXPECT_EQ(fig.poses[1].angular_velocity.source,
            render::plot::AngularVelocitySource::kFiniteDifference);
  EXPECT_EQ(fig.poses[2].role, render::plot::SeriesRole::kReference);
  EXPECT_EQ(fig.poses[0].t_s.size(), 101u);  // [1, 2] s of 100 Hz
  EXPECT_DOUBLE_EQ(fig.poses[0].t_s.front(), 1.0);
  EXPECT_DOUBLE_EQ(fig.poses[0].t_s.back(), 2.0);
  for (const Eigen::Vector3d& w : fig.poses[0].angular_velocity.omega_body_rad_s) {
    EXPECT_LT((w - Eigen::Vector3d(0, 0, 1)).norm(), 1e-6);
  }
  ASSERT_EQ(fig.errors.size(), 1u);  // est only: raw matches no reference time
  EXPECT_EQ(fig.errors[0].label, "est");
  EXPECT_EQ(fig.errors[0].t_s.size(), 101u);
  for (double e : fig.errors[0].ape_translation_m) EXPECT_NEAR(e, 0.002, 1e-12);
  ASSERT_EQ(fig.warnings.size(), 1u);
  EXPECT_THAT(fig.warnings[0], HasSubstr("raw: no errors against the reference"));
  EXPECT_TRUE(fig.gaps.empty());

  // Small clocks are shown as they are.
  render::plot::FigureInputs small;
  small.curves.push_back(
      {"c", constantRateLog(10, 10.0, 5'000'000'000, Eigen::Quaterniond::Identity(),
                            Eigen::Vector3d::Zero())});
  EXPECT_EQ(render::plot::chooseTimeOrigin(small), 0);
}

TEST(PlotFigure, GapsOfRawStreamsAndErrorTablesAreMergedAndClipped) {
  fusion::PoseLog raw =
      constantRateLog(200, 100.0, 0, Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1));
  raw.t_ns.erase(raw.t_ns.begin() + 50, raw.t_ns.begin() + 100);  // no data in (0.49, 1.0) s
  raw.rotation.erase(raw.rotation.begin() + 50, raw.rotation.begin() + 100);
  raw.position.erase(raw.position.begin() + 50, raw.position.begin() + 100);
  fusion::PoseErrorTable table;
  for (int k = 0; k < 200; ++k) {
    if (k >= 80 && k < 120) continue;  // (0.79, 1.2) s
    fusion::PoseErrorRow r;
    r.t_ns = 10'000'000LL * k;
    r.ape_translation_m = 1e-3;
    table.rows.push_back(r);
  }
  render::plot::FigureInputs in;
  in.raw.push_back({"raw", raw});
  in.errors.push_back({"table", table});
  in.end_ns = 1'100'000'000;
  const render::plot::FigureData fig = render::plot::prepareFigure(in);
  ASSERT_EQ(fig.gaps.size(), 1u);
  EXPECT_DOUBLE_EQ(fig.gaps[0].begin_s, 0.49);
  EXPECT_DOUBLE_EQ(fig.gaps[0].end_s, 1.1);  // merged with the table's, clipped to the window
  ASSERT_EQ(fig.errors.size(), 1u);
  EXPECT_TRUE(fig.errors[0].rpe_t_s.empty());
}

TEST(PlotFigure, NothingToDrawIsAnError) {
  EXPECT_THAT(inputErrorMessage([] { render::plot::prepareFigure({}); }),
              HasSubstr("nothing to plot"));
  render::plot::FigureInputs in;
  in.curves.push_back(
      {"c", constantRateLog(10, 10.0, 0, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero())});
  in.start_ns = 5'000'000'000;
  EXPECT_THAT(inputErrorMessage([&] { render::plot::prepareFigure(in); }),
              HasSubstr("no pose or error lies inside the time window"));
  in.end_ns = 4'000'000'000;
  EXPECT_THAT(inputErrorMessage([&] { render::plot::prepareFigure(in); }),
              HasSubstr("ends (4.000000000 s) before it starts"));
}

}  // namespace

namespace {

TEST(PlotErrors, RunningRmsMatchesABruteForceWindow) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> step(0.001, 0.02), value(-2.0, 5.0);
  std::vector<double> t, v;
  double now = 3.0;
  for (int k = 0; k < 500; ++k) {
    t.push_back(now += step(rng));
    v.push_back(value(rng));
  }
  for (double window : {0.0, 0.013, 0.1, 100.0}) {
    SCOPED_TRACE(window);
    const std::vector<double> rms = render::plot::runningRms(t, v, window);
    ASSERT_EQ(rms.size(), v.size());
    for (std::size_t k = 0; k < t.size(); ++k) {
      double sse = 0;
      int n = 0;
      for (std::size_t j = 0; j < t.size(); ++j) {
        if (t[j] >= t[k] - window / 2 && t[j] <= t[k] + window / 2) sse += v[j] * v[j], ++n;
      }
      EXPECT_NEAR(rms[k], std::sqrt(sse / n), 1e-12 * std::max(1.0, rms[k]));
    }
  }
  EXPECT_EQ(render::plot::runningRms({1.0, 2.0}, {-3.0, 4.0}, 0.0),
            (std::vector<double>{3.0, 4.0}));
  EXPECT_TRUE(render::plot::runningRms({}, {}, 1.0).empty());
}

}  // namespace
