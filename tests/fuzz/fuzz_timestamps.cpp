// Fuzzes the query-timestamp reader (fusion::readTimestampsText, `interp --at-file`): InputError
// or a non-empty list whose every entry prints and reads back exactly (formatTimestamp ->
// text::parseSecondsToNs).
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"
#include "fuzz_support.h"

using namespace dqpose;

using dqpose::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::int64_t> times;
  try {
    times = fusion::readTimestampsText(dqpose::fuzz::asText(data, size), "fuzz.txt");
  } catch (const fusion::InputError&) {
    return 0;
  }
  check(!times.empty(), "an empty timestamp list was accepted");
  for (std::int64_t t : times) {
    std::int64_t back = 0;
    check(fusion::text::parseSecondsToNs(fusion::formatTimestamp(t), back) ==
                  fusion::text::NumberStatus::kOk &&
              back == t,
          "formatTimestamp does not read back");
  }
  return 0;
}
