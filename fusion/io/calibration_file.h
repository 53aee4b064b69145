// Calibration files (YAML, read with yaml-cpp): dqpose's own, and the calibrations of Kalibr
// and MoCap2GT mapped onto it. See fusion/io/calibration.h for the frames and signs.
//
// dqpose calibration (written by writeCalibrationFile, read back exactly; every key optional on
// read, unknown keys refused):
//   format: dqpose-calibration            version: 1
//   time_offset_s: 1034771.506582371      # t_imu = t_pose + time_offset_s (9 decimals: exact ns)
//   marker_T_imu:                          # p_marker = R p_imu + t, W_T_I = W_T_M marker_T_imu
//     translation_m: [x, y, z]
//     rotation_xyzw: [x, y, z, w]          # unit (norm in [0.9, 1.1] accepted, then normalized)
//   gravity_world_m_s2: [gx, gy, gz]       # g_W in the pose stream's world frame
//   gyro_bias_rad_s: [..]   accel_bias_m_s2: [..]
//   observable: {time_offset: bool, extrinsic_rotation: bool, lever_arm: bool, gravity: bool,
//                gyro_bias: bool, accel_bias: bool}    # estimated and determined by the data
//   estimated: {time_offset, extrinsic_rotation, lever_arm, gravity, gyro_bias, accel_bias}
//   std_dev:                               # 1-sigma, only of what was estimated
//     time_offset_s, marker_T_imu: {translation_m, rotation_rad}, gravity_world_m_s2,
//     gravity_direction_rad, gyro_bias_rad_s, accel_bias_m_s2
//   imu_noise: {accelerometer_noise_density, accelerometer_random_walk, gyroscope_noise_density,
//               gyroscope_random_walk, update_rate}   # Kalibr's names, units and meaning
//   notes: [strings]
// Numbers are written in the shortest form that reads back as the same double.
//
// Kalibr imu.yaml (keys at the top level, or under imu0 as in an imu-camchain result):
//   accelerometer_noise_density [m/s^2/sqrt(Hz)], accelerometer_random_walk [m/s^3/sqrt(Hz)],
//   gyroscope_noise_density [rad/s/sqrt(Hz)], gyroscope_random_walk [rad/s^2/sqrt(Hz)],
//   update_rate [Hz] -> imu_noise, same names (continuous densities, the same convention as
//   `--imu-noise ACC,ACC_RW,GYR,GYR_RW` in that order). Other keys (rostopic, model, T_i_b,
//   time_offset) are ignored.
// Kalibr camchain (camchain-imucam.yaml), camera `camera` (cam0 by default):
//   T_cam_imu (4x4, IMU -> camera coordinates: p_cam = T_cam_imu p_imu) -> marker_T_imu, the
//   camera being the tracked body (poses world_T_camera): translation = the last column,
//   rotation = the 3x3 block (orthonormal to 1e-6, det > 0, last row 0 0 0 1);
//   timeshift_cam_imu (t_imu = t_cam + shift) -> time_offset_s unchanged (same convention).
// MoCap2GT (mocap2gt_calib.yaml, estimator/simulator configs): p_MI -> translation, q_MI
//   (x y z w) -> rotation, toff_MI -> time_offset_s (t_imu = t_mocap + toff_MI), q_WG -> gravity
//   g_W = R_WG (0, 0, -G) with G = gravity_magnitude from the same file if present, else the
//   reader's gravity_magnitude. Other keys are ignored.
// Bad files: InputError "FILE:LINE: what is wrong" (the YAML node's line), "FILE: ..." when no
// line is to blame (missing, unreadable, empty, no calibration keys at all).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>

#include "fusion/io/calibration.h"

namespace dqpose::fusion {

enum class CalibrationFileKind { kDqpose, kKalibrImu, kKalibrCamchain, kMocap2gt };

struct CalibrationReadOptions {
  std::string camera = "cam0";      ///< camchain: which camera's T_cam_imu
  double gravity_magnitude = 9.81;  ///< MoCap2GT q_WG -> g_W when the file has no gravity_magnitude
};

/// What a file gives: values in `calibration`, and which of them the file set in `given`
/// (imu_noise fields are optionals of their own). Our files also fill observable, estimated,
/// std_dev and notes.
struct CalibrationFile {
  std::string path;
  CalibrationFileKind kind = CalibrationFileKind::kDqpose;
  calib::Calibration calibration;
  calib::ParameterSet given;
};

/// Reads any of the formats above (detected from its keys). Throws InputError.
CalibrationFile readCalibrationFile(const std::string& path,
                                    const CalibrationReadOptions& options = {});

/// readCalibrationFile on text in memory, `name` standing for the file (for tests and fuzzers).
CalibrationFile readCalibrationText(std::string_view text, const std::string& name,
                                    const CalibrationReadOptions& options = {});

/// Copies what `file` gives onto `into` (values it does not give are left as they are), so
/// several files (a camchain and an imu.yaml) can be combined into one starting point.
void mergeCalibration(const CalibrationFile& file, calib::Calibration* into);

/// The dqpose calibration YAML text of a calibration (see the header comment).
std::string formatCalibrationYaml(const calib::Calibration& calibration);

/// The same calibration as a JSON object (the `--report` JSON's "calibration"): the keys, nesting
/// and values of formatCalibrationYaml (made from that text, so the two cannot drift apart),
/// numbers as JSON numbers, plus "time_offset_ns" (integer, exact where a double is not).
nlohmann::json calibrationJson(const calib::Calibration& calibration);

/// Writes formatCalibrationYaml atomically (temporary name, renamed when complete). Throws
/// InputError "PATH: cannot write: REASON"; no partial file is left behind.
void writeCalibrationFile(const std::string& path, const calib::Calibration& calibration);

}  // namespace dqpose::fusion
