// IMU log reader: `t[ns], wx, wy, wz, ax, ay, az` (EuRoC imu0/data.csv, MoCap2GT imu_data.txt).
#include <string>
#include <string_view>

#include "fusion/io/log_checks.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

namespace fusion {
namespace {

constexpr const char* kImuColumns[] = {"t[ns]", "wx", "wy", "wz", "ax", "ay", "az"};

ImuLog readImu(std::string_view text, const std::string& path) {
  ImuLog log;
  log.path = path;
  const std::size_t rows = detail::estimateRows(text);
  text::reserveRows(log.t_ns, rows);
  text::reserveRows(log.gyro, rows);
  text::reserveRows(log.accel, rows);
  text::reserveRows(log.line, rows);

  detail::TimeOrder order(log.path, /*seconds=*/false);
  text::LineReader lines(text);
  std::string_view line;
  std::string_view f[7];
  double v[6];
  while (lines.next(line)) {
    const std::string_view data = text::dataPart(line);
    if (data.empty()) continue;
    const int ln = lines.number();
    const std::size_t n = text::splitCommas(data, f, 7);
    if (n != 7) {
      detail::failAt(path, ln,
                     "expected 7 comma-separated columns (t[ns], wx, wy, wz, ax, ay, az), found " + std::to_string(n));
    }
    std::int64_t t_ns;
    detail::checkNumber(text::parseInt64(f[0], t_ns), path, ln, 1, kImuColumns[0], f[0],
                        " (IMU timestamps are integer nanoseconds)");
    for (int k = 0; k < 6; ++k) v[k] = detail::readValue(f[k + 1], path, ln, k + 2, kImuColumns[k + 1]);
    order.check(t_ns, ln, f[0]);
    log.t_ns.push_back(t_ns);
    log.gyro.emplace_back(v[0], v[1], v[2]);
    log.accel.emplace_back(v[3], v[4], v[5]);
    log.line.push_back(ln);
  }
  if (log.empty()) detail::failFile(path, "no data rows (empty file, or only comments)");
  if (auto warning = detail::nanosecondUnitWarning(path, log.line.front(), log.t_ns)) log.warnings.push_back(*warning);
  return log;
}

}  // namespace

ImuLog readImuLogText(std::string_view text, const std::string& name) {
  return detail::namingFileOnBadAlloc(name, text.size(), [&] { return readImu(text, name); });
}

ImuLog readImuLog(const std::string& path) {
  const text::FileBuffer buffer = text::readFile(path);
  return readImuLogText(buffer.view(), path);
}

}  // namespace fusion
