// What `dqpose fuse` does for the calibration around the fit (issue 10, part 2): given the logs,
// `--estimate`, `--calibration` files and the given `--time-offset` / `--extrinsic`, the
// calibration the fit uses, what was observable, and the warnings for stderr.
//
//  1. The starting point: the calibration files in order (later ones override, so a Kalibr
//     camchain and an imu.yaml combine), then `--time-offset` / `--extrinsic` over them.
//  2. The IMU's units, on every fuse with an IMU (sensor_units.h checkImuUnits: gyro and
//     accelerometer columns swapped, an accelerometer in g, a gyro in deg/s): InputError.
//  3. The initializer (initializer.h) from nothing for what `--estimate` lists, when the time
//     offset or the extrinsic is to be estimated, or a calibration is to be written
//     (`--calibration-out`; a `--report` alone reports the calibration the fit used).
//     A parameter the motion does not excite keeps its prior and gets a warning.
//  4. The fit's options: the calibration as the start; refined in the fit what `--estimate`
//     lists and the initializer found observable (time offset, extrinsic rotation, lever arm,
//     gravity; `time-drift` from 0), the rest constant at its value (a given gravity direction
//     and given biases too); the files' IMU noise densities where `--imu-noise` left a field
//     empty. fitWithCalibration then runs the fit and takes its refined values back.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "fusion/calib/initializer.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/model/imu_calibration.h"
#include "fusion/io/calibration.h"

namespace dqpose::fusion::calib {

/// `--estimate LIST`: biases, gravity, imu-intrinsics, time-offset, extrinsic (rotation and lever
/// arm), none.
struct EstimateList {
  bool biases = false, gravity = false, intrinsics = false, time_offset = false, extrinsic = false,
       time_drift = false;
  /// The initializer's parameter set for this list.
  ParameterSet parameters() const;
};

/// An item that is not a known one (a usage error: the CLI exits 2).
class UnknownEstimateItem : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Parses the comma-separated list. Throws UnknownEstimateItem for an unknown item.
EstimateList parseEstimateList(const std::string& list);

struct FuseCalibrationRequest {
  EstimateList estimate;
  std::vector<std::string> calibration_files;  ///< `--calibration`, in order
  bool time_offset_given = false;  ///< `--time-offset`: FitOptions::time_offset_ns holds it
  bool extrinsic_given = false;  ///< `--extrinsic`: FitOptions::marker_R_imu, marker_p_imu hold it
  bool calibration_out =
      false;  ///< `--calibration-out`: run the initializer for what --estimate lists
};

struct FuseCalibration {
  bool has_imu = false;
  Calibration calibration;  ///< what the fit uses, with the initializer's estimates and stds
  std::optional<InitializerResult> initializer;  ///< when it ran
  std::vector<std::string> warnings;  ///< for stderr (unobservable parameters, unused values)
  std::string summary;                ///< the initializer's summary (empty if it did not run)
  double unit_check_seconds = 0.0;    ///< wall time of checkImuUnits
};

/// Steps 1-4 of the header comment; `options` holds the CLI's values and is updated for the fit.
/// Throws InputError (a bad file, a unit mistake, the initializer's failures; `--estimate
/// time-offset` or `extrinsic` or `--calibration-out` without an IMU).
FuseCalibration prepareFuseCalibration(const FitInputs& inputs,
                                       const FuseCalibrationRequest& request, FitOptions* options);

/// The fit with the calibration refined inside it (the options prepareFuseCalibration set):
/// fitTrajectory, then
///  - once more from the refined time when it moved an IMU sample by more than
///    kMaxShiftKnots knot spacings from its segment (the association is fixed within a fit);
///  - a refined parameter whose 1-sigma from the fit's covariance exceeds the initializer's
///    observability bound (1 ms, 1 deg, 10 mm, 1 deg; 100 ppm for the drift) is held at its
///    prior (the initializer's value) and the fit run again; it is reported unobservable;
/// and the refined values with their standard deviations (std_source "fit") go into
/// calibration->calibration. Throws what fitTrajectory throws.
FitResult fitWithCalibration(const FitInputs& inputs, FitOptions options,
                             FuseCalibration* calibration);

/// False when an extrinsic rotation, lever arm or gravity was asked for (--estimate) but the
/// motion does not excite it (kept at its prior, with a warning): the post-fit sanity check
/// (fusion/fit/fit_sanity.h) then leaves its IMU residual checks out.
bool imuModelObservable(const Calibration& c);

/// The fit's --report JSON with "calibration" (calibrationJson) added when there is an IMU.
std::string reportWithCalibration(const std::string& report_json,
                                  const FuseCalibration& calibration);

}  // namespace dqpose::fusion::calib
