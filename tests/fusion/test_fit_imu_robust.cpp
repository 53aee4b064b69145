// The IMU gates (fusion/fit/model/imu_gate.h). IMU glitches below the reader's physical bounds (a
// single gyro sample of 300 rad/s, a burst of 10 gyro samples of 50 rad/s, one accelerometer sample
// of 500 m/s^2) must not damage the fit: measured as the largest rotation / position difference to
// the fit of the clean IMU over the whole span, with both trajectory representations (the Ceres
// solver has the same objective and gave the same numbers to 4 digits; left out for time). And no
// clean sample may be gated: synthetic, and the real MoCap2GT IMU (quantized gyro readings, on
// which a gate without a scale floor rejected most samples).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fit_synthetic.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_sanity.h"
#include "fusion/fit/model/imu_gate.h"
#include "fusion/io/pose_log.h"
#include "fusion/mocap2gt_calibration.h"

using namespace dqpose;

namespace {

using fusion::detail::firstRoundImuGates;

/// The gyro and accelerometer reports of a fit with IMU.
const fusion::StreamReport& sensorReport(const fusion::FitResult& r, const std::string& kind) {
  for (const fusion::StreamReport& s : r.streams)
    if (s.kind == kind) return s;
  ADD_FAILURE() << "no " << kind << " stream in the result";
  return r.streams.front();
}

/// The "imu gates" progress lines of a fit (fusion/fit/core/fit_build.cpp, FitCore::applyImuGates),
/// and how many of them gated a gyro or accelerometer sample out: a sample gated in any round
/// changes the fit.
struct GateLog {
  std::vector<std::string> lines;
  int rounds_with_gated = 0;
  void attach(fusion::FitOptions* o) {
    o->progress = [this](const std::string& line) {
      if (line.rfind("imu gates", 0) != 0) return;
      lines.push_back(line);
      std::size_t g = 1, a = 1;
      const std::size_t at = line.find("): gyro ");
      if (at == std::string::npos ||
          std::sscanf(line.c_str() + at, "): gyro %zu, accel %zu", &g, &a) != 2) {
        ADD_FAILURE() << "unexpected gate line: " << line;
        return;
      }
      if (g + a > 0) ++rounds_with_gated;
    };
  }
};

struct Difference {
  double rot_deg = 0, pos_mm = 0;
};

const test::fit::Recording& recording() {
  static const test::fit::Recording r = [] {
    test::fit::RecordingSpec spec;
    spec.duration_s = 12.0;
    spec.pose_hz = 30.0;
    return test::fit::makeRecording(spec);
  }();
  return r;
}

fusion::FitResult fitWith(const fusion::ImuLog& imu,
                          const std::function<void(fusion::FitOptions*)>& adjust,
                          GateLog* gates = nullptr) {
  const test::fit::Recording& r = recording();
  fusion::FitInputs in;
  fusion::PoseStream s;
  s.log = r.poses;
  in.streams.push_back(s);
  in.imu = imu;
  fusion::FitOptions o;
  o.marker_R_imu = r.truth.marker_R_imu;
  o.marker_p_imu = r.truth.marker_p_imu;
  if (adjust) adjust(&o);
  if (gates) gates->attach(&o);
  return fusion::fitTrajectory(in, o);
}

Difference differenceOf(const fusion::FitResult& a, const fusion::FitResult& b) {
  Difference d;
  const double t0 = std::max(a.trajectory->tMin(), b.trajectory->tMin());
  const double t1 = std::min(a.trajectory->tMax(), b.trajectory->tMax());
  for (double t : test::fit::linspace(t0, t1, 2000)) {
    const dq::PoseSample<double> x = a.trajectory->evaluate(t, 0), y = b.trajectory->evaluate(t, 0);
    d.rot_deg = std::max(
        d.rot_deg,
        dq::rotationAngle(Eigen::Quaterniond(x.rotation.conjugate() * y.rotation)) * 180.0 / M_PI);
    d.pos_mm = std::max(d.pos_mm, 1e3 * (x.position - y.position).norm());
  }
  return d;
}

struct Glitch {
  const char* name;
  std::function<void(fusion::ImuLog*)> apply;
};

std::vector<Glitch> glitches() {
  return {
      {"gyro 300 rad/s x1", [](fusion::ImuLog* imu) { imu->gyro[1000].x() = 300.0; }},
      {"gyro 50 rad/s x10",
       [](fusion::ImuLog* imu) {
         for (int k = 0; k < 10; ++k) imu->gyro[1500 + k].y() = 50.0;
       }},
      {"accel 500 m/s^2 x1", [](fusion::ImuLog* imu) { imu->accel[1200].z() = 500.0; }},
  };
}

void expectGlitchesHarmless(const std::string& what,
                            const std::function<void(fusion::FitOptions*)>& adjust) {
  const test::fit::Recording& r = recording();
  GateLog clean_gates;
  const fusion::FitResult clean = fitWith(r.imu, adjust, &clean_gates);
  EXPECT_EQ(sensorReport(clean, "gyro").rejected, 0u) << what << ": clean synthetic gyro";
  EXPECT_EQ(sensorReport(clean, "accel").rejected, 0u) << what << ": clean synthetic accelerometer";
  EXPECT_GE(clean_gates.lines.size(), 2u) << what;
  EXPECT_EQ(clean_gates.rounds_with_gated, 0) << what << ": a clean sample was gated in some round";
  for (const Glitch& g : glitches()) {
    fusion::ImuLog imu = r.imu;
    g.apply(&imu);
    const fusion::FitResult fit = fitWith(imu, adjust);
    const Difference d = differenceOf(clean, fit);
    std::printf(
        "[%s] %s: max difference to the clean fit %.4g deg, %.4g mm; gated out: %zu gyro, %zu "
        "accel\n",
        what.c_str(), g.name, d.rot_deg, d.pos_mm, sensorReport(fit, "gyro").rejected,
        sensorReport(fit, "accel").rejected);
    EXPECT_LT(d.rot_deg, 0.05) << what << ": " << g.name;
    EXPECT_LT(d.pos_mm, 0.5) << what << ": " << g.name;
  }
}

}  // namespace

TEST(FitImuRobust, GlitchesBarelyMoveTheBandedSplitFit) {
  expectGlitchesHarmless("banded split", {});
}

TEST(FitImuRobust, GlitchesBarelyMoveTheDualQuaternionFit) {
  expectGlitchesHarmless(
      "banded dq", [](fusion::FitOptions* o) { o->coupling = fusion::Coupling::kDualQuaternion; });
}

TEST(ImuGate, ResidualGatesBeyondTheLimitInRobustScalesAndEverythingNotFinite) {
  using fusion::detail::kImuGateNorm;
  using fusion::detail::residualImuGates;
  // Standard-Gaussian-like norms (median 1.538): the scale is 1, the limit kImuGateNorm.
  std::vector<double> n(101, 1.5382);
  n[3] = 0.0;
  n[4] = 1e-8;
  n[5] = kImuGateNorm;
  n[6] = std::nextafter(kImuGateNorm, 1e300);
  n[7] = std::numeric_limits<double>::infinity();
  n[8] = std::numeric_limits<double>::quiet_NaN();
  fusion::detail::SensorGates g = residualImuGates(n);
  EXPECT_DOUBLE_EQ(g.limit, kImuGateNorm);
  EXPECT_EQ(g.out, 3u);
  EXPECT_EQ(g.gate[3] + g.gate[4] + g.gate[5], 3.0);
  EXPECT_EQ(g.gate[6] + g.gate[7] + g.gate[8], 0.0);
  // Residuals 10x the weight's sigma (an over-trusted IMU): the limit grows with them.
  for (double& x : n) x *= 10.0;
  g = residualImuGates(n);
  EXPECT_NEAR(g.limit, 10.0 * kImuGateNorm, 1e-9 * kImuGateNorm);
  EXPECT_EQ(g.out, 3u);
  EXPECT_EQ(residualImuGates({}).out, 0u);
}

TEST(ImuGate, SensorResolutionIsTheSmallestNonZeroStep) {
  using fusion::detail::sensorResolution;
  EXPECT_EQ(sensorResolution({}), 0.0);
  EXPECT_EQ(sensorResolution({Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 2, 3)}), 0.0);
  std::vector<Eigen::Vector3d> v;
  for (int j = 0; j < 100; ++j)
    v.push_back(0.004 * Eigen::Vector3d(j / 7, -(j / 3), 5));  // steps of 0.004
  EXPECT_NEAR(sensorResolution(v), 0.004, 1e-15);
}

/// A quantized, mostly repeating signal (what the real gyro reads when slow) plus a fast
/// large swing: nothing may be gated; glitches among it are, exactly those.
std::vector<Eigen::Vector3d> quantizedSignal() {
  std::vector<Eigen::Vector3d> v;
  const double step = 1e-3;
  for (int j = 0; j < 4000; ++j) {
    const double t = j / 500.0;
    Eigen::Vector3d x(0.002 * std::sin(0.5 * t), 0.001 * std::cos(0.3 * t),
                      -0.004);  // slow: mostly equal readings
    if (t > 4.0 && t < 5.0)
      x += Eigen::Vector3d(5.0, -3.0, 2.0) * std::sin(M_PI * (t - 4.0)) *
           std::sin(20.0 * t);  // fast swing
    for (int a = 0; a < 3; ++a) x[a] = step * std::round(x[a] / step);
    v.push_back(x);
  }
  return v;
}

TEST(ImuGate, FirstRoundKeepsEveryCleanQuantizedSample) {
  const std::vector<Eigen::Vector3d> v = quantizedSignal();
  EXPECT_EQ(firstRoundImuGates(v, 0.0).out, 0u);
  EXPECT_EQ(firstRoundImuGates(v, 6e-4).out, 0u);
}

TEST(ImuGate, FirstRoundGatesASpikeAndABurstAndNothingElse) {
  std::vector<Eigen::Vector3d> v = quantizedSignal();
  v[1000].x() = 300.0;
  for (int k = 0; k < 10; ++k) v[1500 + static_cast<std::size_t>(k)].y() = 50.0;
  v[2200].z() = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> g = firstRoundImuGates(v, 6e-4).gate;
  EXPECT_EQ(std::count(g.begin(), g.end(), 0.0), 12);
  EXPECT_EQ(g[1000], 0.0);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(g[1500 + static_cast<std::size_t>(k)], 0.0) << k;
  EXPECT_EQ(g[2200], 0.0);
}

/// The README walk-through's input (tests/data/mocap2gt/real, seconds 10-20 of the mocap every
/// 10th row, the real IMU over the same seconds, the authors' calibration; the walk-through
/// itself, with the whole IMU log, runs in docs.readme_walkthrough): no gyro or accelerometer
/// sample of this clean real recording is gated in any round (the attempt without a scale floor
/// gated 25,385 of 32,925), and the post-fit sanity check (fit_sanity.h) finds nothing to object
/// to.
TEST(FitImuRobust, NoCleanRealSampleIsGated) {
  const fusion::PoseLog mocap = fusion::readPoseLog(test::mocap2gt::dataDir() + "mocap_data.txt");
  fusion::FitInputs in;
  fusion::PoseStream ps;
  ps.log.path = "keys_30hz";
  std::size_t row = 0;
  for (std::size_t k = 0; k < mocap.size(); ++k) {
    const double s = 1e-9 * static_cast<double>(mocap.t_ns[k]);  // the mocap clock starts near 0 s
    if (s < 10.0 || s > 20.0) continue;
    if (row++ % 10 != 0) continue;
    ps.log.t_ns.push_back(mocap.t_ns[k]);
    ps.log.rotation.push_back(mocap.rotation[k]);
    ps.log.position.push_back(mocap.position[k]);
    ps.log.line.push_back(mocap.line[k]);
  }
  in.streams.push_back(ps);
  // The IMU over the same seconds (the whole log would extend the fitted span to 65 s).
  const fusion::ImuLog imu = fusion::readImuLog(test::mocap2gt::dataDir() + "imu_data.txt");
  fusion::ImuLog slice;
  slice.path = imu.path;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    const double s = 1e-9 * static_cast<double>(imu.t_ns[k] - test::mocap2gt::kToffNs);
    if (s < 10.0 || s > 20.0) continue;
    slice.t_ns.push_back(imu.t_ns[k]);
    slice.gyro.push_back(imu.gyro[k]);
    slice.accel.push_back(imu.accel[k]);
    slice.line.push_back(imu.line[k]);
  }
  in.imu = slice;
  fusion::FitOptions o;
  o.marker_R_imu = test::mocap2gt::kQMI;
  o.marker_p_imu = test::mocap2gt::kPMI;
  o.time_offset_ns = test::mocap2gt::kToffNs;
  GateLog gates;
  gates.attach(&o);
  const fusion::FitResult fit = fusion::fitTrajectory(in, o);
  for (const std::string& line : gates.lines) std::printf("  %s\n", line.c_str());
  EXPECT_GE(gates.lines.size(), 2u);
  EXPECT_EQ(gates.rounds_with_gated, 0) << "a clean real sample was gated in some round";
  const fusion::StreamReport& gyro = sensorReport(fit, "gyro");
  const fusion::StreamReport& accel = sensorReport(fit, "accel");
  std::printf("real walk-through: %zu gyro / %zu accel of %zu samples gated\n", gyro.rejected,
              accel.rejected, gyro.samples);
  EXPECT_GT(gyro.samples, 4000u);
  EXPECT_EQ(gyro.rejected, 0u);
  EXPECT_EQ(accel.rejected, 0u);
  const std::vector<std::string> contradictions = fusion::fitContradictions(in, fit);
  EXPECT_TRUE(contradictions.empty()) << contradictions.front();
}
