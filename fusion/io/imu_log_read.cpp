// IMU log reader: `t[ns], wx, wy, wz, ax, ay, az` (EuRoC imu0/data.csv, MoCap2GT imu_data.txt).
// Physically impossible samples (beyond kMaxGyroRadS / kMaxAccelMS2 in an axis) are refused with
// FILE:LINE, like malformed ones.
#include <cmath>
#include <string>
#include <string_view>

#include "fusion/io/log_checks.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion {
namespace {

constexpr const char* kImuColumns[] = {"t[ns]", "wx", "wy", "wz", "ax", "ay", "az"};

/// Largest |component| of a gyro sample accepted [rad/s]: beyond the full scale of every gyro a
/// tracked rig carries (consumer MEMS +-2000..4000 deg/s = 35..70 rad/s, the widest high-rate MEMS
/// +-20000 deg/s = 349 rad/s), below the 1000 rad/s glitch of issue 12. A gyro in deg/s passes it
/// for motions slower than 500 deg/s and is then caught by its rate ratio
/// (fusion/calib/sensor_units.h); faster, the message names deg/s as a possible cause.
constexpr double kMaxGyroRadS = 500.0;
/// Largest |component| of an accelerometer sample [m/s^2]: 2000 m/s^2 = 204 g, the full scale of
/// the widest MEMS accelerometers (+-200 g); consumer IMUs saturate at 16 g.
constexpr double kMaxAccelMS2 = 2000.0;

/// Refuses a sample no IMU can measure: "FILE:LINE: column K (NAME): ...".
void checkPhysical(const double (&v)[6], const std::string& path, int line) {
  for (int k = 0; k < 6; ++k) {
    const bool gyro = k < 3;
    if (std::abs(v[k]) <= (gyro ? kMaxGyroRadS : kMaxAccelMS2)) continue;
    const std::string where = "column " + std::to_string(k + 2) + " (" + kImuColumns[k + 1] + "): ";
    if (gyro)
      detail::failAt(path, line,
                     where + detail::numberText(v[k]) +
                         " rad/s is beyond what any gyro measures (at most " +
                         detail::numberText(kMaxGyroRadS) +
                         " rad/s per axis; the widest MEMS gyros measure +-20000 deg/s = 349 "
                         "rad/s): a faulty sample, "
                         "or a gyro in deg/s (multiply by pi/180)");
    detail::failAt(path, line,
                   where + detail::numberText(v[k]) +
                       " m/s^2 is beyond what any IMU accelerometer measures (at most " +
                       detail::numberText(kMaxAccelMS2) +
                       " m/s^2 = 204 g per axis): a faulty sample, or not in m/s^2");
  }
}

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
                     "expected 7 comma-separated columns (t[ns], wx, wy, wz, ax, ay, az), found " +
                         std::to_string(n));
    }
    std::int64_t t_ns;
    detail::checkNumber(text::parseInt64(f[0], t_ns), path, ln, 1, kImuColumns[0], f[0],
                        " (IMU timestamps are integer nanoseconds)");
    for (int k = 0; k < 6; ++k)
      v[k] = detail::readValue(f[k + 1], path, ln, k + 2, kImuColumns[k + 1]);
    checkPhysical(v, path, ln);
    order.check(t_ns, ln, f[0]);
    log.t_ns.push_back(t_ns);
    log.gyro.emplace_back(v[0], v[1], v[2]);
    log.accel.emplace_back(v[3], v[4], v[5]);
    log.line.push_back(ln);
  }
  if (log.empty()) detail::failFile(path, "no data rows (empty file, or only comments)");
  if (auto warning = detail::nanosecondUnitWarning(path, log.line.front(), log.t_ns))
    log.warnings.push_back(*warning);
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

}  // namespace dqpose::fusion
