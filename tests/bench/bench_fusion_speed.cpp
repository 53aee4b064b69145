// Speed of `dqpose fuse` on the real MoCap2GT recording (issue 4, item 5). Plain program
// printing Markdown tables (Google Benchmark flags such as --benchmark_min_time are accepted and
// ignored); rerun with `build/bin/bench_fusion_speed` (dev.sh bench runs it too).
//
// Data: tests/data/mocap2gt/real, the 300 Hz mocap W_T_M (22.5k poses, 75 s) and the real IMU
// (33k samples), the authors' calibration (mocap2gt_calib.yaml: p_MI, q_MI, toff_MI), default
// fit options (order 4, default knot spacing, 2 threads, analytic Jacobians).
// (a) + (b) Scaling: the first 15, 30, 60 and 75 s (= the whole recording) of the mocap, with
//     the IMU samples inside that window. Each size runs in a forked child process:
//       wall  = steady clock around fitTrajectory in the child,
//       CPU   = user + sys of the child during the fit (getrusage, all threads),
//       peak  = the child's ru_maxrss (wait4), which includes the data inherited from this
//               process; "fit MB" subtracts the peak of a child that only forks and exits.
// Baseline in the same run: the whole recording with FitSolver::kCeres (ceres::Solve,
//     SPARSE_NORMAL_CHOLESKY, every round), against the default banded solver.
// (c) Numeric differentiation: the same problem (same residuals, same stacking, same solver
//     options) with FitOptions::differentiation = kNumeric, i.e. Ceres
//     DynamicNumericDiffCostFunction<functor, CENTRAL> around the templated residual functors,
//     on a slice of --numeric-seconds (default 5) s; analytic and numeric side by side in the
//     same run, with the ratio, final costs and the largest position / rotation difference
//     between the two fitted trajectories.
// Timings on a shared machine are noisy: compare the ratios of one run; CPU seconds are given
// next to wall seconds.
//
// Options: --sizes a,b,c (seconds), --numeric-seconds S (0 skips it), --quiet.
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/fit.h"
#include "fusion/io/pose_log.h"
#include "support/test_paths.h"

namespace {

const std::string kData = dqpose_test::sourceDir() + "/tests/data/mocap2gt/real/";
// mocap2gt_calib.yaml (verbatim values)
const Eigen::Vector3d kPMI(-0.007117477, 0.044528666, -0.048920956);
const Eigen::Quaterniond kQMI = dq::quatFromXyzw(0.579779597, -0.415983546, 0.445214733, -0.540922499).normalized();
constexpr std::int64_t kToffNs = 1034771506637179;  // toff_MI = 1034771.506637179 s

double cpuSeconds(const rusage& u) {
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double cpuNow() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return cpuSeconds(u);
}

/// Mocap rows with t in [t0, t0 + seconds] (mocap clock), IMU rows inside the same window.
fusion::FitInputs slice(const fusion::PoseLog& mocap, const fusion::ImuLog& imu, double t0_s, double seconds) {
  const std::int64_t b = mocap.t_ns.front() + static_cast<std::int64_t>(std::llround(t0_s * 1e9));
  const std::int64_t e = b + static_cast<std::int64_t>(std::llround(seconds * 1e9));
  fusion::PoseStream st;
  st.log.path = mocap.path;
  for (std::size_t k = 0; k < mocap.size(); ++k) {
    if (mocap.t_ns[k] < b || mocap.t_ns[k] > e) continue;
    st.log.t_ns.push_back(mocap.t_ns[k]);
    st.log.rotation.push_back(mocap.rotation[k]);
    st.log.position.push_back(mocap.position[k]);
    st.log.line.push_back(mocap.line[k]);
  }
  fusion::ImuLog im;
  im.path = imu.path;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    const std::int64_t t = imu.t_ns[k] - kToffNs;
    if (t < b || t > e) continue;
    im.t_ns.push_back(imu.t_ns[k]);
    im.gyro.push_back(imu.gyro[k]);
    im.accel.push_back(imu.accel[k]);
    im.line.push_back(imu.line[k]);
  }
  fusion::FitInputs in;
  in.streams.push_back(std::move(st));
  in.imu = std::move(im);
  return in;
}

fusion::FitOptions options(fusion::Differentiation d, fusion::FitSolver solver = fusion::FitSolver::kBanded) {
  fusion::FitOptions o;
  o.solver = solver;
  o.marker_R_imu = kQMI;
  o.marker_p_imu = kPMI;
  o.time_offset_ns = kToffNs;
  o.differentiation = d;
  return o;
}

struct Run {
  double wall = 0, cpu = 0, peak_mb = 0;
  int iterations = 0, rounds = 0, control_points = 0;
  double final_cost = 0;
  std::size_t poses = 0, imu = 0;
  bool ok = false;
  std::string error;
};

/// Fits in a forked child; the child reports wall / CPU / iterations through a pipe, the
/// parent reads the child's peak RSS from wait4. An empty input only forks and exits.
Run fitInChild(const fusion::FitInputs* in, fusion::Differentiation d,
               fusion::FitSolver solver = fusion::FitSolver::kBanded) {
  std::fflush(stdout);
  std::fflush(stderr);
  int fd[2];
  if (pipe(fd) != 0) {
    Run r;
    r.error = "pipe failed";
    return r;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    std::string msg = "skip";
    if (in != nullptr) {
      try {
        const double c0 = cpuNow();
        const auto w0 = std::chrono::steady_clock::now();
        const fusion::FitResult res = fusion::fitTrajectory(*in, options(d, solver));
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        const double cpu = cpuNow() - c0;
        char buf[256];
        std::snprintf(buf, sizeof buf, "ok %.6f %.6f %d %zu %d %.17g", wall, cpu, res.iterations, res.rounds.size(),
                      res.num_control_points, res.final_cost);
        msg = buf;
      } catch (const std::exception& e) {
        msg = std::string("error ") + e.what();
      }
    }
    const ssize_t n = write(fd[1], msg.data(), msg.size());
    (void)n;
    close(fd[1]);
    _exit(0);
  }
  close(fd[1]);
  std::string msg;
  char buf[512];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) msg.append(buf, static_cast<std::size_t>(n));
  close(fd[0]);
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  Run r;
  r.peak_mb = static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: kilobytes
  if (in != nullptr) {
    r.poses = in->streams[0].log.size();
    r.imu = in->imu ? in->imu->size() : 0;
  }
  std::istringstream is(msg);
  std::string tag;
  is >> tag;
  if (tag == "ok") {
    std::size_t rounds = 0;
    is >> r.wall >> r.cpu >> r.iterations >> rounds >> r.control_points >> r.final_cost;
    r.rounds = static_cast<int>(rounds);
    r.ok = true;
  } else if (tag == "skip") {
    r.ok = true;
  } else {
    r.error = msg.empty() ? "child died (status " + std::to_string(status) + ")" : msg;
  }
  return r;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) v.push_back(std::atof(item.c_str()));
  return v;
}

void numericComparison(const fusion::PoseLog& mocap, const fusion::ImuLog& imu, double seconds) {
  // A window inside the IMU's span (mocap clock 5.68 .. 70.78 s).
  const fusion::FitInputs in = slice(mocap, imu, 10.0, seconds);
  const auto timed = [&](fusion::Differentiation d, fusion::FitResult* out, double* wall, double* cpu) {
    const double c0 = cpuNow();
    const auto w0 = std::chrono::steady_clock::now();
    *out = fusion::fitTrajectory(in, options(d));
    *wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    *cpu = cpuNow() - c0;
  };
  fusion::FitResult ra, rn;
  double wa = 0, ca = 0, wn = 0, cn = 0;
  timed(fusion::Differentiation::kAnalytic, &ra, &wa, &ca);
  timed(fusion::Differentiation::kNumeric, &rn, &wn, &cn);
  // Largest difference between the two trajectories at the input times.
  double dp = 0, dr = 0;
  const fusion::PoseLog& log = in.streams[0].log;
  std::vector<std::int64_t> t;
  for (std::int64_t x : log.t_ns)
    if (x >= ra.span_begin_ns && x <= ra.span_end_ns && x >= rn.span_begin_ns && x <= rn.span_end_ns) t.push_back(x);
  const fusion::PoseLog a = fusion::sampleTrajectory(ra, t), n = fusion::sampleTrajectory(rn, t);
  for (std::size_t k = 0; k < t.size(); ++k) {
    dp = std::max(dp, (a.position[k] - n.position[k]).norm());
    dr = std::max(dr, dq::rotationAngle(Eigen::Quaterniond(a.rotation[k].conjugate() * n.rotation[k])));
  }
  std::printf("\n(c) analytic vs numeric (central) differentiation, %.0f s slice [10, %.0f] s: %zu poses, %zu IMU samples\n\n",
              seconds, 10.0 + seconds, log.size(), in.imu->size());
  std::printf("| Jacobians | wall [s] | CPU [s] | iterations | final cost |\n|---|---|---|---|---|\n");
  std::printf("| analytic | %.3f | %.3f | %d | %.9g |\n", wa, ca, ra.iterations, ra.final_cost);
  std::printf("| numeric (Ceres DynamicNumericDiffCostFunction, CENTRAL) | %.3f | %.3f | %d | %.9g |\n", wn, cn,
              rn.iterations, rn.final_cost);
  std::printf("\nnumeric / analytic: wall %.1fx, CPU %.1fx; per iteration: CPU %.1fx; trajectories differ by at most %.3g mm, %.3g deg\n",
              wn / wa, cn / ca, (cn / std::max(rn.iterations, 1)) / (ca / std::max(ra.iterations, 1)), dp * 1e3,
              dr * 180.0 / M_PI);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes = {15, 30, 60, 75};
  double numeric_seconds = 5.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc) sizes = parseList(argv[++i]);
    else if (a == "--numeric-seconds" && i + 1 < argc) numeric_seconds = std::atof(argv[++i]);
    else if (a.rfind("--benchmark", 0) == 0) continue;  // Google Benchmark flags: ignored
    else if (a == "--quiet") continue;
    else {
      std::fprintf(stderr, "usage: bench_fusion_speed [--sizes 15,30,60,75] [--numeric-seconds 5]\n");
      return 2;
    }
  }
  const fusion::PoseLog mocap = fusion::readPoseLog(kData + "mocap_data.txt");
  const fusion::ImuLog imu = fusion::readImuLog(kData + "imu_data.txt");
  const double total_s = static_cast<double>(mocap.t_ns.back() - mocap.t_ns.front()) * 1e-9;
  std::printf("data: %zu mocap poses over %.2f s, %zu IMU samples; %ld online CPUs\n", mocap.size(), total_s, imu.size(),
              sysconf(_SC_NPROCESSORS_ONLN));

  const Run base = fitInChild(nullptr, fusion::Differentiation::kAnalytic);
  std::printf("\n(a, b) fused with the real IMU, default options (a forked child per size; baseline child peak %.1f MB)\n\n",
              base.peak_mb);
  std::printf("| data [s] | poses | IMU samples | control points | rounds | iterations | wall [s] | CPU [s] | x real time | "
              "peak [MB] | fit [MB] | wall / s of data [ms] |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  Run whole;
  for (double s : sizes) {
    // The last size (>= the recording's whole seconds, e.g. 75 for 75.2 s) takes all of it.
    const bool all = s >= std::floor(total_s);
    const double len = all ? total_s + 1.0 : s;
    const fusion::FitInputs in = slice(mocap, imu, 0.0, len);
    const Run r = fitInChild(&in, fusion::Differentiation::kAnalytic);
    if (!r.ok) {
      std::printf("| %.0f | %zu | %zu | failed: %s |\n", s, r.poses, r.imu, r.error.c_str());
      continue;
    }
    const double data_s = all ? total_s : s;
    std::printf("| %.0f | %zu | %zu | %d | %d | %d | %.3f | %.3f | %.1f | %.1f | %.1f | %.2f |\n", s, r.poses, r.imu,
                r.control_points, r.rounds, r.iterations, r.wall, r.cpu, data_s / r.wall, r.peak_mb,
                r.peak_mb - base.peak_mb, 1e3 * r.wall / data_s);
    if (all) whole = r;
  }
  if (whole.ok && whole.wall > 0) {
    std::printf("\nwhole recording: %.3f s wall, %.3f s CPU, %.1fx faster than real time (target <= 2 s wall: %s)\n",
                whole.wall, whole.cpu, total_s / whole.wall, whole.wall <= 2.0 ? "MET" : "NOT MET");
    // Baseline in the same run: the same problem and rounds with ceres::Solve per round.
    const fusion::FitInputs in = slice(mocap, imu, 0.0, total_s + 1.0);
    const Run c = fitInChild(&in, fusion::Differentiation::kAnalytic, fusion::FitSolver::kCeres);
    if (c.ok) {
      std::printf("\n| whole recording, solver | rounds | iterations | wall [s] | CPU [s] | peak [MB] | final cost |\n"
                  "|---|---|---|---|---|---|---|\n");
      std::printf("| banded (default) | %d | %d | %.3f | %.3f | %.1f | %.9g |\n", whole.rounds, whole.iterations, whole.wall,
                  whole.cpu, whole.peak_mb, whole.final_cost);
      std::printf("| ceres::Solve, SPARSE_NORMAL_CHOLESKY | %d | %d | %.3f | %.3f | %.1f | %.9g |\n", c.rounds, c.iterations,
                  c.wall, c.cpu, c.peak_mb, c.final_cost);
      std::printf("\nceres::Solve / banded: wall %.2fx, CPU %.2fx\n", c.wall / whole.wall, c.cpu / whole.cpu);
    } else {
      std::printf("\nceres::Solve baseline failed: %s\n", c.error.c_str());
    }
  }
  if (numeric_seconds > 0) numericComparison(mocap, imu, numeric_seconds);
  return 0;
}
