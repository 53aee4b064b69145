// The one place for parsing command-line values (issue 14 item 5): number lists, image sizes,
// frame ranges, seconds and checked numbers. Every number is read by fusion/io/text_scan's
// parsers, as the readers read files (correctly rounded, no locale, no NaN / Inf), and every
// refusal names the option and the value it got. Lists of names (--method, --axes) use CLI11's
// own ->delimiter(','); a tuple of numbers is one token parsed here, so that its message can
// say the shape ("expected fx,fy,cx,cy (4 numbers), got '1,2'").
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dqpose::tools {

/// "a,b,c": exactly `count` comma-separated finite numbers (fields trimmed of blanks); nullopt
/// if the text is anything else.
std::optional<std::vector<double>> parseNumberList(std::string_view text, std::size_t count);

/// Checks that an option's text is parseNumberList(text, count): "expected SHAPE (N numbers),
/// got 'TEXT'", SHAPE e.g. "fx,fy,cx,cy".
CLI::Validator numberListValidator(std::size_t count, const std::string& shape);

/// "a,,c": exactly `count` comma-separated fields, an empty field nullopt ("not given"). Throws
/// CLI::ValidationError "FLAG: 'x' is not a number" (the first bad field) or "FLAG: expected N
/// comma-separated values, got 'TEXT'".
std::vector<std::optional<double>> parseOptionalNumberList(std::string_view text, std::size_t count,
                                                           const std::string& flag);

/// An image size in pixels.
struct ImageSize {
  int width = 0;
  int height = 0;
};
/// The largest image side parseImageSize takes [px].
inline constexpr int kMaxImageSide = 16384;
/// "WxH" (or "WXH"), integers in 1..kMaxImageSide; nullopt otherwise.
std::optional<ImageSize> parseImageSize(std::string_view text);
/// Checks parseImageSize: "expected WxH with 1..16384 per side, got 'TEXT'".
CLI::Validator imageSizeValidator();

/// Inclusive frame numbers; last == -1: to the end of the timeline.
struct FrameRange {
  std::int64_t first = 0;
  std::int64_t last = -1;
};
/// "FIRST:LAST" (LAST >= FIRST), "FIRST:" (to the end) or "K" (one frame); numbers >= 0.
std::optional<FrameRange> parseFrameRange(std::string_view text);
/// Checks parseFrameRange: "expected FIRST:LAST, FIRST: or K (frame numbers >= 0), got 'TEXT'".
CLI::Validator frameRangeValidator();

/// Which values a seconds option takes.
enum class SecondsRange { kAny, kNonNegative, kPositive };
/// Checks that an option's text is a time or duration in seconds (parsed exactly into ns by
/// fusion::text::parseSecondsToNs; a leading '+' is allowed) inside `range`: "'x' is not a
/// number of seconds", "must be >= 0 seconds, got -1", "must be > 0 seconds, got 0".
CLI::Validator secondsValidator(SecondsRange range);
/// The nanoseconds of a text secondsValidator accepted.
std::int64_t secondsToNs(std::string_view seconds);

enum class NumberRule { kPositive, kNonNegative };
/// Adds the number option `names` (e.g. "--rate") stored in *target, parsed by
/// fusion::text::parseDouble instead of CLI11's own conversion. NaN, Inf, overflow and values
/// breaking `rule` are usage errors with short messages ("--rate: 'nan' is not a finite number
/// (not finite)", "--rate: must be > 0, got '-1'"; never CLI::PositiveNumber's "not in range
/// 2.22507e-308 to 1.79769e+308").
CLI::Option* addNumberOption(CLI::App& cmd, const std::string& names, double* target,
                             const std::string& description, NumberRule rule);

}  // namespace dqpose::tools
