#include "fusion/interp/time_grid.h"

#include <cmath>
#include <string>

#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion {

std::vector<std::int64_t> timeGrid(std::int64_t start_ns, std::int64_t end_ns, double rate_hz,
                                   std::size_t max_samples) {
  auto number = [](double v) { return text::messageNumber(v); };
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0)) {
    throw InputError("rate must be a positive number of Hz, got " + number(rate_hz));
  }
  if (end_ns < start_ns) {
    throw InputError("time span ends (" + formatTimestamp(end_ns) + " s) before it starts (" +
                     formatTimestamp(start_ns) + " s)");
  }
  const long double step_ns = 1e9L / static_cast<long double>(rate_hz);
  const long double span_ns = static_cast<long double>(end_ns) - static_cast<long double>(start_ns);
  const long double expected = std::floor(span_ns / step_ns) + 1.0L;
  if (expected > static_cast<long double>(max_samples)) {
    throw InputError("rate " + number(rate_hz) + " Hz over " + formatTimestamp(end_ns - start_ns) +
                     " s gives " + number(static_cast<double>(expected)) + " samples (limit " +
                     std::to_string(max_samples) + ")");
  }
  std::vector<std::int64_t> out;
  out.reserve(static_cast<std::size_t>(expected) + 1);
  for (std::size_t k = 0;; ++k) {
    const long double offset = std::round(static_cast<long double>(k) * step_ns);
    if (offset > span_ns) break;
    out.push_back(start_ns + static_cast<std::int64_t>(offset));
  }
  return out;
}

}  // namespace dqpose::fusion
