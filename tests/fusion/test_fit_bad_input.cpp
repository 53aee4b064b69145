// fitTrajectory / sampleTrajectory refuse bad input with a clear fusion::InputError: IMU and
// poses with no time overlap (naming both spans and the time offset), an all-zero
// accelerometer, too few poses, a first stream that is rotation-only, bad options (order,
// knot spacing, gravity, noise) and query times outside the fitted
// span; a time offset that brings the IMU into the span is accepted.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "fusion/input_error_testing.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;

using test::inputErrorMessage;

using Small = test::fit::SmallFit;

TEST(FitBadInput, ImuAndPosesWithoutTimeOverlap) {
  Small s;
  fusion::ImuLog imu = s.imu();
  for (auto& t : imu.t_ns) t += 10'000'000'000;  // 10 s later
  imu.path = "late_imu.csv";
  s.in.imu = imu;
  const std::string msg = inputErrorMessage([&] { fusion::fitTrajectory(s.in, s.o); });
  EXPECT_THAT(msg, HasSubstr("late_imu.csv: no time overlap between the IMU and the poses")) << msg;
  EXPECT_THAT(msg, HasSubstr("[10.000000, 12.000000] s")) << msg;  // the IMU's span
  EXPECT_THAT(msg, HasSubstr("[0.000000, 2.000000] s")) << msg;    // the poses'
  EXPECT_THAT(msg, HasSubstr("--time-offset")) << msg;
  // The same log with the matching offset (t_imu = t_pose + 10 s) is accepted.
  s.o.time_offset_ns = 10'000'000'000;
  const fusion::FitResult r = fusion::fitTrajectory(s.in, s.o);
  EXPECT_TRUE(r.has_imu);
  EXPECT_EQ(r.imu_samples, imu.size());
  EXPECT_EQ(r.time_offset_ns, 10'000'000'000);
}

TEST(FitBadInput, AllZeroAccelerometer) {
  Small s;
  fusion::ImuLog imu = s.imu();
  for (auto& a : imu.accel) a.setZero();
  imu.path = "zero_acc.csv";
  s.in.imu = imu;
  const std::string msg = inputErrorMessage([&] { fusion::fitTrajectory(s.in, s.o); });
  EXPECT_THAT(msg, HasSubstr("zero_acc.csv: the accelerometer reads zero in every sample")) << msg;
  // Also with gravity not estimated: the check is on the data.
  s.o.estimate_gravity = false;
  EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(s.in, s.o); }),
              HasSubstr("accelerometer reads zero"));
}

TEST(FitBadInput, EmptyImu) {
  Small s;
  s.in.imu = fusion::ImuLog{};
  s.in.imu->path = "empty.csv";
  EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(s.in, s.o); }),
              HasSubstr("empty.csv: no IMU samples"));
}

TEST(FitBadInput, TooFewPoses) {
  Small s;
  fusion::PoseLog& log = s.in.streams[0].log;
  log.path = "three.tum";
  log.t_ns.resize(3);
  log.rotation.resize(3);
  log.position.resize(3);
  log.line.resize(3);
  const std::string msg = inputErrorMessage([&] { fusion::fitTrajectory(s.in, s.o); });
  EXPECT_THAT(msg, HasSubstr("three.tum: too few poses (3); the fit needs at least 4")) << msg;
  // A too-short orientation stream too.
  Small t;
  fusion::PoseStream o;
  o.log = test::fit::samplePoses(t.truth, {test::fit::kOrigin + 1'000'000});
  o.log.path = "one.tum";
  o.rotation_only = true;
  t.in.streams.push_back(o);
  EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(t.in, t.o); }),
              HasSubstr("one.tum: too few poses (1)"));
  // No stream at all.
  fusion::FitInputs none;
  EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(none, t.o); }),
              HasSubstr("at least one pose stream"));
}

TEST(FitBadInput, FirstStreamRotationOnly) {
  Small s;
  s.in.streams[0].rotation_only = true;
  EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(s.in, s.o); }),
              HasSubstr("the first stream must be a full pose stream"));
}

TEST(FitBadInput, BadOptions) {
  Small s;
  for (int order : {2, 7, 0}) {
    fusion::FitOptions o = s.o;
    o.order = order;
    EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(s.in, o); }),
                HasSubstr("spline order must be 3 .. 6"));
  }
  for (double dt : {0.0, -0.01, std::nan("")}) {
    fusion::FitOptions o = s.o;
    o.knot_dt_s = dt;
    EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(s.in, o); }),
                HasSubstr("knot spacing"));
  }
  {
    fusion::FitOptions o = s.o;
    o.knot_dt_s = 1e-9;  // 2e9 segments for 2 s
    EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(s.in, o); }),
                HasSubstr("knot spacing too small"));
  }
  for (double g : {0.0, -9.81, std::nan("")}) {
    fusion::FitOptions o = s.o;
    o.gravity_magnitude = g;
    EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(s.in, o); }),
                HasSubstr("gravity magnitude"));
  }
  for (double n : {0.0, -1e-3}) {
    Small t;
    t.in.streams[0].translation_noise_m = n;
    EXPECT_THAT(inputErrorMessage([&] { fusion::fitTrajectory(t.in, t.o); }),
                HasSubstr("pose noise must be positive"));
  }
}

TEST(FitBadInput, QueriesOutsideTheFittedSpan) {
  Small s;
  const fusion::FitResult r = fusion::fitTrajectory(s.in, s.o);
  EXPECT_EQ(r.span_begin_ns, test::fit::kOrigin);
  EXPECT_EQ(r.span_end_ns, test::fit::kOrigin + 2'000'000'000);
  // Both ends exactly are inside.
  const fusion::PoseLog ends = fusion::sampleTrajectory(r, {r.span_begin_ns, r.span_end_ns});
  EXPECT_EQ(ends.size(), 2u);
  for (std::int64_t bad : {r.span_begin_ns - 1, r.span_end_ns + 1}) {
    const std::string msg = inputErrorMessage([&] {
      fusion::sampleTrajectory(r, {r.span_begin_ns, bad});
    });
    EXPECT_THAT(msg, HasSubstr("1 of 2 query times are outside the fitted span [" +
                               fusion::formatTimestamp(r.span_begin_ns) + ", " +
                               fusion::formatTimestamp(r.span_end_ns) + "] s (" +
                               (bad < r.span_begin_ns ? "1 before, 0 after" : "0 before, 1 after") +
                               "; the first is row 2, " + fusion::formatTimestamp(bad) + " s)"))
        << msg;
    EXPECT_THAT(msg, HasSubstr("use --clamp")) << msg;
    // With clamp: the pose at the nearest end, under the row's own timestamp.
    const fusion::PoseLog c = fusion::sampleTrajectory(r, {bad}, true);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_EQ(c.t_ns[0], bad);
    const fusion::PoseLog end =
        fusion::sampleTrajectory(r, {bad < r.span_begin_ns ? r.span_begin_ns : r.span_end_ns});
    EXPECT_EQ(c.position[0], end.position[0]);
    EXPECT_EQ(c.rotation[0].coeffs(), end.rotation[0].coeffs());
  }
}

}  // namespace
