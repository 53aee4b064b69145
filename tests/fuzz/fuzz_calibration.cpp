// Fuzzes the calibration file reader (ours, Kalibr imu.yaml / camchain, MoCap2GT;
// fusion::readCalibrationText through yaml-cpp). The first byte picks the camchain camera and
// the gravity magnitude, the rest is the file. InputError, or a calibration whose dqpose YAML
// (formatCalibrationYaml) reads back to the same text.
#include <nlohmann/json.hpp>

#include "fusion/io/calibration_file.h"
#include "fusion/io/input_error.h"
#include "fuzz_support.h"

using namespace dqpose;

using dqpose::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  fusion::CalibrationReadOptions options;
  options.camera = data[0] & 1 ? "cam1" : "cam0";
  options.gravity_magnitude = data[0] & 2 ? 9.80665 : 9.81;
  fusion::CalibrationFile file;
  try {
    file =
        fusion::readCalibrationText(dqpose::fuzz::asText(data + 1, size - 1), "fuzz.yaml", options);
  } catch (const fusion::InputError&) {
    return 0;
  }
  const std::string yaml = fusion::formatCalibrationYaml(file.calibration);
  fusion::CalibrationFile back;
  try {
    back = fusion::readCalibrationText(yaml, "back.yaml");
  } catch (const fusion::InputError& e) {
    std::fprintf(stderr, "%s\n%s\n", e.what(), yaml.c_str());
    check(false, "our own calibration YAML is refused");
  }
  check(fusion::formatCalibrationYaml(back.calibration) == yaml,
        "calibration YAML round trip changed it");
  (void)fusion::calibrationJson(file.calibration);
  return 0;
}
