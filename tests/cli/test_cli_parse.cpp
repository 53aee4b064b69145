// tools/cli_parse: the command-line value parsers in-process (no dqpose child), each at its
// boundaries: exact counts, empty fields, NaN / Inf / overflow, sizes and frame numbers one
// either side of their limits, exact seconds, and the messages the options print.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "support/thrown_message.h"
#include "tools/cli_parse.h"

using namespace dqpose;

namespace {

using dqpose::tools::addNumberOption;
using dqpose::tools::NumberRule;
using dqpose::tools::parseFrameRange;
using dqpose::tools::parseImageSize;
using dqpose::tools::parseNumberList;
using dqpose::tools::parseOptionalNumberList;
using dqpose::tools::SecondsRange;
using dqpose::tools::secondsToNs;
using dqpose::tools::secondsValidator;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;

/// What CLI11 says when `value` is given to the option `flag` of `app`: "" if it is accepted.
std::string parseError(CLI::App& app, const std::string& flag, const std::string& value) {
  app.clear();
  std::vector<std::string> args{value, flag};  // CLI11 parses a reversed argv
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return "";
}

/// The message of the CLI::ValidationError f() throws ("" if none).
template <typename F>
std::string validationMessage(F&& f) {
  return test::thrownMessage<CLI::ValidationError>(std::forward<F>(f));
}

TEST(CliParse, NumberListTakesExactlyCountFiniteNumbers) {
  EXPECT_THAT(*parseNumberList("1,2.5,-3e2", 3), ElementsAre(1.0, 2.5, -300.0));
  EXPECT_THAT(*parseNumberList(" 1 ,\t+2 , .5", 3), ElementsAre(1.0, 2.0, 0.5));  // fields trimmed
  EXPECT_THAT(*parseNumberList("0.1", 1), ElementsAre(0.1));
  EXPECT_EQ((*parseNumberList("1.7976931348623157e308", 1))[0], DBL_MAX);
  EXPECT_FALSE(parseNumberList("1,2", 3));
  EXPECT_FALSE(parseNumberList("1,2,3,4", 3));
  EXPECT_FALSE(parseNumberList("1,,3", 3));
  EXPECT_FALSE(parseNumberList("1,2,", 3));
  EXPECT_FALSE(parseNumberList("", 1));
  for (const char* bad : {"nan", "inf", "-Infinity", "1e400", "0x10", "1,5", "1;5", "one"}) {
    EXPECT_FALSE(parseNumberList(bad, 1)) << bad;
  }
}

TEST(CliParse, NumberListValidatorSaysTheShapeAndTheValue) {
  CLI::App app;
  std::string value;
  app.add_option("--intrinsics", value)
      ->check(dqpose::tools::numberListValidator(4, "fx,fy,cx,cy"));
  EXPECT_EQ(parseError(app, "--intrinsics", "500,500,320,240"), "");
  EXPECT_EQ(value, "500,500,320,240");
  EXPECT_THAT(parseError(app, "--intrinsics", "500,500"),
              HasSubstr("expected fx,fy,cx,cy (4 numbers), got '500,500'"));
  EXPECT_THAT(parseError(app, "--intrinsics", "500,500,nan,240"),
              HasSubstr("(4 numbers), got '500,500,nan,240'"));
}

TEST(CliParse, OptionalNumberListKeepsEmptyFieldsAsNotGiven) {
  const auto v = parseOptionalNumberList("1e-3,,2, ", 4, "--imu-noise");
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0], 1e-3);
  EXPECT_FALSE(v[1]);
  EXPECT_EQ(v[2], 2.0);
  EXPECT_FALSE(v[3]);
  EXPECT_THAT(parseOptionalNumberList(",,,", 4, "--imu-noise"),
              ElementsAre(std::nullopt, std::nullopt, std::nullopt, std::nullopt));
  EXPECT_THAT(parseOptionalNumberList("0.5", 1, "--orientation-noise"), ElementsAre(0.5));
}

TEST(CliParse, OptionalNumberListNamesTheFlagAndTheFirstBadField) {
  EXPECT_EQ(validationMessage([] { parseOptionalNumberList("x,,,", 4, "--imu-noise"); }),
            "--imu-noise: 'x' is not a number");
  // A bad field is named before a wrong count, as the user typed it first.
  EXPECT_EQ(validationMessage([] { parseOptionalNumberList("1,inf", 7, "--extrinsic"); }),
            "--extrinsic: 'inf' is not a number");
  EXPECT_EQ(validationMessage([] { parseOptionalNumberList("0.1,0.2,0.3", 7, "--extrinsic"); }),
            "--extrinsic: expected 7 comma-separated values, got '0.1,0.2,0.3'");
  EXPECT_EQ(validationMessage([] { parseOptionalNumberList("1,2,", 2, "--pose-noise"); }),
            "--pose-noise: expected 2 comma-separated values, got '1,2,'");
  // A control byte in the value is shown escaped, never raw.
  EXPECT_EQ(validationMessage(
                [] { parseOptionalNumberList(std::string("1\x1b", 2), 1, "--pose-noise"); }),
            "--pose-noise: '1\\x1b' is not a number");
}

TEST(CliParse, ImageSizeIsWxHWithinOneTo16384) {
  const auto s = parseImageSize("640x480");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->width, 640);
  EXPECT_EQ(s->height, 480);
  EXPECT_EQ(parseImageSize("1X1")->width, 1);
  EXPECT_EQ(parseImageSize("16384x16384")->height, 16384);
  for (const char* bad : {"0x10", "10x0", "16385x10", "10x16385", "-1x10", "10", "10x", "x10",
                          "1.5x10", "10x10x10", "10 x 10", ""}) {
    EXPECT_FALSE(parseImageSize(bad)) << bad;
  }
  CLI::App app;
  std::string value;
  app.add_option("--size", value)->check(dqpose::tools::imageSizeValidator());
  EXPECT_EQ(parseError(app, "--size", "320x240"), "");
  EXPECT_THAT(parseError(app, "--size", "0x240"),
              HasSubstr("expected WxH with 1..16384 per side, got '0x240'"));
}

TEST(CliParse, FrameRangeIsFirstLastOrFirstOrOneFrame) {
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  const struct {
    const char* text;
    std::int64_t first, last;
  } good[] = {{"3:7", 3, 7},
              {"12:", 12, -1},
              {"5", 5, 5},
              {"4:4", 4, 4},
              {"0:9223372036854775807", 0, kMax}};
  for (const auto& g : good) {
    const auto r = parseFrameRange(g.text);
    ASSERT_TRUE(r) << g.text;
    EXPECT_EQ(r->first, g.first) << g.text;
    EXPECT_EQ(r->last, g.last) << g.text;
  }
  for (const char* bad :
       {"4:3", "-1", "-1:3", "2:-1", ":5", "1.5", "a:b", "1:2:3", "9223372036854775808", ""}) {
    EXPECT_FALSE(parseFrameRange(bad)) << bad;
  }
  CLI::App app;
  std::string value;
  app.add_option("--frames", value)->check(dqpose::tools::frameRangeValidator());
  EXPECT_EQ(parseError(app, "--frames", "0:"), "");
  EXPECT_THAT(parseError(app, "--frames", "4:3"),
              HasSubstr("expected FIRST:LAST, FIRST: or K (frame numbers >= 0), got '4:3'"));
}

TEST(CliParse, SecondsValidatorChecksTheRangeOnExactNanoseconds) {
  CLI::App app;
  std::string any, nonneg, pos;
  app.add_option("--start", any)->check(secondsValidator(SecondsRange::kAny));
  app.add_option("--max-dt", nonneg)->check(secondsValidator(SecondsRange::kNonNegative));
  app.add_option("--delta", pos)->check(secondsValidator(SecondsRange::kPositive));
  EXPECT_EQ(parseError(app, "--start", "-1.5"), "");
  EXPECT_EQ(parseError(app, "--start", "+2"), "");
  EXPECT_THAT(parseError(app, "--start", "x"), HasSubstr("'x' is not a number of seconds"));
  EXPECT_THAT(parseError(app, "--start", "nan"), HasSubstr("'nan' is not a number of seconds"));
  EXPECT_EQ(parseError(app, "--max-dt", "0"), "");
  EXPECT_THAT(parseError(app, "--max-dt", "-1e-9"), HasSubstr("must be >= 0 seconds, got -1e-9"));
  EXPECT_EQ(parseError(app, "--delta", "1e-9"), "");
  // 4e-10 s rounds to 0 ns: not a positive duration.
  EXPECT_THAT(parseError(app, "--delta", "4e-10"), HasSubstr("must be > 0 seconds, got 4e-10"));
  EXPECT_THAT(parseError(app, "--delta", "0"), HasSubstr("must be > 0 seconds, got 0"));
}

TEST(CliParse, SecondsToNsIsExact) {
  EXPECT_EQ(secondsToNs("1403636579.763555584"), 1403636579763555584);
  EXPECT_EQ(secondsToNs("+0.5"), 500000000);
  EXPECT_EQ(secondsToNs("-2"), -2000000000);
  EXPECT_EQ(secondsToNs("1.5e-9"), 2);  // halves away from zero
}

TEST(CliParse, NumberOptionStoresCheckedValuesAndSaysWhyOthersAreRefused) {
  CLI::App app;
  double rate = -7.0, gap = -7.0;
  addNumberOption(app, "--rate", &rate, "rate", NumberRule::kPositive);
  addNumberOption(app, "--gap", &gap, "gap", NumberRule::kNonNegative);
  EXPECT_EQ(parseError(app, "--rate", "200"), "");
  EXPECT_EQ(rate, 200.0);
  EXPECT_EQ(parseError(app, "--rate", " 0.1 "), "");
  EXPECT_EQ(rate, 0.1);
  EXPECT_EQ(parseError(app, "--gap", "0"), "");
  EXPECT_EQ(gap, 0.0);
  rate = -7.0;
  EXPECT_THAT(parseError(app, "--rate", "0"), HasSubstr("--rate: must be > 0, got '0'"));
  EXPECT_THAT(parseError(app, "--rate", "-1"), HasSubstr("--rate: must be > 0, got '-1'"));
  EXPECT_THAT(parseError(app, "--gap", "-0.5"), HasSubstr("--gap: must be >= 0, got '-0.5'"));
  EXPECT_THAT(parseError(app, "--rate", "nan"),
              HasSubstr("--rate: 'nan' is not a finite number (not finite)"));
  EXPECT_THAT(parseError(app, "--rate", "1e999"),
              HasSubstr("--rate: '1e999' is not a finite number (out of range)"));
  EXPECT_THAT(parseError(app, "--rate", "fast"),
              HasSubstr("--rate: 'fast' is not a finite number (not a number)"));
  EXPECT_EQ(rate, -7.0);  // a refused value is never stored
  // Never CLI::PositiveNumber's range with a 300-digit DBL_MAX.
  EXPECT_THAT(parseError(app, "--rate", "-1"), Not(HasSubstr("e+308")));
}

}  // namespace
