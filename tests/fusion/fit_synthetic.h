// Synthetic ground truth for the fitter tests (basalt's pattern): a random smooth split
// R3 x SO3 cumulative B-spline world_T_marker(t), and measurements made EXACTLY from its
// analytic derivatives: poses (q, p at t), gyro R_MI^T w + b_g and accelerometer
// R_MI^T [R^T (a_W - g_W) + alpha x l + w x (w x l)] + b_a (fusion/fit/model/imu_residual.h, the
// Kalibr / basalt model), with known constant biases, gravity direction and extrinsic M_T_I =
// (R_MI, l). Optional Gaussian noise with a fixed seed. Shared by tests/fusion and tests/cli.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/spline/pose_spline.h"
#include "fusion/fit/fit.h"
#include "fusion/io/pose_log.h"

namespace dqpose::test::fit {

/// Epoch-like origin (ns): no precision may be lost in time conversions.
inline constexpr std::int64_t kOrigin = 1403636580838555648;

struct Truth {
  dq::PoseSpline<double> spline;  ///< world_T_marker, t = seconds since kOrigin
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero(), accel_bias = Eigen::Vector3d::Zero();
  Eigen::Quaterniond marker_R_imu = Eigen::Quaterniond::Identity();
  Eigen::Vector3d marker_p_imu = Eigen::Vector3d::Zero();
  double duration = 0.0;
};

/// Smooth random motion: control points of a uniform order-K spline on [0, duration] with
/// spacing knot_dt (duration / knot_dt must be an integer), their increments an AR(1) process
/// (correlation 0.9) whose stationary std per axis is rot_step [rad] / pos_step [m] per knot.
/// pull > 0 draws the position back towards its start by that fraction per knot (a bounded
/// working volume for long recordings: pull 1e-3 at 0.1 s knots keeps it within a few metres
/// for an hour; 0 is a free random walk).
inline Truth makeTruth(int order, double knot_dt, double duration, unsigned seed,
                       double rot_step = 0.06, double pos_step = 0.02, double pull = 0.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const int segments = static_cast<int>(std::lround(duration / knot_dt));
  const int n = segments + order - 1;
  const dq::KnotVector kv = dq::KnotVector::uniform(order, 0.0, knot_dt, n);
  std::vector<Eigen::Quaterniond> q(static_cast<std::size_t>(n));
  std::vector<Eigen::Vector3d> p(static_cast<std::size_t>(n));
  q[0] = dq::quatExp(Eigen::Vector3d(0.3, -0.5, 2.0));
  p[0] = Eigen::Vector3d(0.4, -0.2, 1.1);
  const double rho = 0.9, innov = std::sqrt(1.0 - rho * rho);
  Eigen::Vector3d dr(n01(rng), n01(rng), n01(rng)), dp(n01(rng), n01(rng), n01(rng));
  for (int i = 1; i < n; ++i) {
    dr = rho * dr + innov * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    dp = rho * dp + innov * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    q[static_cast<std::size_t>(i)] =
        (q[static_cast<std::size_t>(i - 1)] * dq::quatExp(Eigen::Vector3d(rot_step * dr)))
            .normalized();
    p[static_cast<std::size_t>(i)] = p[static_cast<std::size_t>(i - 1)] + pos_step * dp -
                                     pull * (p[static_cast<std::size_t>(i - 1)] - p[0]);
  }
  Truth t;
  t.spline = dq::PoseSpline<double>(kv, q, p);
  t.duration = duration;
  t.gravity = 9.81 * Eigen::Vector3d(0.08, -0.15, -1.0).normalized();
  t.gyro_bias = Eigen::Vector3d(0.011, -0.007, 0.004);
  t.accel_bias = Eigen::Vector3d(-0.06, 0.045, 0.09);
  return t;
}

/// A lever arm of ~7 cm and a 40-degree rotation (the IMU is NOT the marker frame).
inline void setExtrinsic(Truth* t) {
  t->marker_R_imu = dq::quatExp(Eigen::Vector3d(0.3, -0.5, 0.4));
  t->marker_p_imu = Eigen::Vector3d(0.05, -0.03, 0.04);
}

/// n + 1 times from kOrigin every period_ns.
inline std::vector<std::int64_t> grid(std::int64_t period_ns, std::int64_t end_ns) {
  std::vector<std::int64_t> t;
  for (std::int64_t x = 0; x <= end_ns; x += period_ns) t.push_back(kOrigin + x);
  return t;
}

inline double sec(std::int64_t t_ns) { return fusion::secondsSince(t_ns, kOrigin); }

/// Exact poses at the given times (+ optional noise: rot_sigma per axis [rad], pos_sigma [m]).
inline fusion::PoseLog samplePoses(const Truth& truth, const std::vector<std::int64_t>& t_ns,
                                   double rot_sigma = 0.0, double pos_sigma = 0.0,
                                   unsigned seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  fusion::PoseLog log;
  log.path = "poses.tum";
  log.t_ns.reserve(t_ns.size());
  log.rotation.reserve(t_ns.size());
  log.position.reserve(t_ns.size());
  log.line.reserve(t_ns.size());
  for (std::int64_t t : t_ns) {
    const dq::PoseSample<double> s = truth.spline.evaluate(sec(t), 0);
    Eigen::Quaterniond q = s.rotation.normalized();
    Eigen::Vector3d p = s.position;
    if (rot_sigma > 0.0)
      q = (q *
           dq::quatExp(Eigen::Vector3d(rot_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)))))
              .normalized();
    if (pos_sigma > 0.0) p += pos_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    log.t_ns.push_back(t);
    log.rotation.push_back(q);
    log.position.push_back(p);
    log.line.push_back(0);
  }
  return log;
}

/// The exact IMU measurement model at spline time t: gyro and specific force in the IMU frame.
inline void imuAt(const Truth& truth, double t, Eigen::Vector3d* gyro, Eigen::Vector3d* accel) {
  const dq::PoseSample<double> s = truth.spline.evaluate(t, 2);
  const Eigen::Matrix3d R = s.rotation.normalized().toRotationMatrix();
  const Eigen::Matrix3d R_IM = truth.marker_R_imu.toRotationMatrix().transpose();
  const Eigen::Vector3d& w = s.angular_velocity;
  const Eigen::Vector3d& l = truth.marker_p_imu;
  const Eigen::Vector3d f_M = R.transpose() * (s.acceleration - truth.gravity) +
                              s.angular_acceleration.cross(l) + w.cross(w.cross(l));
  *gyro = R_IM * w + truth.gyro_bias;
  *accel = R_IM * f_M + truth.accel_bias;
}

/// A sinusoidal vibration a sin(2 pi f t + phase) per axis, added to a sensor's readings.
struct Tone {
  double frequency_hz = 0.0;
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();  ///< per axis [sensor unit]
  Eigen::Vector3d phase = Eigen::Vector3d::Zero();      ///< per axis [rad]
};

/// A multirotor-like accelerometer vibration: four tones between 40 and 120 Hz (propeller
/// harmonics; at a 200 Hz IMU the 120 Hz one aliases to 80 Hz), 0.5-1.2 m/s^2 per axis, about
/// 1.4 m/s^2 RMS in all.
inline std::vector<Tone> rotorVibration() {
  return {{40.0, Eigen::Vector3d(0.6, 0.5, 1.2), Eigen::Vector3d(0.0, 1.1, 2.3)},
          {63.0, Eigen::Vector3d(0.4, 0.7, 0.5), Eigen::Vector3d(0.7, 2.9, 0.2)},
          {87.0, Eigen::Vector3d(0.3, 0.3, 0.8), Eigen::Vector3d(1.9, 0.4, 3.1)},
          {120.0, Eigen::Vector3d(0.5, 0.4, 0.6), Eigen::Vector3d(2.6, 1.5, 0.9)}};
}

/// The ADIS16448 data-sheet noise densities (what a Kalibr user passes; the issue's
/// `--imu-noise 2e-3,3e-3,1.7e-4,1.9e-5`): white noise and bias random walk.
struct SheetDensities {
  static constexpr double kAccel = 2.0e-3, kAccelWalk = 3.0e-3, kGyro = 1.7e-4, kGyroWalk = 1.9e-5;
};

/// IMU samples at the given times (+ optional white noise, discrete std per axis, and
/// vibration tones on the accelerometer).
inline fusion::ImuLog sampleImu(const Truth& truth, const std::vector<std::int64_t>& t_ns,
                                double gyro_sigma = 0.0, double accel_sigma = 0.0,
                                unsigned seed = 2, const std::vector<Tone>& accel_tones = {}) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  fusion::ImuLog log;
  log.path = "imu.csv";
  log.t_ns.reserve(t_ns.size());
  log.gyro.reserve(t_ns.size());
  log.accel.reserve(t_ns.size());
  log.line.reserve(t_ns.size());
  for (std::int64_t t : t_ns) {
    Eigen::Vector3d g, a;
    const double ts = sec(t);
    imuAt(truth, ts, &g, &a);
    if (gyro_sigma > 0.0) g += gyro_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    if (accel_sigma > 0.0) a += accel_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    for (const Tone& tone : accel_tones)
      for (int k = 0; k < 3; ++k)
        a[k] += tone.amplitude[k] * std::sin(2.0 * M_PI * tone.frequency_hz * ts + tone.phase[k]);
    log.t_ns.push_back(t);
    log.gyro.push_back(g);
    log.accel.push_back(a);
    log.line.push_back(0);
  }
  return log;
}

/// The IMU log as EuRoC imu0/data.csv text (round-trip digits).
inline std::string formatImuCsv(const fusion::ImuLog& log) {
  std::string s =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m "
      "s^-2],"
      "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  char buf[512];
  for (std::size_t k = 0; k < log.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                  static_cast<long long>(log.t_ns[k]), log.gyro[k].x(), log.gyro[k].y(),
                  log.gyro[k].z(), log.accel[k].x(), log.accel[k].y(), log.accel[k].z());
    s += buf;
  }
  return s;
}

/// A whole synthetic recording (benchmarks and long-recording tests): handheld-like smooth
/// 6-DoF motion in a bounded volume (makeTruth: 0.1 s knots, ~0.4 rad/s, ~0.3 m/s, pull 1e-3),
/// the IMU 7 cm / 40 deg off the marker (setExtrinsic; unless imu_offset is false), poses at
/// pose_hz and the IMU at imu_hz over [0, duration_s] (the IMU over [imu_begin_s, imu_end_s] if
/// set: e.g. EuRoC's IMU runs longer than its poses). Times on the rate grids of fusion::timeGrid
/// from kOrigin.
struct RecordingSpec {
  double duration_s = 60.0;
  double pose_hz = 100.0, imu_hz = 200.0;
  double pose_rot_sigma = 0.3 * M_PI / 180.0, pose_pos_sigma = 1e-3;  ///< per axis
  double gyro_sigma = 2e-3, accel_sigma = 2e-2;                       ///< discrete, per axis
  std::vector<Tone> accel_tones;
  double imu_begin_s = 0.0, imu_end_s = -1.0;  ///< -1: duration_s
  bool imu_offset =
      true;  ///< the IMU 7 cm / 40 deg off the marker (false: the IMU is the body frame)
  unsigned seed = 7;
};

struct Recording {
  Truth truth;
  fusion::PoseLog poses;
  fusion::ImuLog imu;
};

/// Times begin + round(k 1e9 / hz) ns from kOrigin over [begin_s, end_s] (seconds).
inline std::vector<std::int64_t> rateGrid(double hz, double begin_s, double end_s) {
  std::vector<std::int64_t> t;
  const auto b = static_cast<std::int64_t>(std::llround(begin_s * 1e9));
  const auto e = static_cast<std::int64_t>(std::llround(end_s * 1e9));
  t.reserve(static_cast<std::size_t>((end_s - begin_s) * hz) + 2);
  for (long long k = 0;; ++k) {
    const auto x = b + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / hz));
    if (x > e) break;
    t.push_back(kOrigin + x);
  }
  return t;
}

inline Recording makeRecording(const RecordingSpec& spec) {
  Recording r;
  const double imu_end = spec.imu_end_s < 0.0 ? spec.duration_s : spec.imu_end_s;
  const double span = std::max(spec.duration_s, imu_end) + 1.0;  // whole knots, covering both
  r.truth = makeTruth(4, 0.1, std::ceil(span), spec.seed, 0.04, 0.03, 1e-3);
  if (spec.imu_offset) setExtrinsic(&r.truth);
  r.poses = samplePoses(r.truth, rateGrid(spec.pose_hz, 0.0, spec.duration_s), spec.pose_rot_sigma,
                        spec.pose_pos_sigma, spec.seed + 1);
  r.imu = sampleImu(r.truth, rateGrid(spec.imu_hz, spec.imu_begin_s, imu_end), spec.gyro_sigma,
                    spec.accel_sigma, spec.seed + 2, spec.accel_tones);
  return r;
}

/// The vibrating recording of the weight tests and benches: 30 Hz poses, an IMU with 20x the
/// sheet's white noise and rotor tones on the accelerometer (a MAV's).
inline RecordingSpec vibratingSpec(double duration_s, unsigned seed) {
  RecordingSpec spec;
  spec.duration_s = duration_s;
  spec.pose_hz = 30.0;
  spec.gyro_sigma = 20.0 * SheetDensities::kGyro * std::sqrt(200.0);
  spec.accel_sigma = 20.0 * SheetDensities::kAccel * std::sqrt(200.0);
  spec.accel_tones = rotorVibration();
  spec.seed = seed;
  return spec;
}

/// The recording's poses as one stream plus its IMU, and fit options with its true extrinsic.
inline fusion::FitInputs fitInputs(const Recording& rec) {
  fusion::FitInputs in;
  fusion::PoseStream ps;
  ps.log = rec.poses;
  in.streams.push_back(ps);
  in.imu = rec.imu;
  return in;
}
inline fusion::FitOptions trueExtrinsicOptions(const Recording& rec) {
  fusion::FitOptions o;
  o.marker_R_imu = rec.truth.marker_R_imu;
  o.marker_p_imu = rec.truth.marker_p_imu;
  return o;
}

/// A small cheap poses-only problem: 2 s of noise-free 50 Hz poses of a random order-4 truth,
/// 50 ms knots, a fixed tiny smoothness weight, one thread; imu() gives a matching 200 Hz IMU.
struct SmallFit {
  Truth truth;
  fusion::FitInputs in;
  fusion::FitOptions o;
  explicit SmallFit(unsigned seed = 41) : truth(makeTruth(4, 0.1, 2.0, seed)) {
    fusion::PoseStream s;
    s.log = samplePoses(truth, grid(20'000'000, 2'000'000'000));
    in.streams.push_back(s);
    o.num_threads = 1;
    o.knot_dt_s = 0.05;
    o.smoothness = 1e-6;
  }
  fusion::ImuLog imu() const { return sampleImu(truth, grid(5'000'000, 2'000'000'000)); }
};

/// Max rotation angle [rad] and position distance [m] between the fit and the truth at the
/// given spline times.
struct TrajectoryError {
  double max_rot = 0.0, max_pos = 0.0, rms_rot = 0.0, rms_pos = 0.0;
};
template <typename Eval>
TrajectoryError compare(const Truth& truth, const Eval& fit, const std::vector<double>& times) {
  TrajectoryError e;
  for (double t : times) {
    const dq::PoseSample<double> a = truth.spline.evaluate(t, 0);
    const dq::PoseSample<double> b = fit(t);
    const double r = dq::rotationAngle(Eigen::Quaterniond(a.rotation.conjugate() * b.rotation));
    const double p = (a.position - b.position).norm();
    e.max_rot = std::max(e.max_rot, r);
    e.max_pos = std::max(e.max_pos, p);
    e.rms_rot += r * r;
    e.rms_pos += p * p;
  }
  if (!times.empty()) {
    e.rms_rot = std::sqrt(e.rms_rot / static_cast<double>(times.size()));
    e.rms_pos = std::sqrt(e.rms_pos / static_cast<double>(times.size()));
  }
  return e;
}

/// Evenly spaced spline times in [a, b] (count >= 2).
inline std::vector<double> linspace(double a, double b, int count) {
  std::vector<double> t;
  for (int i = 0; i < count; ++i) t.push_back(a + (b - a) * i / (count - 1));
  return t;
}

}  // namespace dqpose::test::fit
