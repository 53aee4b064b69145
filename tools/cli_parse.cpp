// Command-line value parsing (tools/cli_parse.h).
#include "tools/cli_parse.h"

#include "fusion/io/text_scan.h"

namespace dqpose::tools {

namespace text = fusion::text;

namespace {

/// The comma-separated fields of s, each trimmed (text::splitCommas: "1,,2" has three).
std::vector<std::string_view> commaFields(std::string_view s) {
  std::vector<std::string_view> fields(text::splitCommas(s, nullptr, 0));
  text::splitCommas(s, fields.data(), fields.size());
  return fields;
}

/// A validator that accepts what `ok` accepts and otherwise says `expected`, got 'TEXT'. No
/// validator name: the option's type_name already says the shape.
template <typename Ok>
CLI::Validator acceptOr(Ok ok, const std::string& expected) {
  return CLI::Validator(
      [ok, expected](std::string& value) -> std::string {
        return ok(value) ? std::string() : "expected " + expected + ", got '" + value + "'";
      },
      "");
}

bool parseFrameNumber(std::string_view s, std::int64_t& v) {
  return text::parseInt64(s, v) == text::NumberStatus::kOk && v >= 0;
}

}  // namespace

std::optional<std::vector<double>> parseNumberList(std::string_view s, std::size_t count) {
  const std::vector<std::string_view> fields = commaFields(s);
  if (fields.size() != count) return std::nullopt;
  std::vector<double> out(count);
  for (std::size_t k = 0; k < count; ++k) {
    if (text::parseDouble(fields[k], out[k]) != text::NumberStatus::kOk) return std::nullopt;
  }
  return out;
}

CLI::Validator numberListValidator(std::size_t count, const std::string& shape) {
  return acceptOr([count](const std::string& v) { return parseNumberList(v, count).has_value(); },
                  shape + " (" + std::to_string(count) + " numbers)");
}

std::vector<std::optional<double>> parseOptionalNumberList(std::string_view s, std::size_t count,
                                                           const std::string& flag) {
  std::vector<std::optional<double>> out;
  for (const std::string_view field : commaFields(s)) {
    if (field.empty()) {
      out.emplace_back();
      continue;
    }
    double v = 0.0;
    if (text::parseDouble(field, v) != text::NumberStatus::kOk)
      throw CLI::ValidationError(flag + ": " + text::quoted(field) + " is not a number");
    out.emplace_back(v);
  }
  if (out.size() != count)
    throw CLI::ValidationError(flag + ": expected " + std::to_string(count) +
                               " comma-separated values, got '" + std::string(s) + "'");
  return out;
}

std::optional<ImageSize> parseImageSize(std::string_view s) {
  const std::size_t x = s.find_first_of("xX");
  if (x == std::string_view::npos) return std::nullopt;
  std::int64_t w = 0, h = 0;
  if (text::parseInt64(s.substr(0, x), w) != text::NumberStatus::kOk ||
      text::parseInt64(s.substr(x + 1), h) != text::NumberStatus::kOk) {
    return std::nullopt;
  }
  if (w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide) return std::nullopt;
  return ImageSize{static_cast<int>(w), static_cast<int>(h)};
}

CLI::Validator imageSizeValidator() {
  return acceptOr([](const std::string& v) { return parseImageSize(v).has_value(); },
                  "WxH with 1.." + std::to_string(kMaxImageSide) + " per side");
}

std::optional<FrameRange> parseFrameRange(std::string_view s) {
  FrameRange r;
  const std::size_t colon = s.find(':');
  if (colon == std::string_view::npos) {
    if (!parseFrameNumber(s, r.first)) return std::nullopt;
    r.last = r.first;
    return r;
  }
  if (!parseFrameNumber(s.substr(0, colon), r.first)) return std::nullopt;
  const std::string_view rest = s.substr(colon + 1);
  if (rest.empty()) return r;  // last = -1: to the end
  if (!parseFrameNumber(rest, r.last) || r.last < r.first) return std::nullopt;
  return r;
}

CLI::Validator frameRangeValidator() {
  return acceptOr([](const std::string& v) { return parseFrameRange(v).has_value(); },
                  "FIRST:LAST, FIRST: or K (frame numbers >= 0)");
}

CLI::Validator secondsValidator(SecondsRange range) {
  return CLI::Validator(
      [range](std::string& value) -> std::string {
        std::int64_t t_ns = 0;
        if (text::parseSecondsToNs(value, t_ns) != text::NumberStatus::kOk) {
          return "'" + value + "' is not a number of seconds";
        }
        if (range == SecondsRange::kNonNegative && t_ns < 0)
          return "must be >= 0 seconds, got " + value;
        if (range == SecondsRange::kPositive && t_ns <= 0)
          return "must be > 0 seconds, got " + value;
        return {};
      },
      "");
}

std::int64_t secondsToNs(std::string_view seconds) {
  std::int64_t t_ns = 0;
  text::parseSecondsToNs(seconds, t_ns);  // checked by secondsValidator
  return t_ns;
}

CLI::Option* addNumberOption(CLI::App& cmd, const std::string& names, double* target,
                             const std::string& description, NumberRule rule) {
  CLI::Option* option = cmd.add_option_function<std::string>(
      names,
      [names, target, rule](const std::string& value) {
        double v = 0.0;
        const auto status = text::parseDouble(text::trim(value), v);
        if (status != text::NumberStatus::kOk) {
          throw CLI::ValidationError(names + ": " + text::quoted(value) +
                                     " is not a finite number (" + text::describe(status) + ")");
        }
        if (rule == NumberRule::kPositive ? !(v > 0.0) : !(v >= 0.0)) {
          throw CLI::ValidationError(names + ": must be " +
                                     (rule == NumberRule::kPositive ? "> 0" : ">= 0") + ", got " +
                                     text::quoted(value));
        }
        *target = v;
      },
      description);
  return option->type_name(rule == NumberRule::kPositive ? "X>0" : "X>=0");
}

}  // namespace dqpose::tools
