// How a pose spline couples rotation and translation: the one enum for the interpolating
// B-spline (dq/pose_interpolator.h, `dqpose interp --coupling`) and the fitter
// (fusion/fit/fit.h, `dqpose fuse --coupling`; fusion::Coupling is this type).
#pragma once

namespace dqpose::dq {

/// R3 x SO3 (position and rotation splines apart), or one spline of unit dual quaternions
/// (screw-coupled SE3).
enum class PoseCoupling { kSplit, kDualQuaternion };

}  // namespace dqpose::dq
