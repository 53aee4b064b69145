// Fuzzes the pose log reader (TUM, EuRoC, KITTI; fusion::readPoseLogText). The first byte picks
// the format (auto, tum, euroc, kitti at 10 Hz), the rest is the file. A read either throws
// fusion::InputError or gives a log that keeps the reader's promises, and whose TUM text reads
// back to the same numbers.
#include <cmath>

#include "fusion/io/pose_log.h"
#include "fuzz_support.h"

using namespace dqpose;

using dqpose::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  fusion::PoseReadOptions options;
  constexpr fusion::PoseFormat kFormats[] = {fusion::PoseFormat::kAuto, fusion::PoseFormat::kTum,
                                             fusion::PoseFormat::kEuroc,
                                             fusion::PoseFormat::kKitti};
  options.format = kFormats[data[0] % 4];
  if (options.format == fusion::PoseFormat::kKitti || data[0] % 8 == 4)
    options.kitti_rate_hz = 10.0;
  fusion::PoseLog log;
  try {
    log = fusion::readPoseLogText(dqpose::fuzz::asText(data + 1, size - 1), "fuzz.txt", options);
  } catch (const fusion::InputError&) {
    return 0;
  }
  check(!log.empty(), "a log without rows was accepted");
  check(log.rotation.size() == log.size() && log.position.size() == log.size() &&
            log.line.size() == log.size(),
        "column sizes differ");
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (i > 0) check(log.t_ns[i] > log.t_ns[i - 1], "timestamps not strictly increasing");
    check(std::abs(log.rotation[i].norm() - 1.0) < 1e-12, "rotation not unit");
    check(log.position[i].allFinite() && log.position[i].cwiseAbs().maxCoeff() <= 1e12,
          "position not finite or huge");
  }
  const fusion::PoseLog back = fusion::readPoseLogText(fusion::formatTum(log), "back.txt",
                                                       {fusion::PoseFormat::kTum, {}, {}});
  check(back.size() == log.size(), "TUM round trip changed the row count");
  for (std::size_t i = 0; i < log.size(); ++i) {
    check(back.t_ns[i] == log.t_ns[i], "TUM round trip changed a timestamp");
    check(back.position[i] == log.position[i], "TUM round trip changed a position");
    check(back.rotation[i].coeffs() == log.rotation[i].coeffs(),
          "TUM round trip changed a rotation");
  }
  return 0;
}
