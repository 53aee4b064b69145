// Per-pose error table and its CSV (fusion/eval/pose_errors.h).
#include "fusion/eval/pose_errors.h"

#include <cmath>
#include <stdexcept>
#include <string_view>

#include "fusion/io/output_file.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion {
namespace {

constexpr std::string_view kHeader =
    "t_s,ape_translation_m,ape_rotation_deg,rpe_end_s,rpe_translation_m,rpe_rotation_deg";
constexpr std::size_t kColumns = 6;

[[noreturn]] void failLine(const std::string& path, int line, const std::string& what) {
  throw InputError(path + ":" + std::to_string(line) + ": " + what);
}

std::int64_t parseTime(std::string_view field, const char* column, const std::string& path,
                       int line) {
  std::int64_t t_ns = 0;
  const text::NumberStatus s = text::parseSecondsToNs(field, t_ns);
  if (s != text::NumberStatus::kOk) {
    failLine(path, line,
             std::string(column) + " " + text::quoted(field) + " is " + text::describe(s));
  }
  return t_ns;
}

double parseError(std::string_view field, const char* column, const std::string& path, int line) {
  double v = 0.0;
  const text::NumberStatus s = text::parseDouble(field, v);
  if (s != text::NumberStatus::kOk) {
    failLine(path, line,
             std::string(column) + " " + text::quoted(field) + " is " + text::describe(s));
  }
  if (v < 0.0)
    failLine(path, line, std::string(column) + " " + text::quoted(field) + " is negative");
  return v;
}

}  // namespace

PoseErrorTable poseErrors(const EvalResult& result, const PoseLog& ref) {
  if (ref.size() != result.ref_poses) {
    throw std::invalid_argument("poseErrors: the reference has " + std::to_string(ref.size()) +
                                " poses, the evaluation was made with " +
                                std::to_string(result.ref_poses));
  }
  const std::size_t m = result.matches.size();
  if (result.ape_translation_m.size() != m || result.ape_rotation_deg.size() != m ||
      result.rpe_translation_m.size() != result.rpe_pairs.size() ||
      result.rpe_rotation_deg.size() != result.rpe_pairs.size()) {
    throw std::invalid_argument("poseErrors: the evaluation's per-pose vectors differ in size");
  }
  PoseErrorTable table;
  table.path = result.est_path;
  table.rows.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t row = result.matches[k].ref;
    if (row >= ref.size())
      throw std::invalid_argument("poseErrors: a matched reference row is out of range");
    table.rows[k].t_ns = ref.t_ns[row];
    table.rows[k].ape_translation_m = result.ape_translation_m[k];
    table.rows[k].ape_rotation_deg = result.ape_rotation_deg[k];
  }
  for (std::size_t p = 0; p < result.rpe_pairs.size(); ++p) {
    const RpePair& pair = result.rpe_pairs[p];
    if (pair.first >= m || pair.second >= m || pair.second <= pair.first) {
      throw std::invalid_argument("poseErrors: an RPE pair is out of range");
    }
    PoseErrorRow& r = table.rows[pair.first];
    r.rpe_end_ns = table.rows[pair.second].t_ns;
    r.rpe_translation_m = result.rpe_translation_m[p];
    r.rpe_rotation_deg = result.rpe_rotation_deg[p];
  }
  return table;
}

std::string formatPoseErrorsCsv(const PoseErrorTable& table) {
  std::string out(kHeader);
  out += '\n';
  out.reserve(out.size() + table.rows.size() * 112);
  for (const PoseErrorRow& r : table.rows) {
    text::appendSeconds(out, r.t_ns);
    out += ',';
    text::appendShortest(out, r.ape_translation_m);
    out += ',';
    text::appendShortest(out, r.ape_rotation_deg);
    out += ',';
    if (r.rpe_end_ns) {
      text::appendSeconds(out, *r.rpe_end_ns);
      out += ',';
      text::appendShortest(out, r.rpe_translation_m);
      out += ',';
      text::appendShortest(out, r.rpe_rotation_deg);
    } else {
      out += ",,";
    }
    out += '\n';
  }
  return out;
}

void writePoseErrorsCsv(OutputFile& file, const PoseErrorTable& table) {
  for (const PoseErrorRow& r : table.rows) {
    if (!std::isfinite(r.ape_translation_m) || !std::isfinite(r.ape_rotation_deg) ||
        (r.rpe_end_ns &&
         (!std::isfinite(r.rpe_translation_m) || !std::isfinite(r.rpe_rotation_deg)))) {
      throw std::runtime_error(file.path() + ": the error at t = " + formatTimestamp(r.t_ns) +
                               " s is NaN or Inf; nothing written");
    }
  }
  file.write(formatPoseErrorsCsv(table));
}

void writePoseErrorsCsv(const std::string& path, const PoseErrorTable& table) {
  OutputFile file(path);
  writePoseErrorsCsv(file, table);
  file.commit();
}

PoseErrorTable readPoseErrorsCsv(const std::string& path) {
  const text::FileBuffer buffer = text::readFile(path);
  text::LineReader lines(buffer.view());
  PoseErrorTable table;
  table.path = path;
  std::string_view line;
  bool header = false;
  std::string_view fields[kColumns];
  while (lines.next(line)) {
    const std::string_view data = text::dataPart(line);
    if (data.empty()) continue;
    if (!header) {
      if (data != kHeader) {
        failLine(path, lines.number(),
                 "not a per-pose error table (dqpose eval --errors): the header must be '" +
                     std::string(kHeader) + "'");
      }
      header = true;
      continue;
    }
    const std::size_t n = text::splitCommas(data, fields, kColumns);
    if (n != kColumns) {
      failLine(path, lines.number(),
               "expected " + std::to_string(kColumns) + " comma-separated columns, got " +
                   std::to_string(n));
    }
    PoseErrorRow r;
    r.t_ns = parseTime(fields[0], "t_s", path, lines.number());
    r.ape_translation_m = parseError(fields[1], "ape_translation_m", path, lines.number());
    r.ape_rotation_deg = parseError(fields[2], "ape_rotation_deg", path, lines.number());
    const int given = !fields[3].empty() + !fields[4].empty() + !fields[5].empty();
    if (given == 3) {
      r.rpe_end_ns = parseTime(fields[3], "rpe_end_s", path, lines.number());
      if (*r.rpe_end_ns <= r.t_ns) failLine(path, lines.number(), "rpe_end_s is not after t_s");
      r.rpe_translation_m = parseError(fields[4], "rpe_translation_m", path, lines.number());
      r.rpe_rotation_deg = parseError(fields[5], "rpe_rotation_deg", path, lines.number());
    } else if (given != 0) {
      failLine(path, lines.number(),
               "rpe_end_s, rpe_translation_m and rpe_rotation_deg must be all given or all empty");
    }
    if (!table.rows.empty() && r.t_ns <= table.rows.back().t_ns) {
      failLine(path, lines.number(),
               "t_s " + formatTimestamp(r.t_ns) + " is not after the previous row's " +
                   formatTimestamp(table.rows.back().t_ns));
    }
    table.rows.push_back(r);
  }
  if (table.rows.empty()) {
    throw InputError(path + (header ? ": no data rows after the header"
                                    : ": no data rows (empty file, or only comments)"));
  }
  return table;
}

}  // namespace dqpose::fusion
