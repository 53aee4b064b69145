// The MoCap2GT authors' calibration of the bundled real recording (tests/data/mocap2gt/real,
// mocap2gt_calib.yaml, verbatim values): M_T_I = (q_MI, p_MI), p_M = R_MI p_I + p_MI, and the
// clock offset t_imu = t_mocap + toff_MI. Shared by the fusion tests and benchmarks.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "dq/quaternion.h"
#include "support/test_paths.h"

namespace dqpose::test::mocap2gt {

inline const Eigen::Vector3d kPMI(-0.007117477, 0.044528666, -0.048920956);
inline const Eigen::Quaterniond kQMI =
    dq::quatFromXyzw(0.579779597, -0.415983546, 0.445214733, -0.540922499).normalized();
inline constexpr std::int64_t kToffNs = 1034771506637179;  // toff_MI = 1034771.506637179 s

/// The folder of the recording (with a trailing slash).
inline std::string dataDir() { return test::sourceDir() + "/tests/data/mocap2gt/real/"; }

}  // namespace dqpose::test::mocap2gt
