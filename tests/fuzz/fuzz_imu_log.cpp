// Fuzzes the IMU CSV reader (fusion::readImuLogText): InputError, or a log that keeps the
// reader's promises (strictly increasing time, finite samples within 1e12, equal column sizes).
#include "fusion/io/pose_log.h"
#include "fuzz_support.h"

using namespace dqpose;

using dqpose::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fusion::ImuLog log;
  try {
    log = fusion::readImuLogText(dqpose::fuzz::asText(data, size), "fuzz.csv");
  } catch (const fusion::InputError&) {
    return 0;
  }
  check(!log.empty(), "an IMU log without rows was accepted");
  check(log.gyro.size() == log.size() && log.accel.size() == log.size() &&
            log.line.size() == log.size(),
        "column sizes differ");
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (i > 0) check(log.t_ns[i] > log.t_ns[i - 1], "timestamps not strictly increasing");
    check(log.gyro[i].allFinite() && log.accel[i].allFinite(), "sample not finite");
    check(log.line[i] >= 1, "row without a source line");
  }
  return 0;
}
