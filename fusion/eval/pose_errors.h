// Per-pose errors of an evaluation: the table `dqpose eval --errors FILE.csv` writes and
// `dqpose plot --errors FILE.csv` reads back (for plots and scripts: numpy, pandas, gnuplot).
// One row per matched pose, in reference-time order; definitions in fusion/eval/eval.h.
//
// CSV: one header line, then one row per matched pose, comma separated, no blanks:
//   t_s,ape_translation_m,ape_rotation_deg,rpe_end_s,rpe_translation_m,rpe_rotation_deg
//   t_s                 reference timestamp of the matched pose [s], exact (9 decimals, as TUM)
//   ape_translation_m   | t(Q_i) - t(P_i) | [m]
//   ape_rotation_deg    angle(R(Q_i)^-1 R(P_i)) [deg]
//   rpe_end_s           reference time of the pose j that ends the RPE pair (i, j) starting here
//   rpe_translation_m   |t(E_ij)| [m] of that pair
//   rpe_rotation_deg    angle(R(E_ij)) [deg] of that pair
// The three rpe_ fields are all empty when no pair starts at pose i (near the end of the log,
// before a gap longer than the RPE delta, or skipped without all-pairs). Every other number is
// written in the shortest form that reads back as the same double.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "fusion/eval/eval.h"
#include "fusion/io/pose_log.h"

namespace dqpose::fusion {

class OutputFile;

struct PoseErrorRow {
  std::int64_t t_ns = 0;  ///< reference time of the matched pose
  double ape_translation_m = 0.0;
  double ape_rotation_deg = 0.0;
  std::optional<std::int64_t> rpe_end_ns;  ///< the pair (this pose, rpe_end), if one starts here
  double rpe_translation_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN without a pair
  double rpe_rotation_deg = std::numeric_limits<double>::quiet_NaN();   ///< NaN without a pair
};

struct PoseErrorTable {
  std::string path;                ///< where it was read from or is written to (for messages)
  std::vector<PoseErrorRow> rows;  ///< strictly increasing t_ns
};

/// The per-pose errors of `result`, which evaluate() computed with `ref` as the reference.
/// Throws std::invalid_argument if `ref` is not that log (size differs, a matched row is out of
/// range).
PoseErrorTable poseErrors(const EvalResult& result, const PoseLog& ref);

/// The CSV text of the table (see the file comment); ends with '\n'.
std::string formatPoseErrorsCsv(const PoseErrorTable& table);

/// Writes formatPoseErrorsCsv(table) to `path` through fusion::OutputFile (atomically). Throws
/// std::runtime_error naming the file (nothing written) if an error is NaN or Inf, OutputError
/// on I/O failure.
void writePoseErrorsCsv(const std::string& path, const PoseErrorTable& table);
/// The same into an open output (not committed: the caller commits, so a file opened before the
/// work fails early).
void writePoseErrorsCsv(OutputFile& file, const PoseErrorTable& table);

/// Reads a table written by writePoseErrorsCsv (header checked; blank lines and `#` comment
/// lines skipped). Throws InputError "FILE:LINE: what is wrong" on a wrong header or column
/// count, a field that is not a finite number, a negative error, rpe fields only partly given,
/// rpe_end_s not after t_s, timestamps not strictly increasing; "FILE: ..." for no rows.
PoseErrorTable readPoseErrorsCsv(const std::string& path);

}  // namespace dqpose::fusion
