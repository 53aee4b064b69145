// Speed and memory of the calibration initializer (fusion/calib/initializer.h). Plain program
// printing Markdown tables (Google Benchmark flags such as --benchmark_min_time are accepted and
// ignored); `tools/dev.sh bench calib` runs it.
//
// (a) The real MoCap2GT recording (tests/data/mocap2gt/real: 22.5k poses at 300 Hz, 33k IMU
//     samples, 75 s): the whole initializer from nothing, and its steps one by one, against a
//     baseline in the same run: `fuse` of the same recording with the authors' calibration
//     (fitTrajectory, default options), the fit the initializer is meant to start.
// (b) Scaling: synthetic recordings (fit_synthetic.h motion, 100 Hz poses, 200 Hz IMU, an IMU clock
//     1e6 s away) of 36 s, 6 min and 1 h, made in this process, the initializer in a forked child:
//     wall (steady clock), CPU (wait4 of the child), peak memory above the inherited data (the
//     child's VmHWM after a reset, minus its VmRSS at the start).
// Timings on a shared machine are noisy: compare the ratios of one run; write `uptime` next to
// them.
//
// Options: --sizes a,b,c (seconds of synthetic data), --repeat N (runs of (a), best taken).
#include <malloc.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "fusion/calib/fuse_calibration.h"
#include "fusion/calib/initializer.h"
#include "fusion/calib/lever_arm_gravity.h"
#include "fusion/calib/rate_samples.h"
#include "fusion/calib/rotation_alignment.h"
#include "fusion/calib/sensor_units.h"
#include "fusion/calib/time_offset_search.h"
#include "fusion/calib_testing.h"
#include "fusion/fit/fit.h"
#include "fusion/io/calibration_file.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using fusion::calib::InitializerOptions;

double cpuSeconds(const rusage& u) {
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double cpuNow() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return cpuSeconds(u);
}

struct Timing {
  double wall = 1e300, cpu = 1e300;
};

/// Best of `repeat` runs of f (wall and CPU of the same run).
Timing best(int repeat, const std::function<void()>& f) {
  Timing t;
  for (int i = 0; i < repeat; ++i) {
    const double c0 = cpuNow();
    const auto w0 = std::chrono::steady_clock::now();
    f();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double cpu = cpuNow() - c0;
    if (wall < t.wall) t = {wall, cpu};
  }
  return t;
}

struct ChildResult {
  double wall = 0, cpu = 0, peak_mb = 0;
  bool ok = false;
};

/// A line "Key:   N kB" of /proc/self/status, in MB (0 if absent).
double statusMb(const char* key) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return 0.0;
  char line[256];
  double kb = 0.0;
  const std::size_t n = std::strlen(key);
  while (std::fgets(line, sizeof line, f) != nullptr)
    if (std::strncmp(line, key, n) == 0) kb = std::atof(line + n);
  std::fclose(f);
  return kb / 1024.0;
}

/// Runs f in a forked child: its wall time and its own peak memory come back through a pipe, the
/// CPU from wait4. Peak: the child returns the inherited heap's free pages (malloc_trim), resets
/// its high-water mark (/proc/self/clear_refs 5) and reports VmHWM after f minus VmRSS before.
ChildResult inChild(const std::function<double()>& f) {
  int fd[2];
  if (pipe(fd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    malloc_trim(0);
    if (std::FILE* c = std::fopen("/proc/self/clear_refs", "w")) {
      std::fputs("5", c);
      std::fclose(c);
    }
    const double before = statusMb("VmRSS:");
    const double out[2] = {f(), statusMb("VmHWM:") - before};
    if (write(fd[1], out, sizeof out) != sizeof out) _exit(2);
    _exit(0);
  }
  close(fd[1]);
  ChildResult r;
  double in[2] = {0.0, 0.0};
  r.ok = read(fd[0], in, sizeof in) == sizeof in;
  close(fd[0]);
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  r.ok = r.ok && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  r.wall = in[0];
  r.cpu = cpuSeconds(u);
  r.peak_mb = in[1];
  return r;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::atof(item.c_str()));
  return v;
}

void realRecording(int repeat) {
  const std::string dir = test::sourceDir() + "/tests/data/mocap2gt/real/";
  const fusion::PoseLog poses = fusion::readPoseLog(dir + "mocap_data.txt");
  const fusion::ImuLog imu = fusion::readImuLog(dir + "imu_data.txt");
  InitializerOptions o;
  o.gravity_magnitude = 9.8;
  fusion::calib::InitializerResult res;
  const Timing whole =
      best(repeat, [&] { res = fusion::calib::initializeCalibration(poses, imu, o); });
  // The steps, as the initializer runs them.
  const fusion::calib::RateSamples pr = fusion::calib::poseBodyRates(poses);
  const fusion::calib::RateSamples gr = fusion::calib::gyroRates(imu);
  fusion::calib::OffsetSearchResult search;
  const Timing t_rates = best(repeat, [&] {
    (void)fusion::calib::poseBodyRates(poses);
    (void)fusion::calib::gyroRates(imu);
  });
  const Timing t_search =
      best(repeat, [&] { search = fusion::calib::searchTimeOffset(pr, gr, o.search); });
  fusion::calib::RotationAlignment ra;
  const Timing t_rot = best(repeat, [&] {
    ra = fusion::calib::alignRotationRates(pr, gr, search.offset_s, Eigen::Quaterniond::Identity(),
                                           Eigen::Vector3d::Zero());
  });
  fusion::calib::LeverArmOptions lo;
  lo.gravity_magnitude = 9.8;
  const Timing t_lever = best(repeat, [&] {
    const fusion::calib::LeverArmProblem p(poses, imu, ra.offset_s, ra.marker_R_imu, ra.gyro_bias,
                                           lo);
    (void)p.solve({});
  });
  // Baseline: the fit of the same recording with the authors' calibration.
  const fusion::calib::Calibration authors =
      fusion::readCalibrationFile(dir + "mocap2gt_calib.yaml").calibration;
  fusion::FitInputs in;
  fusion::PoseStream st;
  st.log = poses;
  in.streams.push_back(st);
  in.imu = imu;
  fusion::FitOptions fo;
  fo.marker_R_imu = authors.marker_R_imu;
  fo.marker_p_imu = authors.marker_p_imu;
  fo.time_offset_ns = authors.time_offset_ns;
  fo.gravity_magnitude = 9.8;
  const Timing t_fit = best(1, [&] { (void)fusion::fitTrajectory(in, fo); });
  // What `fuse` adds: the unit check on every fuse with an IMU (the authors' offset given), and
  // `fuse --estimate time-offset,extrinsic,gravity,biases` from nothing: calibration + fit.
  const Timing t_units = best(
      repeat, [&] { (void)fusion::calib::checkImuUnits(poses, imu, authors.time_offset_ns, 9.8); });
  fusion::calib::FuseCalibrationRequest request;
  request.estimate = fusion::calib::parseEstimateList("time-offset,extrinsic,gravity,biases");
  fusion::calib::Calibration initial, refined;
  const Timing t_fuse = best(1, [&] {
    fusion::FitOptions options;
    options.gravity_magnitude = 9.8;
    fusion::calib::FuseCalibration fc =
        fusion::calib::prepareFuseCalibration(in, request, &options);
    initial = fc.calibration;
    (void)fusion::calib::fitWithCalibration(in, options, &fc);
    refined = fc.calibration;
  });

  std::printf("\n### (a) real MoCap2GT recording, 75 s (%zu poses, %zu IMU samples)\n\n",
              poses.size(), imu.size());
  std::printf("| step | wall [ms] | CPU [ms] | CPU / fit CPU |\n|---|---|---|---|\n");
  auto row = [&](const char* name, const Timing& t) {
    std::printf("| %s | %.1f | %.1f | %.4f |\n", name, t.wall * 1e3, t.cpu * 1e3,
                t.cpu / t_fit.cpu);
  };
  row("rate samples (pose interval rates, gyro)", t_rates);
  row("1. coarse offset search (FFT over every lag)", t_search);
  row("2. rotation + gyro bias + fine offset", t_rot);
  row("3. lever arm + accel bias + gravity", t_lever);
  row("**whole initializer**", whole);
  row("baseline: fitTrajectory with the authors' calibration", t_fit);
  row("unit check of every fuse (checkImuUnits)", t_units);
  row("**fuse from nothing: prepareFuseCalibration + fitWithCalibration (refined in the fit)**",
      t_fuse);
  std::printf(
      "\n| calibration vs the authors' | time offset [ms] | rotation [deg] | lever arm [mm] | "
      "gravity vs the "
      "authors' q_WG [deg] |\n|---|---|---|---|---|\n");
  for (const auto& [name, c] :
       {std::pair<const char*, const fusion::calib::Calibration&>{"initializer only", initial},
        {"refined in the fit", refined}}) {
    std::printf(
        "| %s | %+.4f | %.4f | %.3f | %.4f |\n", name,
        static_cast<double>(c.time_offset_ns - authors.time_offset_ns) * 1e-6,
        c.marker_R_imu.angularDistance(authors.marker_R_imu) * 180.0 / M_PI,
        1e3 * (c.marker_p_imu - authors.marker_p_imu).norm(),
        std::acos(std::clamp(c.gravity_world.normalized().dot(authors.gravity_world.normalized()),
                             -1.0, 1.0)) *
            180.0 / M_PI);
  }
  if (refined.std_dev.time_offset_s && refined.std_dev.rotation_rad &&
      refined.std_dev.translation_m)
    std::printf("\n(refined 1-sigma, %s: offset %.4f ms, rotation %.4f deg, lever arm %.3f mm)\n",
                refined.std_source.c_str(), *refined.std_dev.time_offset_s * 1e3,
                refined.std_dev.rotation_rad->norm() * 180.0 / M_PI,
                refined.std_dev.translation_m->norm() * 1e3);
  std::printf(
      "\n(%d runs, best; search: %zu lags scored, correlation %.4f, peak ratio %.2f; rotation rows "
      "%zu, "
      "lever-arm rows %zu)\n",
      repeat, search.lags, search.correlation, search.peak_ratio, ra.rows, res.lever_arm.rows);
}

void scaling(const std::vector<double>& sizes) {
  std::printf("\n### (b) synthetic recordings: 100 Hz poses, 200 Hz IMU, forked children\n\n");
  std::printf(
      "| data [s] | poses | IMU samples | wall [s] | CPU [s] | CPU ms per s of data | peak [MB] | "
      "MB per min of data |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (double seconds : sizes) {
    test::calib::RecordingSpec spec;
    spec.duration_s = seconds;
    spec.knot_dt_s = 0.1;
    spec.rot_sigma = 1e-3;
    spec.pos_sigma = 5e-4;
    spec.gyro_sigma = 0.005;
    spec.accel_sigma = 0.05;
    spec.offset_ns = -test::fit::kOrigin + 1'000'000'000'000'000;
    // The recording is made here and inherited by the child, which measures its own peak above it.
    const test::calib::Recording rec = test::calib::makeRecording(spec);
    const ChildResult r = inChild([&] {
      const auto w0 = std::chrono::steady_clock::now();
      const fusion::calib::InitializerResult res =
          fusion::calib::initializeCalibration(rec.poses, rec.imu, {});
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      if (!res.calibration.observable.lever_arm) _exit(3);
      return wall;
    });
    const double mb = r.peak_mb;
    std::printf("| %.0f | %zu | %zu | %.3f | %.3f | %.2f | %.0f | %.1f |%s\n", seconds,
                rec.poses.size(), rec.imu.size(), r.wall, r.cpu, 1e3 * r.cpu / seconds, mb,
                60.0 * mb / seconds, r.ok ? "" : " FAILED");
  }
  std::printf(
      "\n(CPU of the child, which only runs the initializer; peak: its high-water mark above its "
      "resident "
      "memory at the start, see inChild.)\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes = {36.0, 360.0, 3600.0};
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--sizes") == 0 && i + 1 < argc) sizes = parseList(argv[++i]);
    if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
      repeat = std::max(1, std::atoi(argv[++i]));
  }
  std::printf("## calibration initializer speed\n");
  realRecording(repeat);
  scaling(sizes);
  return 0;
}
