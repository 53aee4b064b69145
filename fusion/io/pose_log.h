// In-memory pose and IMU logs, and the file readers / writers for them.
//
// Time is int64 nanoseconds, exactly as in the file (TUM seconds are parsed digit by digit
// into nanoseconds, no double on the way, so epoch timestamps ~1.4e18 ns lose nothing).
// Math code converts to double seconds relative to a per-log origin (secondsSince()).
//
// Poses are world_T_body: p_world = R(q) p_body + p. Quaternions are kept as read,
// normalized (norm in [0.9, 1.1] is accepted and renormalized); sign flips between rows are
// kept too (q and -q are the same rotation; consumers align signs when they need to).
//
// Every reader validates strictly (DESIGN.md "File formats") and throws InputError with
// "FILE:LINE: what is wrong" on the first bad line ("FILE: what is wrong" when no line is
// to blame: missing or unreadable file, no data rows, KITTI timestamp count). Number columns
// must be finite with |value| <= 1e12 (detail::kMaxAbsValue). Each reader has a twin that
// reads text in memory (readPoseLogText ...), for tests and fuzzers.
//
// File formats read (format detected from the first data row unless PoseReadOptions.format
// says otherwise; blank lines and lines whose first non-blank character is `#` are skipped
// everywhere; a trailing '\r' (CRLF files) is ignored):
//   TUM    `t tx ty tz qx qy qz qw`, t in seconds, separated by spaces/tabs (8 columns).
//   EuRoC  `t[ns], px, py, pz, qw, qx, qy, qz[, ...]` (commas, optional blanks around them;
//          w FIRST; columns after the 8th are ignored, e.g. the velocity and biases of
//          state_groundtruth_estimate0/data.csv). t is an integer in nanoseconds.
//   KITTI  12 numbers `r00 r01 r02 tx r10 r11 r12 ty r20 r21 r22 tz` (3x4 row-major [R|t]);
//          timestamps come from PoseReadOptions (times file or rate). R must be orthonormal
//          to 0.1 (||R^T R - I||_F) with det > 0; it is projected onto the nearest rotation
//          (polar decomposition by SVD) before conversion to a quaternion.
//   Detection: a comma in the first data row -> EuRoC; else 8 columns -> TUM, 12 -> KITTI.
//
// Seconds -> nanoseconds: the decimal text (optional sign, digits, '.', digits, optional
// exponent `e[+-]N`, as KITTI's times.txt uses) is converted exactly with integer
// arithmetic; digits below 1 ns are rounded to the nearest ns, halves away from zero
// ("0.0000000015" -> 2 ns, "-0.0000000015" -> -2 ns). |t| must be below 2^63 ns (~292 years).
//
// Quaternion normalization: q / |q| when | |q|^2 - 1 | > 1e-14; a quaternion already unit to
// rounding is kept bit for bit, so read -> writeTum -> read reproduces every double exactly.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/io/input_error.h"

namespace dqpose::fusion {

class OutputFile;  // fusion/io/output_file.h

enum class PoseFormat { kAuto, kTum, kEuroc, kKitti };

/// "auto", "tum", "euroc", "kitti" -> PoseFormat; nullopt for anything else.
std::optional<PoseFormat> parsePoseFormat(std::string_view name);
/// The lower-case name parsePoseFormat() accepts.
const char* poseFormatName(PoseFormat format);

struct PoseLog {
  std::string path;                          ///< where it was read from (for messages)
  std::vector<std::int64_t> t_ns;            ///< strictly increasing
  std::vector<Eigen::Quaterniond> rotation;  ///< world_R_body, unit norm, signs as in the file
  std::vector<Eigen::Vector3d> position;     ///< world_p_body [m]
  std::vector<int> line;              ///< 1-based source line of each row (0 if made in memory)
  std::vector<std::string> warnings;  ///< "FILE:LINE: ..." the reader noticed (not errors)

  std::size_t size() const { return t_ns.size(); }
  bool empty() const { return t_ns.empty(); }
};

struct ImuLog {
  std::string path;
  std::vector<std::int64_t> t_ns;      ///< strictly increasing
  std::vector<Eigen::Vector3d> gyro;   ///< [rad/s], IMU frame
  std::vector<Eigen::Vector3d> accel;  ///< specific force [m/s^2], IMU frame (+g up at rest)
  std::vector<int> line;
  std::vector<std::string> warnings;  ///< "FILE:LINE: ..." the reader noticed (not errors)

  std::size_t size() const { return t_ns.size(); }
  bool empty() const { return t_ns.empty(); }
};

struct PoseReadOptions {
  PoseFormat format = PoseFormat::kAuto;
  /// KITTI only (ignored otherwise): timestamps from a file (one time in seconds per row,
  /// strictly increasing, as many rows as poses) or a fixed rate (t_k = k / rate, from 0).
  /// Exactly one of the two must be given for a KITTI log.
  std::optional<std::string> kitti_times_path;
  std::optional<double> kitti_rate_hz;
};

/// Reads a pose log (TUM, EuRoC ground-truth CSV or KITTI), format detected from content
/// unless options.format says otherwise. Throws InputError (also for running out of memory:
/// "PATH: out of memory ..."). Warnings go to PoseLog::warnings: a EuRoC CSV whose timestamps
/// are less than 1 us apart on average (integer seconds taken as nanoseconds?).
PoseLog readPoseLog(const std::string& path, const PoseReadOptions& options = {});

/// readPoseLog on text already in memory; `name` stands for the file in messages (and in
/// PoseLog::path). The entry point for fuzzing. A KITTI times file is still read from its path.
PoseLog readPoseLogText(std::string_view text, const std::string& name,
                        const PoseReadOptions& options = {});

/// Reads an IMU log: `t[ns], wx, wy, wz, ax, ay, az` (exactly 7 comma-separated columns,
/// blanks around commas allowed) with or without a `#` header line (EuRoC imu0/data.csv,
/// MoCap2GT imu_data.txt). Throws InputError. Warnings as readPoseLog's (ImuLog::warnings).
ImuLog readImuLog(const std::string& path);

/// readImuLog on text in memory, `name` standing for the file.
ImuLog readImuLogText(std::string_view text, const std::string& name);

/// Reads query timestamps: the first column of a plain list (seconds) or of any pose log
/// (its own time unit: seconds for whitespace-separated files such as TUM, integer ns for
/// comma-separated ones such as EuRoC). Every row must have as many columns as the first;
/// a KITTI pose file (12 columns, no time) is refused. The order is kept as given (not
/// required to increase; duplicates allowed). Throws InputError.
std::vector<std::int64_t> readTimestamps(const std::string& path);

/// readTimestamps on text in memory, `name` standing for the file.
std::vector<std::int64_t> readTimestampsText(std::string_view text, const std::string& name);

/// The TUM text of a log: `# timestamp tx ty tz qx qy qz qw`, then one row per pose with
/// the timestamp printed exactly from t_ns with 9 decimals (formatTimestamp) and every other
/// number in the shortest form that reads back as the same double (std::to_chars).
/// Rows are written in the log's order (increasing time is not required here).
/// Throws std::invalid_argument if the vectors' sizes differ, std::runtime_error naming
/// the row if a value is NaN/Inf.
std::string formatTum(const PoseLog& log);

/// Writes formatTum(log) to `path` through OutputFile (fusion/io/output_file.h): a new name or
/// a regular file is replaced atomically (temp + rename), a FIFO or device is written straight
/// through, a symlink's target is written. On any error nothing is left under `path` and no
/// temporary file remains. Throws OutputError "PATH: cannot write: REASON", or what formatTum
/// throws (then no file is made at all).
void writeTum(const std::string& path, const PoseLog& log);

/// Writes formatTum(log) into an open OutputFile (in 1 MiB chunks, without commit()): for
/// callers that open the output before their work, to fail early. Throws as above.
void writeTum(OutputFile& file, const PoseLog& log);

/// t_ns as seconds with exactly 9 decimals, no rounding: -1 -> "-0.000000001".
std::string formatTimestamp(std::int64_t t_ns);

/// Seconds from origin_ns to t_ns as a double (exact for spans below ~100 days).
inline double secondsSince(std::int64_t t_ns, std::int64_t origin_ns) {
  return static_cast<double>(t_ns - origin_ns) * 1e-9;
}

}  // namespace dqpose::fusion
