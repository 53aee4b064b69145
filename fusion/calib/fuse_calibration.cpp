#include "fusion/calib/fuse_calibration.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "fusion/calib/sensor_units.h"
#include "fusion/io/calibration_file.h"
#include "fusion/io/input_error.h"
#include "fusion/io/text_scan.h"

namespace fusion::calib {
namespace {

/// A given gravity this far from (0, 0, -G) is one the fit would not use (it is z-up unless it
/// estimates gravity).
constexpr double kGravityTiltWarning = 1e-4;  // rad

/// "name is not observable ..." for every parameter estimated but not determined.
void warnUnobservable(const Calibration& c, std::vector<std::string>* warnings) {
  struct Item {
    bool estimated, observable;
    const char* name;
  };
  const Item items[] = {{c.estimated.time_offset, c.observable.time_offset, "the time offset"},
                        {c.estimated.extrinsic_rotation, c.observable.extrinsic_rotation, "the extrinsic rotation"},
                        {c.estimated.lever_arm, c.observable.lever_arm, "the lever arm"},
                        {c.estimated.gravity, c.observable.gravity, "gravity"},
                        {c.estimated.gyro_bias, c.observable.gyro_bias, "the gyro bias"},
                        {c.estimated.accel_bias, c.observable.accel_bias, "the accelerometer bias"}};
  std::string names;
  for (const Item& i : items)
    if (i.estimated && !i.observable) names += (names.empty() ? "" : ", ") + std::string(i.name);
  if (names.empty()) return;
  std::string why;
  for (const std::string& n : c.notes)
    if (n.find("not observable") != std::string::npos || n.find("not estimated") != std::string::npos)
      why += "; " + n;
  warnings->push_back("calibration: " + names + " not observable from this motion: kept at the prior (given value or "
                      "default) and reported as unobservable" + why);
}

}  // namespace

ParameterSet EstimateList::parameters() const {
  ParameterSet p;
  p.time_offset = time_offset;
  p.extrinsic_rotation = p.lever_arm = extrinsic;
  p.gravity = gravity;
  p.gyro_bias = p.accel_bias = biases;
  return p;
}

EstimateList parseEstimateList(const std::string& list) {
  EstimateList e;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::string it(text::trim(item));
    if (it == "biases") e.biases = true;
    else if (it == "gravity") e.gravity = true;
    else if (it == "imu-intrinsics") e.intrinsics = true;
    else if (it == "time-offset") e.time_offset = true;
    else if (it == "extrinsic") e.extrinsic = true;
    else if (it == "time-drift")
      throw InputError("--estimate time-drift: not supported yet (one constant time offset is estimated: "
                       "--estimate time-offset)");
    else if (it != "none" && !it.empty())
      throw UnknownEstimateItem("--estimate: unknown item '" + it +
                                "' (biases, gravity, imu-intrinsics, time-offset, extrinsic, none)");
  }
  return e;
}

FuseCalibration prepareFuseCalibration(const FitInputs& inputs, const FuseCalibrationRequest& request,
                                       FitOptions* options) {
  FuseCalibration out;
  const EstimateList& want = request.estimate;
  // 1. The starting point: files, then the command line's values over them.
  Calibration& cal = out.calibration;
  cal.gravity_world = Eigen::Vector3d(0.0, 0.0, -options->gravity_magnitude);
  ParameterSet from_files;
  CalibrationReadOptions read_options;
  read_options.gravity_magnitude = options->gravity_magnitude;
  for (const std::string& path : request.calibration_files) {
    const CalibrationFile file = readCalibrationFile(path, read_options);
    mergeCalibration(file, &cal);
    from_files.time_offset |= file.given.time_offset;
    from_files.extrinsic_rotation |= file.given.extrinsic_rotation;
    from_files.lever_arm |= file.given.lever_arm;
    from_files.gravity |= file.given.gravity;
    from_files.gyro_bias |= file.given.gyro_bias;
    from_files.accel_bias |= file.given.accel_bias;
  }
  if (request.time_offset_given) cal.time_offset_ns = options->time_offset_ns;
  if (request.extrinsic_given) {
    cal.marker_R_imu = options->marker_R_imu;
    cal.marker_p_imu = options->marker_p_imu;
  }
  // A file's own observable/estimated/std_dev/notes describe another run: this run's are its own.
  cal.observable = {};
  cal.estimated = {};
  cal.std_dev = {};
  cal.notes.clear();

  out.has_imu = inputs.imu.has_value();
  const bool initialize = want.time_offset || want.extrinsic || request.calibration_out;
  if (!out.has_imu) {
    if (want.time_offset || want.extrinsic)
      throw InputError(std::string("--estimate ") + (want.time_offset ? "time-offset" : "extrinsic") +
                       " needs an IMU (--imu FILE): it calibrates the IMU against the poses");
    if (!request.calibration_files.empty() || request.calibration_out)
      throw InputError(std::string(request.calibration_out ? "--calibration-out" : "--calibration") +
                       " needs an IMU (--imu FILE): it calibrates the IMU against the poses");
  } else {
    const PoseLog& poses = inputs.streams.front().log;
    // 2. Units, on every fuse with an IMU.
    const auto t0 = std::chrono::steady_clock::now();
    const std::optional<std::int64_t> offset =
        want.time_offset ? std::nullopt : std::optional<std::int64_t>(cal.time_offset_ns);
    const ImuUnitCheck units = checkImuUnits(poses, *inputs.imu, offset, options->gravity_magnitude);
    out.unit_check_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.warnings.insert(out.warnings.end(), units.warnings.begin(), units.warnings.end());
    // 3. The initializer.
    if (initialize) {
      InitializerOptions io;
      io.prior = cal;
      io.estimate = want.parameters();
      io.gravity_magnitude = options->gravity_magnitude;
      out.initializer = initializeCalibration(poses, *inputs.imu, io);
      const ImuNoiseDensities noise = cal.imu_noise;
      cal = out.initializer->calibration;
      cal.imu_noise = noise;
      out.summary = formatInitializerSummary(*out.initializer);
      warnUnobservable(cal, &out.warnings);
    }
  }
  // 4. The fit's options.
  options->time_offset_ns = cal.time_offset_ns;
  options->marker_R_imu = cal.marker_R_imu;
  options->marker_p_imu = cal.marker_p_imu;
  options->estimate_biases = want.biases;
  options->estimate_gravity = want.gravity && (!cal.estimated.gravity || cal.observable.gravity);
  options->estimate_intrinsics = want.intrinsics;
  ImuNoiseOptions& n = options->imu_noise;
  const ImuNoiseDensities& f = cal.imu_noise;
  if (!n.accel) n.accel = f.accelerometer_noise_density;
  if (!n.accel_walk) n.accel_walk = f.accelerometer_random_walk;
  if (!n.gyro) n.gyro = f.gyroscope_noise_density;
  if (!n.gyro_walk) n.gyro_walk = f.gyroscope_random_walk;
  if (out.has_imu && !options->estimate_gravity) {
    const Eigen::Vector3d down(0.0, 0.0, -1.0);
    const double tilt = std::acos(std::clamp(cal.gravity_world.normalized().dot(down), -1.0, 1.0));
    if (tilt > kGravityTiltWarning)
      out.warnings.push_back("calibration: gravity " +
                             std::string(cal.estimated.gravity ? "is not observable" : "is given") +
                             " but the fit cannot hold a gravity direction fixed yet: it uses (0, 0, -G) (z up), " +
                             std::to_string(tilt * 180.0 / M_PI) + " deg from it; add gravity to --estimate");
  }
  if (out.has_imu && !want.biases && (from_files.gyro_bias || from_files.accel_bias) &&
      (cal.gyro_bias.squaredNorm() > 0.0 || cal.accel_bias.squaredNorm() > 0.0))
    out.warnings.push_back("calibration: the file's biases are not used: the fit holds biases at zero unless it "
                           "estimates them (add biases to --estimate)");
  return out;
}

std::string reportWithCalibration(const std::string& report_json, const FuseCalibration& calibration) {
  if (!calibration.has_imu) return report_json;
  nlohmann::json j = nlohmann::json::parse(report_json);
  j["calibration"] = calibrationJson(calibration.calibration);
  return j.dump(2) + "\n";
}

}  // namespace fusion::calib
