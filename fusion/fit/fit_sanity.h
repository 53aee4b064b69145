// The post-fit sanity check (issue 12, defect 3: "a fit whose result contradicts its inputs
// fails with a message, never exit 0 with nonsense"). fitContradictions compares a FitResult with
// the inputs it was fitted to and names every contradiction it finds, each as one line saying
// what contradicts what, with both numbers; `dqpose fuse` refuses a result with any (exit 1, no
// -o, no --report). The checks, each with a margin that no clean recording in the test suite or
// the benchmarks comes near (real MoCap2GT, simulated, EuRoC-like, vibrating, with gaps):
//   1. everything the result reports is finite: the trajectory at every pose time and on a
//      kSanityGridHz grid over the poses' coverage, noise levels, residual RMS, biases, gravity;
//   2. there, the trajectory stays within the pose streams' bounding box, grown by
//      max(kSanityBoxMarginM, kSanityBoxGrowth x its diagonal) on every side (the fit may
//      bridge a dropout, but not fly off: a 1e100 rad/s gyro sample put positions at 4e92 m;
//      where the span reaches past the poses, the IMU's integration alone may drift far);
//   3. at most kSanityMaxPoseRejected of a stream's poses are gated out as outliers;
//   4. at most kSanityMaxImuGated of the IMU samples are gated out (imu_gate.h): a unit mistake
//      or a wrong extrinsic makes most of them contradict the fit;
//   5. the fitted IMU explains its signal: the gyro (accelerometer) residual RMS is below
//      kSanityMaxImuResidualRatio x the RMS of the measured signal's deviation from its mean,
//      where that signal is well above the sensor's white noise (> kSanityMinSignalNoise x
//      white sigma). An IMU of another recording, or one in the wrong frame, explains nothing
//      (measured 0.9-1.3); the clean real MoCap2GT IMU is at 0.016 (gyro) and 0.033
//      (accelerometer) on the full recording.
#pragma once

#include <string>
#include <vector>

#include "fusion/fit/fit.h"

namespace dqpose::fusion {

constexpr double kSanityGridHz = 20.0;
constexpr double kSanityBoxMarginM = 1.0;
constexpr double kSanityBoxGrowth = 1.0;
constexpr double kSanityMaxPoseRejected = 0.25;
constexpr double kSanityMaxImuGated = 0.05;
constexpr double kSanityMaxImuResidualRatio = 0.6;
constexpr double kSanityMinSignalNoise = 10.0;

/// Every contradiction between result and the inputs it was fitted to (empty: none), one
/// message each, naming the stream or file, what contradicts what, and both numbers.
/// imu_checks = false leaves out checks 4 and 5: for a fit whose IMU model is known to be
/// unsure (a calibration asked for but not observable from the motion, kept at its prior, and
/// reported so), where the IMU disagreeing with the poses is what that report already says.
std::vector<std::string> fitContradictions(const FitInputs& inputs, const FitResult& result,
                                           bool imu_checks = true);

/// Throws InputError with every fitContradictions(inputs, result, imu_checks) on one line, if there
/// is any.
void requireConsistentFit(const FitInputs& inputs, const FitResult& result, bool imu_checks = true);

}  // namespace dqpose::fusion
