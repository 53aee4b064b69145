// Helpers shared by the libFuzzer targets (tests/fuzz/fuzz_*.cpp): the input as text, a
// process-wide scratch folder for the readers that take a path, and a check that stops the run
// with a message (a finding) when an invariant of a successful read does not hold.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace dqpose::fuzz {

inline std::string_view asText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Stops the run (abort: libFuzzer saves the input) with `what` when `ok` is false.
inline void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
  std::abort();
}

/// A folder made once per process under $TMPDIR (mkdtemp) and removed at exit; the readers that
/// take a path read the input from a file in it.
const std::string& scratchDir();

/// Writes `bytes` to scratchDir()/name and returns its path.
std::string writeScratch(const std::string& name, std::string_view bytes);

/// Removes scratchDir()/name (no error if it is not there).
void removeScratch(const std::string& name);

}  // namespace dqpose::fuzz
