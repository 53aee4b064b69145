// TUM writer: exact timestamps, round-trip doubles, written through OutputFile (atomic
// replace, or straight through to a FIFO, a device or standard output).
#include <cmath>
#include <stdexcept>
#include <string>

#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion {
namespace {

constexpr const char* kTumHeader = "# timestamp tx ty tz qx qy qz qw\n";
constexpr std::size_t kFlushBytes = std::size_t{1} << 20;

void checkWritable(const PoseLog& log) {
  if (log.rotation.size() != log.t_ns.size() || log.position.size() != log.t_ns.size()) {
    throw std::invalid_argument(
        "writeTum: " + log.path + ": t_ns, rotation and position have different sizes (" +
        std::to_string(log.t_ns.size()) + ", " + std::to_string(log.rotation.size()) + ", " +
        std::to_string(log.position.size()) + ")");
  }
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (!log.rotation[i].coeffs().allFinite() || !log.position[i].allFinite()) {
      throw std::runtime_error("pose " + std::to_string(i) +
                               " (t = " + formatTimestamp(log.t_ns[i]) +
                               " s) has a NaN or Inf value; nothing written");
    }
  }
}

void appendRow(std::string& out, std::int64_t t_ns, const Eigen::Quaterniond& q,
               const Eigen::Vector3d& p) {
  text::appendSeconds(out, t_ns);
  for (int k = 0; k < 3; ++k) {
    out.push_back(' ');
    text::appendShortest(out, p[k]);
  }
  const double xyzw[4] = {q.x(), q.y(), q.z(), q.w()};
  for (double v : xyzw) {
    out.push_back(' ');
    text::appendShortest(out, v);
  }
  out.push_back('\n');
}

}  // namespace

std::string formatTimestamp(std::int64_t t_ns) {
  std::string s;
  text::appendSeconds(s, t_ns);
  return s;
}

std::string formatTum(const PoseLog& log) {
  checkWritable(log);
  std::string out = kTumHeader;
  out.reserve(out.size() + log.size() * 128);
  for (std::size_t i = 0; i < log.size(); ++i)
    appendRow(out, log.t_ns[i], log.rotation[i], log.position[i]);
  return out;
}

void writeTum(OutputFile& file, const PoseLog& log) {
  checkWritable(log);  // before a byte is written
  std::string chunk = kTumHeader;
  chunk.reserve(kFlushBytes + 256);
  for (std::size_t i = 0; i < log.size(); ++i) {
    appendRow(chunk, log.t_ns[i], log.rotation[i], log.position[i]);
    if (chunk.size() >= kFlushBytes) {
      file.write(chunk);
      chunk.clear();
    }
  }
  file.write(chunk);
}

void writeTum(const std::string& path, const PoseLog& log) {
  checkWritable(log);  // before any file is made
  OutputFile file(path);
  writeTum(file, log);
  file.commit();
}

}  // namespace dqpose::fusion
