// Evenly spaced query times (--rate / --fps) in exact nanoseconds.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "fusion/input_error_testing.h"
#include "fusion/interp/time_grid.h"
#include "fusion/io/pose_log.h"

using namespace dqpose;

namespace {

constexpr std::int64_t kEpoch = 1403636580838555648;

using test::inputErrorMessage;

TEST(TimeGrid, WholeNanosecondSteps) {
  std::vector<std::int64_t> want;
  for (std::int64_t k = 0; k <= 10; ++k) want.push_back(k * 100000000);
  EXPECT_EQ(fusion::timeGrid(0, 1000000000, 10.0), want);
  EXPECT_EQ(fusion::timeGrid(0, 250000000, 10.0),
            (std::vector<std::int64_t>{0, 100000000, 200000000}));
  EXPECT_EQ(fusion::timeGrid(-500000000, 0, 4.0),
            (std::vector<std::int64_t>{-500000000, -250000000, 0}));
  EXPECT_EQ(fusion::timeGrid(kEpoch, kEpoch, 30.0), std::vector<std::int64_t>{kEpoch});
  // The contract check's render case: 0 .. 1.5 s at 4 fps is 7 frames.
  EXPECT_EQ(fusion::timeGrid(0, 1500000000, 4.0).size(), 7u);
}

TEST(TimeGrid, RoundedStepsDoNotDrift) {
  // 1/3 s and 1/30 s are not whole ns: every time is rounded from k / rate, not accumulated.
  EXPECT_EQ(fusion::timeGrid(0, 1000000000, 3.0),
            (std::vector<std::int64_t>{0, 333333333, 666666667, 1000000000}));
  const std::vector<std::int64_t> t =
      fusion::timeGrid(kEpoch, kEpoch + 60000000000, 30.0);  // one minute
  ASSERT_EQ(t.size(), 1801u);
  for (std::size_t k = 0; k < t.size(); ++k) {
    ASSERT_EQ(t[k] - kEpoch, std::llround(static_cast<long double>(k) * 1e9L / 30.0L)) << k;
  }
  EXPECT_EQ(t.back(), kEpoch + 60000000000);
  EXPECT_EQ(t[3] - t[0], 100000000);
}

TEST(TimeGrid, Refusals) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(inputErrorMessage([] { fusion::timeGrid(0, 1, 0.0); }),
            "rate must be a positive number of Hz, got 0");
  EXPECT_EQ(inputErrorMessage([] { fusion::timeGrid(0, 1, -2.5); }),
            "rate must be a positive number of Hz, got -2.5");
  EXPECT_EQ(inputErrorMessage([&] { fusion::timeGrid(0, 1, nan); }),
            "rate must be a positive number of Hz, got nan");
  EXPECT_EQ(inputErrorMessage([&] { fusion::timeGrid(0, 1, inf); }),
            "rate must be a positive number of Hz, got inf");
  EXPECT_EQ(inputErrorMessage([] { fusion::timeGrid(2000000000, 1000000000, 10.0); }),
            "time span ends (1.000000000 s) before it starts (2.000000000 s)");
  EXPECT_EQ(inputErrorMessage([] { fusion::timeGrid(0, 1000000000, 1e6, 1000); }),
            "rate 1000000 Hz over 1.000000000 s gives 1000001 samples (limit 1000)");
}

}  // namespace
