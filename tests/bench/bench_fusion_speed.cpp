// Speed and memory of `dqpose fuse` (fusion::fitTrajectory) against the duration of the data
// (issue 9, item 4). Plain program printing Markdown tables (Google Benchmark flags such as
// --benchmark_min_time are accepted and ignored); rerun with `build/bin/bench_fusion_speed`
// (dev.sh bench runs it too).
//
// (a) Scaling on synthetic recordings with known truth (tests/fusion/fit_synthetic.h,
//     makeRecording: smooth handheld-like 6-DoF motion, 100 Hz poses with 1 mm / 0.3 deg noise,
//     200 Hz IMU with white noise, 7 cm / 40 deg extrinsic given), default fit options, of 1, 5,
//     10, 30 and 60 minutes (--minutes). Each size runs in a forked child that generates its
//     data and then fits it, so the child's peak RSS is what a user's process holds:
//       wall  = steady clock around fitTrajectory in the child,
//       CPU   = user + sys of the child during the fit (getrusage, all threads),
//       data  = the child's peak RSS before the fit (the logs and the truth),
//       peak  = the child's peak RSS (wait4), fit = peak - data.
//     Then the least-squares slope of wall, CPU and fit MB against the seconds of data, and each
//     row's value per second of data (flat = linear cost). The child runs under an address-space
//     limit (--max-gb, default 6) and a time limit (--timeout, default 600 s) so an old
//     superlinear build fails cleanly instead of taking the machine. Accuracy against the truth
//     (RMS at 10 Hz over the span) is printed so a fast fit is also a right one.
// (b) EuRoC-like: 182 s of 30 Hz poses + 200 Hz IMU running 0.5 s longer (target <= 2.5 s wall).
// (c) The real MoCap2GT recording (tests/data/mocap2gt/real, 300 Hz mocap W_T_M, 75 s, the real
//     IMU, the authors' calibration): the default banded solver against FitSolver::kCeres
//     (ceres::Solve, SPARSE_NORMAL_CHOLESKY, every round) in the same run.
// (d) Numeric differentiation: the same problem with FitOptions::differentiation = kNumeric
//     (Ceres DynamicNumericDiffCostFunction<functor, CENTRAL> around the templated residual
//     functors) on a slice of --numeric-seconds (default 5) s of the real recording, against
//     analytic, with the largest difference between the two fitted trajectories.
// Timings on a shared machine are noisy: compare the ratios of one run; CPU seconds are given
// next to wall seconds.
//
// Options: --minutes a,b,c (0 skips (a)), --euroc 0|1, --real 0|1, --numeric-seconds S (0 skips
// (d)), --max-gb G, --timeout S, --no-fork (everything in this process, for profilers), --quiet.
#include <poll.h>
#include <signal.h>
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
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "fusion/io/pose_log.h"
#include "fusion/mocap2gt_calibration.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

const std::string kData = test::mocap2gt::dataDir();
using test::mocap2gt::kPMI;
using test::mocap2gt::kQMI;
using test::mocap2gt::kToffNs;

double cpuSeconds(const rusage& u) {
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double cpuNow() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return cpuSeconds(u);
}
double peakMbNow() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

struct Run {
  double wall = 0, cpu = 0, data_mb = 0, peak_mb = 0;
  int iterations = 0, rounds = 0, control_points = 0;
  double final_cost = 0, rms_pos_mm = -1, rms_rot_deg = -1;
  std::size_t poses = 0, imu = 0;
  bool ok = false;
  std::string error;
};

struct Limits {
  double max_gb = 6.0;
  double timeout_s = 600.0;
  bool fork =
      true;  // false (--no-fork): in this process, for profilers (heaptrack, perf, callgrind)
};

/// What a child does: builds its inputs and options, and optionally scores the fit.
struct Job {
  std::function<void(fusion::FitInputs*, fusion::FitOptions*)> make;
  std::function<void(const fusion::FitResult&, Run*)> score;  // may be empty
};

/// Runs the job here and returns its report line ("ok ..." or "error ...").
std::string runJob(const Job& job) {
  std::string msg;
  try {
    fusion::FitInputs in;
    fusion::FitOptions o;
    job.make(&in, &o);
    const double data_mb = peakMbNow();
    const double c0 = cpuNow();
    const auto w0 = std::chrono::steady_clock::now();
    const fusion::FitResult res = fusion::fitTrajectory(in, o);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double cpu = cpuNow() - c0;
    Run s;
    if (job.score) job.score(res, &s);
    char buf[512];
    std::snprintf(buf, sizeof buf, "ok %.6f %.6f %.3f %d %zu %d %.17g %zu %zu %.6g %.6g", wall, cpu,
                  data_mb, res.iterations, res.rounds.size(), res.num_control_points,
                  res.final_cost, in.streams[0].log.size(),
                  in.imu ? in.imu->size() : std::size_t{0}, s.rms_pos_mm, s.rms_rot_deg);
    msg = buf;
  } catch (const std::exception& e) {
    msg = std::string("error ") + e.what();
  }
  return msg;
}

/// Fills r from a report line of runJob.
void parseReport(const std::string& msg, bool timed_out, double timeout_s, int status, Run* r) {
  std::istringstream is(msg);
  std::string tag;
  is >> tag;
  if (tag == "ok") {
    std::size_t rounds = 0;
    is >> r->wall >> r->cpu >> r->data_mb >> r->iterations >> rounds >> r->control_points >>
        r->final_cost >> r->poses >> r->imu >> r->rms_pos_mm >> r->rms_rot_deg;
    r->rounds = static_cast<int>(rounds);
    r->ok = true;
  } else if (timed_out) {
    r->error = "killed after the " + std::to_string(static_cast<int>(timeout_s)) + " s time limit";
  } else {
    r->error = msg.empty() ? "child died (status " + std::to_string(status) + ")" : msg;
    for (char& c : r->error)
      if (c == '\n' || c == '|') c = ' ';
  }
}

/// Runs job in a forked child (address-space and time limits); the child reports through a
/// pipe, the parent reads the child's peak RSS from wait4.
Run runInChild(const Job& job, const Limits& limits) {
  Run r;
  if (!limits.fork) {
    parseReport(runJob(job), false, 0.0, 0, &r);
    r.peak_mb = peakMbNow();
    return r;
  }
  std::fflush(stdout);
  std::fflush(stderr);
  int fd[2];
  if (pipe(fd) != 0) {
    r.error = "pipe failed";
    return r;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    const rlim_t bytes = static_cast<rlim_t>(limits.max_gb * 1024.0 * 1024.0 * 1024.0);
    const rlimit lim{bytes, bytes};
    setrlimit(RLIMIT_AS, &lim);
    const std::string msg = runJob(job);
    const ssize_t n = write(fd[1], msg.data(), msg.size());
    (void)n;
    close(fd[1]);
    _exit(0);
  }
  close(fd[1]);
  std::string msg;
  char buf[512];
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(limits.timeout_s);
  bool timed_out = false;
  for (;;) {
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      kill(pid, SIGKILL);
      break;
    }
    pollfd p{fd[0], POLLIN, 0};
    const int ready = poll(&p, 1, static_cast<int>(std::min(left, 1e6) * 1e3) + 1);
    if (ready <= 0) continue;
    const ssize_t n = read(fd[0], buf, sizeof buf);
    if (n <= 0) break;
    msg.append(buf, static_cast<std::size_t>(n));
  }
  close(fd[0]);
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  r.peak_mb = static_cast<double>(u.ru_maxrss) / 1024.0;
  parseReport(msg, timed_out, limits.timeout_s, status, &r);
  return r;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) v.push_back(std::atof(item.c_str()));
  return v;
}

// ------------------------------------------------------------------ synthetic recordings
/// --calibrate 1: the synthetic fits also refine time offset, drift, extrinsic rotation and lever
/// arm (border parameters, fusion/fit/model/imu_calibration.h), started at the truth.
bool g_calibrate = false;

Job syntheticJob(const test::fit::RecordingSpec& spec) {
  auto rec = std::make_shared<test::fit::Recording>();
  Job job;
  job.make = [spec, rec](fusion::FitInputs* in, fusion::FitOptions* o) {
    *rec = test::fit::makeRecording(spec);
    fusion::PoseStream ps;
    ps.log = std::move(rec->poses);
    in->streams.push_back(std::move(ps));
    in->imu = std::move(rec->imu);
    o->marker_R_imu = rec->truth.marker_R_imu;
    o->marker_p_imu = rec->truth.marker_p_imu;
    o->estimate_time_offset = o->estimate_time_drift = o->estimate_extrinsic_rotation =
        o->estimate_lever_arm = g_calibrate;
  };
  job.score = [spec, rec](const fusion::FitResult& res, Run* s) {
    const double end = std::min(spec.duration_s, res.trajectory->tMax());
    const int count = std::max(2, static_cast<int>(end * 10.0));
    const test::fit::TrajectoryError e = test::fit::compare(
        rec->truth, [&](double t) { return res.trajectory->evaluate(t, 0); },
        test::fit::linspace(0.0, end, count));
    s->rms_pos_mm = e.rms_pos * 1e3;
    s->rms_rot_deg = e.rms_rot * 180.0 / M_PI;
  };
  return job;
}

/// Least-squares slope and intercept of y against x.
std::pair<double, double> fitLine(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double d = n * sxx - sx * sx;
  if (!(std::fabs(d) > 0)) return {0.0, 0.0};
  const double slope = (n * sxy - sx * sy) / d;
  return {slope, (sy - slope * sx) / n};
}

void scaling(const std::vector<double>& minutes, const Limits& limits) {
  std::printf(
      "\n(a) synthetic recordings: 100 Hz poses (1 mm / 0.3 deg), 200 Hz IMU (2e-3 rad/s, 2e-2 "
      "m/s^2 white), "
      "default options; a forked child per size (limits %.1f GB address space, %.0f s)\n\n",
      limits.max_gb, limits.timeout_s);
  std::printf(
      "| data [min] | poses | IMU samples | control points | rounds | iterations | wall [s] | CPU "
      "[s] | data [MB] | "
      "peak [MB] | fit [MB] | wall / s of data [ms] | fit MB / s of data | pos RMS [mm] | rot RMS "
      "[deg] |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> xs, walls, cpus, mbs, peaks;
  for (double m : minutes) {
    test::fit::RecordingSpec spec;
    spec.duration_s = 60.0 * m;
    const Run r = runInChild(syntheticJob(spec), limits);
    if (!r.ok) {
      std::printf("| %g | | | | | | failed: %s | | | %.0f | | | | | |\n", m, r.error.c_str(),
                  r.peak_mb);
      continue;
    }
    const double s = spec.duration_s, fit_mb = r.peak_mb - r.data_mb;
    std::printf(
        "| %g | %zu | %zu | %d | %d | %d | %.3f | %.3f | %.1f | %.1f | %.1f | %.2f | %.3f | %.3f | "
        "%.4f |\n",
        m, r.poses, r.imu, r.control_points, r.rounds, r.iterations, r.wall, r.cpu, r.data_mb,
        r.peak_mb, fit_mb, 1e3 * r.wall / s, fit_mb / s, r.rms_pos_mm, r.rms_rot_deg);
    xs.push_back(s);
    walls.push_back(r.wall);
    cpus.push_back(r.cpu);
    mbs.push_back(fit_mb);
    peaks.push_back(r.peak_mb);
  }
  if (xs.size() >= 2) {
    const auto [ws, wi] = fitLine(xs, walls);
    const auto [cs, ci] = fitLine(xs, cpus);
    const auto [ms, mi] = fitLine(xs, mbs);
    std::printf(
        "\nleast-squares lines over the sizes above: wall %.2f ms per s of data (+ %.2f s), CPU "
        "%.2f ms/s "
        "(+ %.2f s), fit memory %.3f MB/s (+ %.1f MB)\n",
        1e3 * ws, wi, 1e3 * cs, ci, ms, mi);
    std::printf(
        "largest / smallest per-second value: wall %.2f, fit MB %.2f (1.00 = exactly linear)\n",
        [&] {
          double lo = 1e300, hi = 0;
          for (std::size_t i = 0; i < xs.size(); ++i)
            lo = std::min(lo, walls[i] / xs[i]), hi = std::max(hi, walls[i] / xs[i]);
          return hi / lo;
        }(),
        [&] {
          double lo = 1e300, hi = 0;
          for (std::size_t i = 0; i < xs.size(); ++i)
            lo = std::min(lo, mbs[i] / xs[i]), hi = std::max(hi, mbs[i] / xs[i]);
          return hi / lo;
        }());
    const std::size_t last = xs.size() - 1;
    if (xs[last] >= 3600.0)
      std::printf(
          "60 min: %.1f s wall (target <= 60 s: %s), peak %.0f MB (target <= 2048 MB: %s)\n",
          walls[last], walls[last] <= 60.0 ? "MET" : "NOT MET", peaks[last],
          peaks[last] <= 2048.0 ? "MET" : "NOT MET");
  }
}

void euroc(const Limits& limits) {
  test::fit::RecordingSpec spec;
  spec.duration_s = 182.0;
  spec.pose_hz = 30.0;
  spec.imu_end_s = 182.5;
  const Run r = runInChild(syntheticJob(spec), limits);
  std::printf("\n(b) EuRoC-like: 182 s of 30 Hz poses + 200 Hz IMU (0.5 s longer)\n\n");
  if (!r.ok) {
    std::printf("failed: %s\n", r.error.c_str());
    return;
  }
  std::printf(
      "| poses | IMU samples | control points | iterations | wall [s] | CPU [s] | peak [MB] | pos "
      "RMS [mm] | rot RMS [deg] |\n"
      "|---|---|---|---|---|---|---|---|---|\n| %zu | %zu | %d | %d | %.3f | %.3f | %.1f | %.3f | "
      "%.4f |\n",
      r.poses, r.imu, r.control_points, r.iterations, r.wall, r.cpu, r.peak_mb, r.rms_pos_mm,
      r.rms_rot_deg);
  std::printf("\ntarget <= 2.5 s wall: %s\n", r.wall <= 2.5 ? "MET" : "NOT MET");
}

// ------------------------------------------------------------------ the real recording
/// Mocap rows with t in [t0, t0 + seconds] (mocap clock), IMU rows inside the same window.
fusion::FitInputs slice(const fusion::PoseLog& mocap, const fusion::ImuLog& imu, double t0_s,
                        double seconds) {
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

fusion::FitOptions realOptions(fusion::Differentiation d,
                               fusion::FitSolver solver = fusion::FitSolver::kBanded) {
  fusion::FitOptions o;
  o.solver = solver;
  o.marker_R_imu = kQMI;
  o.marker_p_imu = kPMI;
  o.time_offset_ns = kToffNs;
  o.differentiation = d;
  return o;
}

void realRecording(const Limits& limits) {
  auto job = [](fusion::FitSolver solver) {
    Job j;
    j.make = [solver](fusion::FitInputs* in, fusion::FitOptions* o) {
      const fusion::PoseLog mocap = fusion::readPoseLog(kData + "mocap_data.txt");
      const fusion::ImuLog imu = fusion::readImuLog(kData + "imu_data.txt");
      *in = slice(mocap, imu, 0.0, 1e6);
      *o = realOptions(fusion::Differentiation::kAnalytic, solver);
    };
    return j;
  };
  const Run b = runInChild(job(fusion::FitSolver::kBanded), limits);
  const Run c = runInChild(job(fusion::FitSolver::kCeres), limits);
  std::printf(
      "\n(c) the real MoCap2GT recording (75 s, 300 Hz mocap, real IMU, authors' calibration)\n\n"
      "| solver | poses | IMU samples | rounds | iterations | wall [s] | CPU [s] | peak [MB] | "
      "final cost |\n"
      "|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [name, r] :
       {std::pair<const char*, const Run&>{"banded (default)", b},
        std::pair<const char*, const Run&>{"ceres::Solve, SPARSE_NORMAL_CHOLESKY", c}}) {
    if (!r.ok) {
      std::printf("| %s | failed: %s |\n", name, r.error.c_str());
      continue;
    }
    std::printf("| %s | %zu | %zu | %d | %d | %.3f | %.3f | %.1f | %.9g |\n", name, r.poses, r.imu,
                r.rounds, r.iterations, r.wall, r.cpu, r.peak_mb, r.final_cost);
  }
  if (b.ok && c.ok)
    std::printf("\nceres::Solve / banded: wall %.2fx, CPU %.2fx\n", c.wall / b.wall, c.cpu / b.cpu);
}

void numericComparison(double seconds) {
  const fusion::PoseLog mocap = fusion::readPoseLog(kData + "mocap_data.txt");
  const fusion::ImuLog imu = fusion::readImuLog(kData + "imu_data.txt");
  // A window inside the IMU's span (mocap clock 5.68 .. 70.78 s).
  const fusion::FitInputs in = slice(mocap, imu, 10.0, seconds);
  const auto timed = [&](fusion::Differentiation d, fusion::FitResult* out, double* wall,
                         double* cpu) {
    const double c0 = cpuNow();
    const auto w0 = std::chrono::steady_clock::now();
    *out = fusion::fitTrajectory(in, realOptions(d));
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
    if (x >= ra.span_begin_ns && x <= ra.span_end_ns && x >= rn.span_begin_ns &&
        x <= rn.span_end_ns)
      t.push_back(x);
  const fusion::PoseLog a = fusion::sampleTrajectory(ra, t), n = fusion::sampleTrajectory(rn, t);
  for (std::size_t k = 0; k < t.size(); ++k) {
    dp = std::max(dp, (a.position[k] - n.position[k]).norm());
    dr = std::max(dr,
                  dq::rotationAngle(Eigen::Quaterniond(a.rotation[k].conjugate() * n.rotation[k])));
  }
  std::printf(
      "\n(d) analytic vs numeric (central) differentiation, %.0f s slice [10, %.0f] s: %zu poses, "
      "%zu IMU samples\n\n",
      seconds, 10.0 + seconds, log.size(), in.imu->size());
  std::printf(
      "| Jacobians | wall [s] | CPU [s] | iterations | final cost |\n|---|---|---|---|---|\n");
  std::printf("| analytic | %.3f | %.3f | %d | %.9g |\n", wa, ca, ra.iterations, ra.final_cost);
  std::printf(
      "| numeric (Ceres DynamicNumericDiffCostFunction, CENTRAL) | %.3f | %.3f | %d | %.9g |\n", wn,
      cn, rn.iterations, rn.final_cost);
  std::printf(
      "\nnumeric / analytic: wall %.1fx, CPU %.1fx; per iteration: CPU %.1fx; trajectories differ "
      "by at most %.3g mm, %.3g deg\n",
      wn / wa, cn / ca, (cn / std::max(rn.iterations, 1)) / (ca / std::max(ra.iterations, 1)),
      dp * 1e3, dr * 180.0 / M_PI);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> minutes = {1, 5, 10, 30, 60};
  double numeric_seconds = 5.0;
  bool do_euroc = true, do_real = true;
  Limits limits;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--minutes" && i + 1 < argc)
      minutes = parseList(argv[++i]);
    else if (a == "--numeric-seconds" && i + 1 < argc)
      numeric_seconds = std::atof(argv[++i]);
    else if (a == "--euroc" && i + 1 < argc)
      do_euroc = std::atoi(argv[++i]) != 0;
    else if (a == "--real" && i + 1 < argc)
      do_real = std::atoi(argv[++i]) != 0;
    else if (a == "--max-gb" && i + 1 < argc)
      limits.max_gb = std::atof(argv[++i]);
    else if (a == "--timeout" && i + 1 < argc)
      limits.timeout_s = std::atof(argv[++i]);
    else if (a == "--no-fork")
      limits.fork = false;
    else if (a == "--calibrate" && i + 1 < argc)
      g_calibrate = std::atoi(argv[++i]) != 0;
    else if (a.rfind("--benchmark", 0) == 0)
      continue;  // Google Benchmark flags: ignored
    else if (a == "--quiet")
      continue;
    else {
      std::fprintf(stderr,
                   "usage: bench_fusion_speed [--minutes 1,5,10,30,60] [--euroc 0|1] [--real 0|1] "
                   "[--numeric-seconds 5] "
                   "[--max-gb 6] [--timeout 600] [--no-fork] [--calibrate 0|1]\n");
      return 2;
    }
  }
  std::printf("%ld online CPUs\n", sysconf(_SC_NPROCESSORS_ONLN));
  minutes.erase(std::remove_if(minutes.begin(), minutes.end(), [](double m) { return !(m > 0); }),
                minutes.end());
  if (!minutes.empty()) scaling(minutes, limits);
  if (do_euroc) euroc(limits);
  if (do_real) realRecording(limits);
  if (numeric_seconds > 0) numericComparison(numeric_seconds);
  return 0;
}
