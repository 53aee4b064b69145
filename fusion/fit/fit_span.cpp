// The fitted span and query-time checks (fit_span.h).
#include "fusion/fit/fit_span.h"

#include <algorithm>
#include <string>

#include "fusion/fit/fit.h"
#include "fusion/io/pose_log.h"

namespace dqpose::fusion {

TimeSpan fitSpan(const FitInputs& inputs, const FitOptions& options) {
  if (inputs.streams.empty()) throw InputError("fuse needs at least one pose stream (--poses)");
  TimeSpan span;
  bool first = true;
  auto extend = [&](std::int64_t a, std::int64_t b) {
    span.begin_ns = first ? a : std::min(span.begin_ns, a);
    span.end_ns = first ? b : std::max(span.end_ns, b);
    first = false;
  };
  for (const PoseStream& s : inputs.streams) {
    if (s.log.empty())
      throw InputError((s.log.path.empty() ? std::string("pose stream") : s.log.path) +
                       ": no poses");
    extend(s.log.t_ns.front(), s.log.t_ns.back());
  }
  if (inputs.imu) {
    const ImuLog& imu = *inputs.imu;
    if (imu.empty())
      throw InputError((imu.path.empty() ? std::string("IMU log") : imu.path) + ": no IMU samples");
    extend(imu.t_ns.front() - options.time_offset_ns, imu.t_ns.back() - options.time_offset_ns);
  }
  return span;
}

void checkQueryTimes(const std::vector<std::int64_t>& t_ns, const TimeSpan& span,
                     const std::string& source) {
  std::size_t before = 0, after = 0, first_bad = t_ns.size();
  for (std::size_t k = 0; k < t_ns.size(); ++k) {
    if (span.contains(t_ns[k])) continue;
    (t_ns[k] < span.begin_ns ? before : after) += 1;
    if (first_bad == t_ns.size()) first_bad = k;
  }
  if (first_bad == t_ns.size()) return;
  const std::size_t outside = before + after;
  std::string what = source.empty() ? std::string("query times") : source;
  what += ": " + std::to_string(outside) + " of " + std::to_string(t_ns.size()) +
          " query times are outside the fitted span [" + formatTimestamp(span.begin_ns) + ", " +
          formatTimestamp(span.end_ns) + "] s (" + std::to_string(before) + " before, " +
          std::to_string(after) + " after; the first is row " + std::to_string(first_bad + 1) +
          ", " + formatTimestamp(t_ns[first_bad]) +
          " s); the span is the union of the pose streams and the IMU's coverage; use --clamp to "
          "clamp query times to it";
  throw InputError(what);
}

}  // namespace dqpose::fusion
