// The abstract trajectory model the fit driver runs on (internal): what depends on the
// trajectory representation (split R3 x SO3 or coupled dual-quaternion spline) and on the
// spline order K. FitCore (fit_core.h) derives from it and sequences the fit; a model derives
// from FitCore (fit/model/fit_split_fitter.h, fit/model/fit_dq_fitter.h), reads the driver's
// rows, noise and blocks, and implements these hooks. The driver calls them per measurement row
// (raw residuals, gates) or once per stage, never inside a residual evaluation: the costs the
// models add are ordinary Ceres cost functions evaluated without the driver.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <vector>

#include "fusion/fit/core/fit_rows.h"
#include "fusion/fit/fit.h"

namespace dqpose::fusion {
class BandedSpd;
}

namespace dqpose::fusion::detail::fitcore {

class TrajectoryModel {
 public:
  virtual ~TrajectoryModel() = default;

 protected:
  /// Start values (initialControlPoints of stream 0) and their parameter blocks in the driver's
  /// problem (called by buildProblem, after the problem exists).
  virtual void initControlPoints(const std::vector<Eigen::Quaterniond>& q0,
                                 const std::vector<Eigen::Vector3d>& p0) = 0;
  /// Every measurement and smoothness cost (called once by buildProblem, after the pose and IMU
  /// rows, the bias / gravity / intrinsic / calibration blocks and has_smoothness are set).
  virtual void addCosts() = 0;
  /// The unwhitened residuals of pose row j [rad], [m] (trans untouched for rotation-only rows).
  virtual void poseRaw(std::size_t j, Eigen::Vector3d* rot, Eigen::Vector3d* trans) const = 0;
  /// The unwhitened residuals of IMU row j [rad/s], [m/s^2].
  virtual Eigen::Vector3d gyroRaw(std::size_t j) const = 0;
  virtual Eigen::Vector3d accelRaw(std::size_t j) const = 0;
  /// Row j's gates changed (the driver's rows hold them; a model whose costs copy them updates
  /// them).
  virtual void setPoseGates(std::size_t j, double rot_gate, double pos_gate) = 0;
  virtual void setImuGates(std::size_t j, double gyro_gate, double accel_gate) = 0;
  /// The smoothness priors' contribution to the banded surrogates (noise_estimation.h).
  virtual void addSmoothnessSurrogate(BandedSpd* Nt, BandedSpd* Nr) const = 0;
  /// tr(N^-1 S) and c^T S c of the translation and rotation priors (Fellner-Schall).
  virtual SmoothnessTerms smoothnessTerms(const BandedSpd& Nt, const BandedSpd& Nr) const = 0;
  virtual std::shared_ptr<const Trajectory> makeTrajectory() const = 0;
  virtual Coupling coupling() const = 0;
  /// The control point blocks in time order (the banded solver's band).
  virtual void bandBlocks(std::vector<double*>* out) = 0;
  /// How many band blocks one control point has (split: rotation and position, 2; coupled: 1).
  virtual int bandBlocksPerControlPoint() const = 0;
};

}  // namespace dqpose::fusion::detail::fitcore
