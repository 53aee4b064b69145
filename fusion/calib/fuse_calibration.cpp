#include "fusion/calib/fuse_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fusion/calib/sensor_units.h"
#include "fusion/io/calibration_file.h"
#include "fusion/io/input_error.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion::calib {
namespace {

/// "name is not observable ..." for every parameter estimated but not determined.
void warnUnobservable(const Calibration& c, std::vector<std::string>* warnings) {
  struct Item {
    bool estimated, observable;
    const char* name;
  };
  const Item items[] = {
      {c.estimated.time_offset, c.observable.time_offset, "the time offset"},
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
    if (n.find("not observable") != std::string::npos ||
        n.find("not estimated") != std::string::npos)
      why += "; " + n;
  warnings->push_back("calibration: " + names +
                      " not observable from this motion: kept at the prior (given value or "
                      "default) and reported as unobservable" +
                      why);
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
    if (it == "biases")
      e.biases = true;
    else if (it == "gravity")
      e.gravity = true;
    else if (it == "imu-intrinsics")
      e.intrinsics = true;
    else if (it == "time-offset")
      e.time_offset = true;
    else if (it == "extrinsic")
      e.extrinsic = true;
    else if (it == "time-drift")
      throw InputError(
          "--estimate time-drift: not supported yet (the fit has the drift parameter, but its "
          "joint "
          "refinement with the offset is not reliable yet; one constant time offset is estimated: "
          "--estimate time-offset)");
    else if (it != "none" && !it.empty())
      throw UnknownEstimateItem(
          "--estimate: unknown item '" + it +
          "' (biases, gravity, imu-intrinsics, time-offset, time-drift, extrinsic, none)");
  }
  return e;
}

FuseCalibration prepareFuseCalibration(const FitInputs& inputs,
                                       const FuseCalibrationRequest& request, FitOptions* options) {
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
      throw InputError(std::string("--estimate ") +
                       (want.time_offset ? "time-offset" : "extrinsic") +
                       " needs an IMU (--imu FILE): it calibrates the IMU against the poses");
    if (!request.calibration_files.empty() || request.calibration_out)
      throw InputError(
          std::string(request.calibration_out ? "--calibration-out" : "--calibration") +
          " needs an IMU (--imu FILE): it calibrates the IMU against the poses");
  } else {
    const PoseLog& poses = inputs.streams.front().log;
    // 2. Units, on every fuse with an IMU.
    const auto t0 = std::chrono::steady_clock::now();
    const std::optional<std::int64_t> offset =
        want.time_offset ? std::nullopt : std::optional<std::int64_t>(cal.time_offset_ns);
    const ImuUnitCheck units =
        checkImuUnits(poses, *inputs.imu, offset, options->gravity_magnitude);
    out.unit_check_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
  // The fit can refine offset, drift and extrinsic (constant blocks otherwise), but fuse holds
  // them at the initializer's values for now. The time offset (gyro-based): refined jointly with
  // the accelerometer it moved 1.4 ms away from the authors' on the real MoCap2GT recording, whose
  // sensors disagree (bench_calib_refine SENSOR=: from the gyro alone -0.149 ms, from the
  // accelerometer alone +3.28 ms, each 1-sigma 0.006 ms; but on the simulated recording, one true
  // offset, the accelerometer alone is also 1.67 ms off: its time estimate is biased,
  // docs/calibration.md; the fit can refine the offset, FitOptions::estimate_time_offset, test
  // FitCalibration.*). Likewise the extrinsic: refined with the offset held it came out 0.108 deg /
  // 0.76 mm from the authors' (initializer: 0.037 deg / 0.58 mm), beyond the 0.1 deg.
  options->estimate_time_offset = false;
  options->estimate_extrinsic_rotation = false;
  options->estimate_lever_arm = false;
  options->estimate_time_drift = out.has_imu && want.time_drift;
  // Gravity and biases: the calibration's values as the start (estimated) or fixed.
  if (out.has_imu) {
    // Without a known gravity the fit's own start (mean specific force) or z-up.
    const bool gravity_known =
        from_files.gravity || (out.initializer && cal.estimated.gravity && cal.observable.gravity);
    if (gravity_known || !options->estimate_gravity) options->gravity_world = cal.gravity_world;
    options->gyro_bias = cal.gyro_bias;
    options->accel_bias = cal.accel_bias;
  }
  ImuNoiseOptions& n = options->imu_noise;
  const ImuNoiseDensities& f = cal.imu_noise;
  if (!n.accel) n.accel = f.accelerometer_noise_density;
  if (!n.accel_walk) n.accel_walk = f.accelerometer_random_walk;
  if (!n.gyro) n.gyro = f.gyroscope_noise_density;
  if (!n.gyro_walk) n.gyro_walk = f.gyroscope_random_walk;
  return out;
}

FitResult fitWithCalibration(const FitInputs& inputs, FitOptions options, FuseCalibration* fc) {
  FitResult r = fitTrajectory(inputs, options);
  if (!fc->has_imu) return r;
  Calibration& cal = fc->calibration;
  auto restart = [&] {  // the refined time as the start (re-association)
    options.time_offset_ns = r.time_offset_ns;
    options.time_drift = r.time_drift;
  };
  for (int pass = 0; pass < 2 && r.max_time_shift_s > kMaxShiftKnots * r.knot_dt_s; ++pass) {
    restart();
    r = fitTrajectory(inputs, options);
  }
  // Fit-level observability (a near-singular border block): held at the prior, reported.
  const InitializerOptions bounds;
  constexpr double kMaxDriftStd = 1e-4;
  const FitResult::CalibrationSigma& s = r.calibration_sigma;
  struct Check {
    bool* estimate;
    double sigma, bound;
    bool ParameterSet::*field;
    const char* name;
  };
  const Check checks[] = {
      {&options.estimate_time_offset, s.time_offset_s, bounds.max_time_offset_std_s,
       &ParameterSet::time_offset, "time offset"},
      {&options.estimate_extrinsic_rotation, s.rotation_rad.maxCoeff(), bounds.max_rotation_std_rad,
       &ParameterSet::extrinsic_rotation, "extrinsic rotation"},
      {&options.estimate_lever_arm, s.lever_arm_m.maxCoeff(), bounds.max_lever_arm_std_m,
       &ParameterSet::lever_arm, "lever arm"},
      {&options.estimate_gravity, s.gravity_direction_rad, bounds.max_gravity_std_rad,
       &ParameterSet::gravity, "gravity direction"},
  };
  bool refit = false;
  char buf[256];
  std::vector<std::string> warnings;
  if (s.available) {
    for (const Check& c : checks) {
      // Only what the calibration estimates (a plain fuse's own gravity is the fit's business).
      if (!*c.estimate || !(cal.estimated.*c.field) || !(c.sigma > c.bound)) continue;
      *c.estimate = false;
      cal.observable.*c.field = false;
      refit = true;
      std::snprintf(
          buf, sizeof buf,
          "%s not observable in the fit: 1-sigma %.3g above the bound %.3g; kept at its prior",
          c.name, c.sigma, c.bound);
      cal.notes.push_back(buf);
      warnings.push_back(std::string("calibration: ") + buf);
    }
    if (options.estimate_time_drift && s.time_drift > kMaxDriftStd) {
      options.estimate_time_drift = false;
      refit = true;
      std::snprintf(
          buf, sizeof buf,
          "time drift not observable in the fit: 1-sigma %.3g ppm above %.3g ppm; kept at 0",
          1e6 * s.time_drift, 1e6 * kMaxDriftStd);
      cal.notes.push_back(buf);
      warnings.push_back(std::string("calibration: ") + buf);
    }
  }
  if (refit) {
    options.time_offset_ns = cal.time_offset_ns;  // the priors (the initializer's values)
    options.time_drift = 0.0;
    options.marker_R_imu = cal.marker_R_imu;
    options.marker_p_imu = cal.marker_p_imu;
    if (!options.estimate_gravity) options.gravity_world = cal.gravity_world;
    r = fitTrajectory(inputs, options);
  }
  r.warnings.insert(r.warnings.begin(), warnings.begin(), warnings.end());
  // The refined values and their standard deviations.
  const FitResult::CalibrationSigma& f = r.calibration_sigma;
  CalibrationStdDev& sd = cal.std_dev;
  // What the fit refined, with its 1-sigma.
  const auto take = [&f](bool refined, auto* value, const auto& fitted, auto* sd_field,
                         const auto& sigma) {
    if (!refined) return;
    *value = fitted;
    if (f.available) *sd_field = sigma;
  };
  take(options.estimate_time_offset, &cal.time_offset_ns, r.time_offset_ns, &sd.time_offset_s,
       f.time_offset_s);
  take(options.estimate_time_drift, &cal.time_drift, r.time_drift, &sd.time_drift, f.time_drift);
  take(options.estimate_extrinsic_rotation, &cal.marker_R_imu, r.marker_R_imu, &sd.rotation_rad,
       f.rotation_rad);
  take(options.estimate_lever_arm, &cal.marker_p_imu, r.marker_p_imu, &sd.translation_m,
       f.lever_arm_m);
  if (options.estimate_gravity && r.has_imu) {
    cal.gravity_world = r.gravity;
    if (f.available) {
      sd.gravity_m_s2 = f.gravity_m_s2;
      sd.gravity_direction_rad = f.gravity_direction_rad;
    }
  }
  if (options.estimate_biases && !r.gyro_bias.empty()) {  // the bias splines' mean as the constant
    Eigen::Vector3d bg = Eigen::Vector3d::Zero(), ba = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < r.gyro_bias.size(); ++k) {
      bg += r.gyro_bias[k];
      ba += r.accel_bias[k];
    }
    cal.gyro_bias = bg / static_cast<double>(r.gyro_bias.size());
    cal.accel_bias = ba / static_cast<double>(r.accel_bias.size());
  }
  const bool refined_here = options.estimate_time_offset || options.estimate_time_drift ||
                            options.estimate_extrinsic_rotation || options.estimate_lever_arm;
  if (f.available && refined_here)
    cal.std_source = "fit";
  else if (fc->initializer && f.available && options.estimate_gravity && r.has_imu)
    cal.std_source = "initializer; gravity from the fit";  // the gravity std above is the fit's
  else if (fc->initializer)
    cal.std_source = "initializer";
  return r;
}

bool imuModelObservable(const Calibration& c) {
  return !(c.estimated.extrinsic_rotation && !c.observable.extrinsic_rotation) &&
         !(c.estimated.lever_arm && !c.observable.lever_arm) &&
         !(c.estimated.gravity && !c.observable.gravity);
}

std::string reportWithCalibration(const std::string& report_json,
                                  const FuseCalibration& calibration) {
  if (!calibration.has_imu) return report_json;
  nlohmann::json j = nlohmann::json::parse(report_json);
  j["calibration"] = calibrationJson(calibration.calibration);
  return j.dump(2) + "\n";
}

}  // namespace dqpose::fusion::calib
