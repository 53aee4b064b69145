// Log I/O throughput (MB/s of file text) on generated 1M-row logs, with baselines in the
// same run: reading the bytes only (the ceiling), and the naive iostream reader
// (`std::ifstream >> double` per number, the common research-code approach).
//
//   build/bin/bench_io [--benchmark_filter=Read]
//
// Files (written once per run into a temporary folder, removed at exit):
//   TUM    1,000,000 rows `1403636580.838555648 x y z qx qy qz qw`, 9-decimal epoch seconds,
//          6-decimal values (~90 bytes/row, like real mocap exports);
//   EuRoC  1,000,000 rows of the 17-column ground-truth CSV (ns, p, q (w first), v, bw, ba);
//   IMU    1,000,000 rows `t_ns,wx,wy,wz,ax,ay,az` with 9 significant digits.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

using namespace dqpose;

namespace {

constexpr int kRows = 1000000;
constexpr std::int64_t kStart = 1403636580838555648;

/// The folder for the generated files (created on first use, removed in main).
const std::filesystem::path& benchDir() {
  static const std::filesystem::path dir = [] {
    std::string templ =
        (std::filesystem::temp_directory_path() / "dqpose-bench-io-XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr) std::abort();
    return std::filesystem::path(templ);
  }();
  return dir;
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

/// Smooth motion: the same values for every format.
struct Sample {
  double p[3], q[4], v[3], w[3], a[3];
};
Sample sampleAt(int k) {
  const double t = k * 0.005;
  Sample s{};
  s.p[0] = 4.688319 + std::cos(t);
  s.p[1] = -1.786938 + std::sin(2 * t);
  s.p[2] = 0.783338 + 0.1 * t;
  const double half = 0.5 * (0.3 + 0.5 * std::sin(0.7 * t));
  const double ax[3] = {0.267, -0.534, 0.802};
  s.q[3] = std::cos(half);
  for (int i = 0; i < 3; ++i) s.q[i] = std::sin(half) * ax[i];
  for (int i = 0; i < 3; ++i) {
    s.v[i] = std::cos(t + i);
    s.w[i] = 0.1 * std::sin(3 * t + i);
    s.a[i] = (i == 2 ? 9.81 : 0.0) + 0.5 * std::cos(2 * t + i);
  }
  return s;
}

std::int64_t stamp(int k) { return kStart + static_cast<std::int64_t>(k) * 5000000 + (k % 7) * 64; }

const std::string& tumFile() {
  static const std::string path = [] {
    std::string text = "# timestamp tx ty tz qx qy qz qw\n";
    text.reserve(static_cast<std::size_t>(kRows) * 96);
    char buf[256];
    for (int k = 0; k < kRows; ++k) {
      const Sample s = sampleAt(k);
      fusion::text::appendSeconds(text, stamp(k));
      std::snprintf(buf, sizeof(buf), " %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", s.p[0], s.p[1],
                    s.p[2], s.q[0], s.q[1], s.q[2], s.q[3]);
      text += buf;
    }
    const std::string p = (benchDir() / "poses.tum").string();
    writeText(p, text);
    return p;
  }();
  return path;
}

const std::string& eurocFile() {
  static const std::string path = [] {
    std::string text =
        "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
        "q_RS_z [], v_RS_R_x "
        "[m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad "
        "s^-1], b_w_RS_S_z "
        "[rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    text.reserve(static_cast<std::size_t>(kRows) * 190);
    char buf[512];
    for (int k = 0; k < kRows; ++k) {
      const Sample s = sampleAt(k);
      std::snprintf(
          buf, sizeof(buf),
          "%lld,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n",
          static_cast<long long>(stamp(k)), s.p[0], s.p[1], s.p[2], s.q[3], s.q[0], s.q[1], s.q[2],
          s.v[0], s.v[1], s.v[2], -0.003172, 0.021267, 0.078502, -0.025266, 0.136696, 0.075593);
      text += buf;
    }
    const std::string p = (benchDir() / "groundtruth.csv").string();
    writeText(p, text);
    return p;
  }();
  return path;
}

const std::string& imuFile() {
  static const std::string path = [] {
    std::string text =
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m "
        "s^-2],"
        "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    text.reserve(static_cast<std::size_t>(kRows) * 100);
    char buf[256];
    for (int k = 0; k < kRows; ++k) {
      const Sample s = sampleAt(k);
      std::snprintf(buf, sizeof(buf), "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                    static_cast<long long>(stamp(k)), s.w[0], s.w[1], s.w[2], s.a[0], s.a[1],
                    s.a[2]);
      text += buf;
    }
    const std::string p = (benchDir() / "imu.csv").string();
    writeText(p, text);
    return p;
  }();
  return path;
}

std::int64_t fileSize(const std::string& path) {
  return static_cast<std::int64_t>(std::filesystem::file_size(path));
}

template <typename Read>
void runRead(benchmark::State& state, const std::string& path, Read read) {
  std::size_t rows = 0;
  for (auto _ : state) {
    rows = read(path);
    benchmark::DoNotOptimize(rows);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * fileSize(path));
  if (rows == 0) return;  // the bytes-only baseline has no rows
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["ns_per_row"] =
      benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsIterationInvariantRate |
                                                        benchmark::Counter::kInvert);
}

// ---- baselines
void BM_ReadBytesOnly_Tum(benchmark::State& state) {
  runRead(state, tumFile(), [](const std::string& p) {
    benchmark::DoNotOptimize(fusion::text::readFile(p).view().data());
    return std::size_t{0};
  });
}
void BM_ReadBytesOnly_Euroc(benchmark::State& state) {
  runRead(state, eurocFile(), [](const std::string& p) {
    benchmark::DoNotOptimize(fusion::text::readFile(p).view().data());
    return std::size_t{0};
  });
}

/// The naive reader: getline + istringstream >> double for every number (no validation).
void BM_IostreamBaseline_Tum(benchmark::State& state) {
  runRead(state, tumFile(), [](const std::string& p) {
    std::ifstream f(p);
    std::string line;
    std::size_t rows = 0;
    double v[8];
    while (std::getline(f, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream s(line);
      for (double& x : v) s >> x;
      rows += s ? 1 : 0;
    }
    return rows;
  });
}

// ---- ours
void BM_ReadPoseLog_Tum(benchmark::State& state) {
  runRead(state, tumFile(), [](const std::string& p) { return fusion::readPoseLog(p).size(); });
}
void BM_ReadPoseLog_Euroc(benchmark::State& state) {
  runRead(state, eurocFile(), [](const std::string& p) { return fusion::readPoseLog(p).size(); });
}
void BM_ReadImuLog(benchmark::State& state) {
  runRead(state, imuFile(), [](const std::string& p) { return fusion::readImuLog(p).size(); });
}
void BM_ReadTimestamps_Tum(benchmark::State& state) {
  runRead(state, tumFile(), [](const std::string& p) { return fusion::readTimestamps(p).size(); });
}

void BM_WriteTum(benchmark::State& state) {
  const fusion::PoseLog log = fusion::readPoseLog(tumFile());
  const std::string out = (benchDir() / "written.tum").string();
  for (auto _ : state) fusion::writeTum(out, log);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * fileSize(out));
  state.counters["rows"] = static_cast<double>(log.size());
}

BENCHMARK(BM_ReadBytesOnly_Tum)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IostreamBaseline_Tum)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPoseLog_Tum)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadTimestamps_Tum)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadBytesOnly_Euroc)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPoseLog_Euroc)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadImuLog)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteTum)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  std::filesystem::remove_all(benchDir(), ec);
  return 0;
}
