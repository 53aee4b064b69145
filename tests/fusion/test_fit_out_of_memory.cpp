// The out-of-memory message of fitTrajectory (issue 9 item 1): a fit that runs out of address
// space (RLIMIT_AS, a little above what the process already holds) stops with an InputError
// naming what was being allocated, the data size and what to try; no crash.
//
// The fit runs in a fresh process: a gtest death test in the "threadsafe" style re-executes the
// test binary for this one test. A fork of the whole fusion_tests process (the former
// runInChild) inherited the heap, threads and mappings of every test run before it in the same
// process, and the limit above its size then failed differently (it passed only under ctest,
// one test per process).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "fusion/io/input_error.h"
#include "support/sanitizer.h"

using namespace dqpose;

namespace {

/// The process's virtual size [bytes] (/proc/self/statm, first field in pages).
long virtualBytes() {
  std::ifstream f("/proc/self/statm");
  long pages = 0;
  f >> pages;
  return pages * ::sysconf(_SC_PAGESIZE);
}

/// In the fresh process: fit 120 s under an address-space limit 16 MB above the current size;
/// prints the InputError's message on stderr and exits 0, or exits 2 (fitted within the limit),
/// 3 (mallopt or setrlimit failed), 4 (another exception).
[[noreturn]] void fitUnderAddressSpaceLimit() {
  int code = 4;
  try {
    test::fit::RecordingSpec spec;
    spec.duration_s =
        120.0;  // the fit needs ~45 MB more than the data (bench_fusion_speed: 0.36 MB/s)
    const test::fit::Recording rec = test::fit::makeRecording(spec);
    const fusion::FitInputs in = test::fit::fitInputs(rec);
    fusion::FitOptions o = test::fit::trueExtrinsicOptions(rec);
    o.num_threads = 1;  // no thread stacks or arenas
    // Blocks of 64 kB and more from fresh mappings, which the limit counts.
    if (::mallopt(M_MMAP_THRESHOLD, 1 << 16) != 1) std::_Exit(3);
    const rlim_t limit = static_cast<rlim_t>(virtualBytes() + (16L << 20));
    const rlimit as{limit, limit};
    if (::setrlimit(RLIMIT_AS, &as) != 0) std::_Exit(3);
    try {
      fusion::fitTrajectory(in, o);
      code = 2;
    } catch (const fusion::InputError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      code = 0;
    }
  } catch (...) {
    code = 4;
  }
  std::fflush(stderr);
  std::_Exit(code);
}

}  // namespace

TEST(FitOutOfMemoryDeathTest, AnAddressSpaceLimitGivesTheStageTheDataSizeAndWhatToTry) {
#if DQPOSE_TEST_ASAN
  GTEST_SKIP()
      << "RLIMIT_AS out-of-memory test is meaningless under AddressSanitizer (its shadow memory)";
#endif
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  using ::testing::AllOf;
  using ::testing::HasSubstr;
  using ::testing::StartsWith;
  EXPECT_EXIT(fitUnderAddressSpaceLimit(), ::testing::ExitedWithCode(0),
              AllOf(StartsWith("out of memory while "),
                    HasSubstr("fitting 12001 poses in 1 stream(s) and 24001 IMU samples over 120"),
                    HasSubstr("try a coarser --knot-dt")))
      << "exit 2: the fit did not run out of memory; 3: mallopt or setrlimit failed; 4: another "
         "exception";
}
