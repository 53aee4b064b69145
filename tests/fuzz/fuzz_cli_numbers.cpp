// Fuzzes the number parsers behind every reader and every numeric CLI option: text::parseDouble,
// parseInt64, parseSecondsToNs, splitCommas / splitBlanks, quoted and messageNumber
// (fusion/io/text_scan), and the command-line parsers built on them (tools/cli_parse.cpp:
// number lists, sizes, frame ranges; addNumberOption, secondsValidator / secondsToNs parsed by
// CLI11 as `dqpose` does). Cross checks: seconds -> ns agrees with the double to rounding and
// prints back exactly; an accepted list, size or range keeps its shape and bounds; an accepted
// option value keeps its rule.
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "fusion/io/text_scan.h"
#include "fuzz_support.h"
#include "tools/cli_parse.h"

using namespace dqpose;

using dqpose::fuzz::check;
namespace text = fusion::text;

namespace {

void checkScalars(std::string_view s) {
  double d = 0.0;
  const text::NumberStatus sd = text::parseDouble(s, d);
  if (sd == text::NumberStatus::kOk) {
    check(std::isfinite(d), "parseDouble accepted a non-finite value");
    (void)text::messageNumber(d);
  }
  std::int64_t i = 0;
  if (text::parseInt64(s, i) == text::NumberStatus::kOk) {
    check(sd == text::NumberStatus::kOk && d == static_cast<double>(i),
          "parseInt64 and parseDouble disagree");
  }
  std::int64_t t = 0;
  if (text::parseSecondsToNs(s, t) == text::NumberStatus::kOk) {
    std::string back;
    text::appendSeconds(back, t);
    std::int64_t t2 = 0;
    check(text::parseSecondsToNs(back, t2) == text::NumberStatus::kOk && t2 == t,
          "appendSeconds does not read back");
    if (sd == text::NumberStatus::kOk) {
      // The exact ns, as a double, is d * 1e9 up to the rounding of both (and the 0.5 ns rounding).
      const double ns = d * 1e9;
      check(std::abs(static_cast<double>(t) - ns) <= 0.5 + 4e-16 * std::abs(ns) + 1e-6,
            "parseSecondsToNs disagrees with parseDouble");
    }
  }
  const std::string q = text::quoted(s);
  for (char c : q)
    check(static_cast<unsigned char>(c) >= 0x20 && c != 0x7f,
          "quoted() let a control byte through");
  check(q.size() <= 2 + 40 * 4 + 3, "quoted() is longer than 40 shown bytes");
}

void checkSplits(std::string_view s) {
  std::string_view fields[16];
  const std::size_t n = text::splitCommas(s, fields, 16);
  std::size_t commas = 0;
  for (char c : s) commas += c == ',';
  check(n == commas + 1, "splitCommas field count");
  for (std::size_t k = 0; k < std::min<std::size_t>(n, 16); ++k) checkScalars(fields[k]);
  const std::size_t m = text::splitBlanks(s, fields, 16);
  for (std::size_t k = 0; k < std::min<std::size_t>(m, 16); ++k)
    check(!fields[k].empty(), "empty blank-split field");
}

void checkValueParsers(std::string_view s) {
  for (std::size_t count = 1; count <= 4; ++count) {
    const auto list = dqpose::tools::parseNumberList(s, count);
    if (list) {
      check(list->size() == count, "parseNumberList returned another count");
      for (double v : *list) check(std::isfinite(v), "parseNumberList accepted a non-finite value");
    }
    try {
      const auto fields = dqpose::tools::parseOptionalNumberList(s, count, "--list");
      check(fields.size() == count, "parseOptionalNumberList returned another count");
      if (list) {
        for (std::size_t k = 0; k < count; ++k)
          check(fields[k] == (*list)[k], "the two list parsers disagree");
      }
    } catch (const CLI::ValidationError&) {
      check(!list, "parseOptionalNumberList refused a list parseNumberList accepted");
    }
  }
  if (const auto size = dqpose::tools::parseImageSize(s)) {
    check(size->width >= 1 && size->height >= 1 && size->width <= dqpose::tools::kMaxImageSide &&
              size->height <= dqpose::tools::kMaxImageSide,
          "parseImageSize accepted a size out of bounds");
  }
  if (const auto range = dqpose::tools::parseFrameRange(s)) {
    check(range->first >= 0 && (range->last == -1 || range->last >= range->first),
          "parseFrameRange accepted a bad range");
  }
}

void checkOptions(const std::string& value) {
  CLI::App app("fuzz");
  double rate = -1.0, gap = -1.0;
  std::string start;
  dqpose::tools::addNumberOption(app, "--rate", &rate, "rate",
                                 dqpose::tools::NumberRule::kPositive);
  dqpose::tools::addNumberOption(app, "--gap", &gap, "gap",
                                 dqpose::tools::NumberRule::kNonNegative);
  app.add_option("--start", start, "start")
      ->check(dqpose::tools::secondsValidator(dqpose::tools::SecondsRange::kPositive));
  for (const char* flag : {"--rate", "--gap", "--start"}) {
    std::vector<std::string> args{value, flag};  // CLI11 parses a reversed argv
    try {
      app.parse(args);
    } catch (const CLI::ParseError&) {
      app.clear();
      continue;
    }
    if (std::string(flag) == "--rate")
      check(std::isfinite(rate) && rate > 0.0, "--rate accepted a value <= 0");
    if (std::string(flag) == "--gap")
      check(std::isfinite(gap) && gap >= 0.0, "--gap accepted a value < 0");
    if (std::string(flag) == "--start")
      check(dqpose::tools::secondsToNs(start) > 0, "--start accepted a time <= 0");
    app.clear();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;
  const std::string_view s = dqpose::fuzz::asText(data, size);
  checkScalars(s);
  checkSplits(s);
  checkValueParsers(s);
  checkOptions(std::string(s));
  return 0;
}
