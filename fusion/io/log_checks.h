// Validation shared by the log readers (internal to fusion/): "FILE:LINE: message" errors,
// number checks with the column named, quaternion norm checks, strictly increasing time.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dq/quaternion.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion::detail {

[[noreturn]] void failAt(const std::string& path, int line, const std::string& message);
[[noreturn]] void failFile(const std::string& path, const std::string& message);

/// A double for a message (text::messageNumber).
std::string numberText(double value);

/// Throws "FILE:LINE: column K (NAME): not a number: 'tok'" unless status is kOk.
[[noreturn]] void failNumber(const std::string& path, int line, int column, const char* name,
                             std::string_view token, text::NumberStatus status,
                             const char* hint = "");

inline void checkNumber(text::NumberStatus status, const std::string& path, int line, int column,
                        const char* name, std::string_view token, const char* hint = "") {
  if (status != text::NumberStatus::kOk) failNumber(path, line, column, name, token, status, hint);
}

/// Largest |value| accepted in a log's number columns (positions [m], rates, accelerations,
/// quaternion components). Far beyond any real log, and low enough that squares and sums of
/// squares of a billion rows stay finite: 1e155 .. 1e308 used to pass the reader and overflow
/// to inf later, far from the line to blame.
inline constexpr double kMaxAbsValue = 1e12;

[[noreturn]] void failMagnitude(const std::string& path, int line, int column, const char* name,
                                std::string_view token);

/// The double in `token` (text::parseDouble), finite and within kMaxAbsValue; else throws
/// "FILE:LINE: column K (NAME): ..." (failNumber / failMagnitude).
inline double readValue(std::string_view token, const std::string& path, int line, int column,
                        const char* name) {
  double v = 0.0;
  checkNumber(text::parseDouble(token, v), path, line, column, name, token);
  if (!(std::abs(v) <= kMaxAbsValue)) failMagnitude(path, line, column, name, token);
  return v;
}

[[noreturn]] void failOutOfMemory(const std::string& path, std::size_t bytes);

/// Runs read() and turns an allocation failure into InputError "PATH: out of memory ..." (a
/// bare std::bad_alloc names no file).
template <typename Read>
auto namingFileOnBadAlloc(const std::string& path, std::size_t bytes, Read&& read)
    -> decltype(read()) {
  try {
    return read();
  } catch (const std::bad_alloc&) {
    failOutOfMemory(path, bytes);
  }
}

/// "FILE:LINE: timestamps are T ns apart on average ..." when the mean step of an integer-ns
/// log is below 1 us (a rate above 1 MHz: no tracker or IMU logs that fast; integer seconds read
/// as nanoseconds look exactly like this); nullopt otherwise.
std::optional<std::string> nanosecondUnitWarning(const std::string& path, int first_line,
                                                 const std::vector<std::int64_t>& t_ns);

/// Largest accepted deviation of |q|^2 from 1 that is kept as is (rounding of a unit quaternion).
inline constexpr double kUnitNormSquaredTolerance = 1e-14;
/// Accepted quaternion norms (others are refused).
inline constexpr double kMinQuaternionNorm = 0.9;
inline constexpr double kMaxQuaternionNorm = 1.1;

[[noreturn]] void failQuaternion(const std::string& path, int line, double x, double y, double z,
                                 double w, double n2);

/// The unit quaternion of file values (x, y, z, w): refused if zero or |q| outside
/// [0.9, 1.1]; divided by |q| unless already unit to rounding (then kept bit for bit).
inline Eigen::Quaterniond checkedQuaternion(double x, double y, double z, double w,
                                            const std::string& path, int line) {
  const double n2 = x * x + y * y + z * z + w * w;
  if (!(n2 >= kMinQuaternionNorm * kMinQuaternionNorm &&
        n2 <= kMaxQuaternionNorm * kMaxQuaternionNorm)) {
    failQuaternion(path, line, x, y, z, w, n2);
  }
  if (std::abs(n2 - 1.0) > kUnitNormSquaredTolerance) {
    const double n = std::sqrt(n2);
    return dq::quatFromXyzw(x / n, y / n, z / n, w / n);
  }
  return dq::quatFromXyzw(x, y, z, w);
}

/// Refuses duplicate or decreasing timestamps, naming both lines.
class TimeOrder {
 public:
  /// seconds: the file's unit is seconds (messages print seconds) rather than ns.
  TimeOrder(const std::string& path, bool seconds) : path_(path), seconds_(seconds) {}

  void check(std::int64_t t_ns, int line, std::string_view token) {
    if (have_ && t_ns <= prev_ns_) fail(t_ns, line, token);
    prev_ns_ = t_ns;
    prev_line_ = line;
    prev_token_ = token;
    have_ = true;
  }

 private:
  [[noreturn]] void fail(std::int64_t t_ns, int line, std::string_view token) const;
  std::string show(std::int64_t t_ns) const;

  const std::string& path_;
  bool seconds_;
  bool have_ = false;
  std::int64_t prev_ns_ = 0;
  int prev_line_ = 0;
  std::string_view prev_token_;
};

/// Row count for reserve(): '\n' + 1 for small texts, an estimate (+5 %) from the first 256 KiB for
/// large ones.
std::size_t estimateRows(std::string_view text);

}  // namespace dqpose::fusion::detail
