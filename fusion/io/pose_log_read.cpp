// Pose log readers: TUM, EuRoC ground-truth CSV, KITTI; plain timestamp lists.
// Conventions and validation rules: see fusion/pose_log.h.
#include <Eigen/SVD>
#include <cmath>
#include <string>
#include <string_view>

#include "dq/quaternion.h"
#include "fusion/io/log_checks.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion {
namespace {

using detail::checkNumber;
using detail::failAt;
using detail::failFile;
using text::NumberStatus;

constexpr const char* kTumColumns[] = {"t", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
constexpr const char* kEurocColumns[] = {"t[ns]", "px", "py", "pz", "qw", "qx", "qy", "qz"};
constexpr const char* kKittiColumns[] = {"r00", "r01", "r02", "tx",  "r10", "r11",
                                         "r12", "ty",  "r20", "r21", "r22", "tz"};
constexpr const char* kEurocTimeHint = " (EuRoC CSV timestamps are integer nanoseconds)";

/// Largest accepted ||R^T R - I||_F of a KITTI rotation block before projection.
constexpr double kKittiOrthonormalTolerance = 0.1;

[[noreturn]] void noDataRows(const std::string& path) {
  failFile(path, "no data rows (empty file, or only comments)");
}

void reserveRows(PoseLog& log, std::string_view text) {
  const std::size_t n = detail::estimateRows(text);
  text::reserveRows(log.t_ns, n);
  text::reserveRows(log.rotation, n);
  text::reserveRows(log.position, n);
  text::reserveRows(log.line, n);
}

void pushRow(PoseLog& log, std::int64_t t_ns, const Eigen::Quaterniond& q, const Eigen::Vector3d& p,
             int line) {
  log.t_ns.push_back(t_ns);
  log.rotation.push_back(q);
  log.position.push_back(p);
  log.line.push_back(line);
}

/// Out-of-range seconds are usually nanoseconds in a blank-separated file.
const char* secondsHint(NumberStatus status) {
  return status == NumberStatus::kOutOfRange
             ? " (timestamps here are seconds: nanoseconds need a CSV file)"
             : "";
}

std::string columnsHint(std::string_view data) {
  return data.find(',') != std::string_view::npos ? " (the row has commas: EuRoC CSV?)" : "";
}

PoseFormat detectFormat(const std::string& path, std::string_view text) {
  text::LineReader lines(text);
  std::string_view line;
  while (lines.next(line)) {
    const std::string_view data = text::dataPart(line);
    if (data.empty()) continue;
    if (data.find(',') != std::string_view::npos) return PoseFormat::kEuroc;
    std::string_view fields[13];
    const std::size_t n = text::splitBlanks(data, fields, 13);
    if (n == 8) return PoseFormat::kTum;
    if (n == 12) return PoseFormat::kKitti;
    failAt(path, lines.number(),
           "cannot tell the pose log format from " + std::to_string(n) +
               " columns (TUM has 8 blank-separated columns, KITTI 12; EuRoC CSV uses commas)");
  }
  noDataRows(path);
}

PoseLog readTum(const std::string& path, std::string_view text) {
  PoseLog log;
  log.path = path;
  reserveRows(log, text);
  detail::TimeOrder order(log.path, /*seconds=*/true);
  text::LineReader lines(text);
  std::string_view line;
  std::string_view f[9];
  double v[7];
  while (lines.next(line)) {
    const std::string_view data = text::dataPart(line);
    if (data.empty()) continue;
    const int ln = lines.number();
    const std::size_t n = text::splitBlanks(data, f, 9);
    if (n != 8) {
      failAt(path, ln,
             "expected 8 columns (t tx ty tz qx qy qz qw), found " + std::to_string(n) +
                 columnsHint(data));
    }
    std::int64_t t_ns;
    const NumberStatus t_status = text::parseSecondsToNs(f[0], t_ns);
    checkNumber(t_status, path, ln, 1, kTumColumns[0], f[0], secondsHint(t_status));
    for (int k = 0; k < 7; ++k)
      v[k] = detail::readValue(f[k + 1], path, ln, k + 2, kTumColumns[k + 1]);
    const Eigen::Quaterniond q = detail::checkedQuaternion(v[3], v[4], v[5], v[6], path, ln);
    order.check(t_ns, ln, f[0]);
    pushRow(log, t_ns, q, Eigen::Vector3d(v[0], v[1], v[2]), ln);
  }
  if (log.empty()) noDataRows(path);
  return log;
}

PoseLog readEuroc(const std::string& path, std::string_view text) {
  PoseLog log;
  log.path = path;
  reserveRows(log, text);
  detail::TimeOrder order(log.path, /*seconds=*/false);
  text::LineReader lines(text);
  std::string_view line;
  std::string_view f[8];
  double v[7];
  while (lines.next(line)) {
    const std::string_view data = text::dataPart(line);
    if (data.empty()) continue;
    const int ln = lines.number();
    const std::size_t n = text::splitCommas(data, f, 8);
    if (n < 8) {
      failAt(path, ln,
             "expected at least 8 comma-separated columns (t[ns], px, py, pz, qw, qx, qy, qz), "
             "found " +
                 std::to_string(n));
    }
    std::int64_t t_ns;
    checkNumber(text::parseInt64(f[0], t_ns), path, ln, 1, kEurocColumns[0], f[0], kEurocTimeHint);
    for (int k = 0; k < 7; ++k)
      v[k] = detail::readValue(f[k + 1], path, ln, k + 2, kEurocColumns[k + 1]);
    // File order: px py pz qw qx qy qz (w first).
    const Eigen::Quaterniond q = detail::checkedQuaternion(v[4], v[5], v[6], v[3], path, ln);
    order.check(t_ns, ln, f[0]);
    pushRow(log, t_ns, q, Eigen::Vector3d(v[0], v[1], v[2]), ln);
  }
  if (log.empty()) noDataRows(path);
  if (auto warning = detail::nanosecondUnitWarning(path, log.line.front(), log.t_ns))
    log.warnings.push_back(*warning);
  return log;
}

/// Nearest rotation to a (nearly orthonormal, det > 0) 3x3 block, as a unit quaternion.
Eigen::Quaterniond kittiRotation(const Eigen::Matrix3d& m, const std::string& path, int line) {
  const double off = (m.transpose() * m - Eigen::Matrix3d::Identity()).norm();
  if (!(off <= kKittiOrthonormalTolerance)) {
    failAt(path, line,
           "rotation block is not orthonormal: ||R^T R - I|| = " + detail::numberText(off) +
               " (accepted up to " + detail::numberText(kKittiOrthonormalTolerance) + ")");
  }
  if (m.determinant() <= 0.0) {
    failAt(path, line,
           "rotation block has determinant " + detail::numberText(m.determinant()) +
               " (a reflection)");
  }
  // Polar decomposition: the orthonormal factor U V^T of M = U S V^T is the nearest rotation
  // in the Frobenius norm (det(U V^T) = +1 because det(M) > 0).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  const Eigen::Quaterniond q(r);  // Eigen's matrix -> quaternion (largest-diagonal branch)
  return detail::checkedQuaternion(q.x(), q.y(), q.z(), q.w(), path, line);
}

/// A KITTI times file: one time in seconds per row, strictly increasing.
std::vector<std::int64_t> readSecondsList(const std::string& path) {
  const text::FileBuffer buffer = text::readFile(path);
  const std::string_view text = buffer.view();
  std::vector<std::int64_t> out;
  text::reserveRows(out, detail::estimateRows(text));
  detail::TimeOrder order(path, /*seconds=*/true);
  text::LineReader lines(text);
  std::string_view line;
  std::string_view f[2];
  while (lines.next(line)) {
    const std::string_view data = text::dataPart(line);
    if (data.empty()) continue;
    const int ln = lines.number();
    const std::size_t n = text::splitBlanks(data, f, 2);
    if (n != 1) failAt(path, ln, "expected 1 column (time in seconds), found " + std::to_string(n));
    std::int64_t t_ns;
    checkNumber(text::parseSecondsToNs(f[0], t_ns), path, ln, 1, "t", f[0]);
    order.check(t_ns, ln, f[0]);
    out.push_back(t_ns);
  }
  if (out.empty()) noDataRows(path);
  return out;
}

PoseLog readKitti(const std::string& path, std::string_view text, const PoseReadOptions& options) {
  const bool have_times = options.kitti_times_path.has_value();
  const bool have_rate = options.kitti_rate_hz.has_value();
  if (have_times && have_rate) {
    failFile(path, "KITTI timestamps: give either a times file or a rate, not both");
  }
  if (!have_times && !have_rate) {
    failFile(path, "a KITTI pose log has no timestamps: give a times file or a rate");
  }
  if (have_rate && !(std::isfinite(*options.kitti_rate_hz) && *options.kitti_rate_hz > 0.0)) {
    failFile(path, "KITTI rate must be a positive number of Hz, got " +
                       detail::numberText(*options.kitti_rate_hz));
  }

  PoseLog log;
  log.path = path;
  reserveRows(log, text);
  text::LineReader lines(text);
  std::string_view line;
  std::string_view f[13];
  double v[12];
  while (lines.next(line)) {
    const std::string_view data = text::dataPart(line);
    if (data.empty()) continue;
    const int ln = lines.number();
    const std::size_t n = text::splitBlanks(data, f, 13);
    if (n != 12) {
      failAt(path, ln,
             "expected 12 columns (KITTI 3x4 [R|t], row-major), found " + std::to_string(n) +
                 columnsHint(data));
    }
    for (int k = 0; k < 12; ++k) v[k] = detail::readValue(f[k], path, ln, k + 1, kKittiColumns[k]);
    Eigen::Matrix3d m;
    m << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    const Eigen::Quaterniond q = kittiRotation(m, path, ln);
    pushRow(log, 0, q, Eigen::Vector3d(v[3], v[7], v[11]), ln);
  }
  if (log.empty()) noDataRows(path);

  if (have_times) {
    const std::vector<std::int64_t> times = readSecondsList(*options.kitti_times_path);
    if (times.size() != log.size()) {
      failFile(path, std::to_string(log.size()) + " KITTI poses but " +
                         std::to_string(times.size()) + " timestamps in " +
                         *options.kitti_times_path);
    }
    log.t_ns = times;
  } else {
    const long double step_ns = 1e9L / static_cast<long double>(*options.kitti_rate_hz);
    const long double last_ns = static_cast<long double>(log.size() - 1) * step_ns;
    if (!(last_ns < 0x1p63L)) {
      const double last_s = static_cast<double>(log.size() - 1) / *options.kitti_rate_hz;
      failFile(path, "KITTI rate " + detail::numberText(*options.kitti_rate_hz) +
                         " Hz is too low: pose " + std::to_string(log.size()) + " would be at " +
                         detail::numberText(last_s) +
                         " s, beyond the int64 nanosecond range (~292 years)");
    }
    for (std::size_t k = 0; k < log.size(); ++k) {
      log.t_ns[k] = static_cast<std::int64_t>(std::llround(static_cast<long double>(k) * step_ns));
      if (k > 0 && log.t_ns[k] <= log.t_ns[k - 1]) {
        failFile(path, "KITTI rate " + detail::numberText(*options.kitti_rate_hz) +
                           " Hz is too high: consecutive poses would share a nanosecond");
      }
    }
  }
  return log;
}

}  // namespace

std::optional<PoseFormat> parsePoseFormat(std::string_view name) {
  if (name == "auto") return PoseFormat::kAuto;
  if (name == "tum") return PoseFormat::kTum;
  if (name == "euroc") return PoseFormat::kEuroc;
  if (name == "kitti") return PoseFormat::kKitti;
  return std::nullopt;
}

const char* poseFormatName(PoseFormat format) {
  switch (format) {
    case PoseFormat::kAuto:
      return "auto";
    case PoseFormat::kTum:
      return "tum";
    case PoseFormat::kEuroc:
      return "euroc";
    case PoseFormat::kKitti:
      return "kitti";
  }
  return "auto";
}

PoseLog readPoseLogText(std::string_view text, const std::string& name,
                        const PoseReadOptions& options) {
  return detail::namingFileOnBadAlloc(name, text.size(), [&] {
    const PoseFormat format =
        options.format == PoseFormat::kAuto ? detectFormat(name, text) : options.format;
    switch (format) {
      case PoseFormat::kTum:
        return readTum(name, text);
      case PoseFormat::kEuroc:
        return readEuroc(name, text);
      case PoseFormat::kKitti:
        return readKitti(name, text, options);
      case PoseFormat::kAuto:
        break;
    }
    failFile(name, "unknown pose log format");
  });
}

PoseLog readPoseLog(const std::string& path, const PoseReadOptions& options) {
  const text::FileBuffer buffer = text::readFile(path);
  return readPoseLogText(buffer.view(), path, options);
}

std::vector<std::int64_t> readTimestampsText(std::string_view text, const std::string& path) {
  return detail::namingFileOnBadAlloc(path, text.size(), [&] {
    std::vector<std::int64_t> out;
    text::reserveRows(out, detail::estimateRows(text));
    text::LineReader lines(text);
    std::string_view line;
    std::string_view f[1];
    bool csv = false;
    std::size_t columns = 0;
    int first_line = 0;
    while (lines.next(line)) {
      const std::string_view data = text::dataPart(line);
      if (data.empty()) continue;
      const int ln = lines.number();
      if (columns == 0) {
        csv = data.find(',') != std::string_view::npos;
        first_line = ln;
      }
      const std::size_t n = csv ? text::splitCommas(data, f, 1) : text::splitBlanks(data, f, 1);
      if (columns == 0) {
        columns = n;
        if (!csv && n == 12) failAt(path, ln, "a KITTI pose log (12 columns) has no timestamps");
      } else if (n != columns) {
        failAt(path, ln,
               "expected " + std::to_string(columns) + " columns like line " +
                   std::to_string(first_line) + ", found " + std::to_string(n));
      }
      std::int64_t t_ns;
      if (csv) {
        checkNumber(text::parseInt64(f[0], t_ns), path, ln, 1, "t[ns]", f[0],
                    " (comma-separated files carry integer nanoseconds)");
      } else {
        const NumberStatus t_status = text::parseSecondsToNs(f[0], t_ns);
        checkNumber(t_status, path, ln, 1, "t", f[0], secondsHint(t_status));
      }
      out.push_back(t_ns);
    }
    if (out.empty()) noDataRows(path);
    return out;
  });
}

std::vector<std::int64_t> readTimestamps(const std::string& path) {
  const text::FileBuffer buffer = text::readFile(path);
  return readTimestampsText(buffer.view(), path);
}

}  // namespace dqpose::fusion
