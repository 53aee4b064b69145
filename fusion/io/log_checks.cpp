#include "fusion/io/log_checks.h"

#include <algorithm>
#include <cmath>

namespace dqpose::fusion::detail {

void failAt(const std::string& path, int line, const std::string& message) {
  throw InputError(path, line, message);
}

void failFile(const std::string& path, const std::string& message) {
  throw InputError(path, message);
}

std::string numberText(double value) { return text::messageNumber(value); }

void failNumber(const std::string& path, int line, int column, const char* name,
                std::string_view token, text::NumberStatus status, const char* hint) {
  std::string message = "column " + std::to_string(column) + " (" + name + "): ";
  if (token.empty()) {
    message += "empty";
  } else {
    message += std::string(text::describe(status)) + ": " + text::quoted(token);
  }
  message += hint;
  failAt(path, line, message);
}

void failMagnitude(const std::string& path, int line, int column, const char* name,
                   std::string_view token) {
  failAt(path, line,
         "column " + std::to_string(column) + " (" + name + "): " + text::quoted(token) +
             " is too large (|value| above " + numberText(kMaxAbsValue) + " is refused)");
}

void failOutOfMemory(const std::string& path, std::size_t bytes) {
  failFile(path, "out of memory while reading it (" + std::to_string(bytes) + " bytes)");
}

std::optional<std::string> nanosecondUnitWarning(const std::string& path, int first_line,
                                                 const std::vector<std::int64_t>& t_ns) {
  if (t_ns.size() < 2) return std::nullopt;
  const double mean_step_ns =
      (static_cast<double>(t_ns.back()) - static_cast<double>(t_ns.front())) /
      static_cast<double>(t_ns.size() - 1);
  if (!(mean_step_ns < 1000.0)) return std::nullopt;
  return path + ":" + std::to_string(first_line) + ": timestamps are " + numberText(mean_step_ns) +
         " ns apart on average (" + numberText(1e3 / mean_step_ns) +
         " MHz): this format's timestamps are integer nanoseconds; are they seconds? (read as "
         "nanoseconds)";
}

void failQuaternion(const std::string& path, int line, double x, double y, double z, double w,
                    double n2) {
  const std::string q = "(x y z w) = (" + numberText(x) + " " + numberText(y) + " " +
                        numberText(z) + " " + numberText(w) + ")";
  if (n2 == 0.0) failAt(path, line, "quaternion is zero " + q);
  failAt(path, line,
         "quaternion norm " + numberText(std::sqrt(n2)) + " is outside [" +
             numberText(kMinQuaternionNorm) + ", " + numberText(kMaxQuaternionNorm) + "] " + q);
}

std::string TimeOrder::show(std::int64_t t_ns) const {
  return seconds_ ? formatTimestamp(t_ns) + " s" : std::to_string(t_ns) + " ns";
}

void TimeOrder::fail(std::int64_t t_ns, int line, std::string_view token) const {
  const std::string other = "line " + std::to_string(prev_line_);
  if (t_ns == prev_ns_) {
    std::string message = "duplicate timestamp " + show(t_ns) + " (same as " + other;
    if (token != prev_token_) {
      message += ": " + text::quoted(prev_token_) + " and " + text::quoted(token) +
                 " are equal to the nanosecond";
    }
    failAt(path_, line, message + ")");
  }
  failAt(path_, line,
         "timestamp " + show(t_ns) + " is before " + other + "'s " + show(prev_ns_) +
             " (timestamps must increase)");
}

std::size_t estimateRows(std::string_view text) {
  // Exact for small files; for large ones extrapolated from the first 256 KiB plus 5 %
  // (a full counting pass cost ~10 % of the read; an underestimate only means the
  // vectors grow once more).
  constexpr std::size_t kSample = std::size_t{1} << 18;
  if (text.size() <= kSample)
    return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  const auto in_sample =
      static_cast<double>(std::count(text.begin(), text.begin() + kSample, '\n'));
  const double per_byte = (in_sample + 1.0) / static_cast<double>(kSample);
  return static_cast<std::size_t>(1.05 * per_byte * static_cast<double>(text.size())) + 16;
}

}  // namespace dqpose::fusion::detail
