// The out-of-memory message of fitTrajectory (issue 9 item 1): a fit that runs out of address
// space (RLIMIT_AS in a forked child, a little above what the child already holds) stops with an
// InputError naming what was being allocated, the data size and what to try; no crash.
#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "fusion/fit/fit.h"
#include "fusion/fit_synthetic.h"
#include "fusion/io/input_error.h"
#include "support/run_binary.h"

namespace {

/// The child's virtual size [bytes] (/proc/self/statm, first field in pages).
long virtualBytes() {
  std::ifstream f("/proc/self/statm");
  long pages = 0;
  f >> pages;
  return pages * ::sysconf(_SC_PAGESIZE);
}

TEST(FitOutOfMemory, AnAddressSpaceLimitGivesTheStageTheDataSizeAndWhatToTry) {
  const dqtest::ScratchDir dir;
  const std::string message_file = dir.file("message.txt");
  const int code = dqtest::runInChild([&] {
    fittest::RecordingSpec spec;
    spec.duration_s = 120.0;  // the fit needs ~45 MB more than the data (bench_fusion_speed: 0.36 MB/s)
    const fittest::Recording rec = fittest::makeRecording(spec);
    const fusion::FitInputs in = fittest::fitInputs(rec);
    fusion::FitOptions o = fittest::trueExtrinsicOptions(rec);
    o.num_threads = 1;  // no thread stacks or arenas in the child
    // Blocks of 64 kB and more from fresh mappings, which the limit counts: the heap this process
    // inherited may hold hundreds of MB freed by earlier tests, where the fit would fit.
    if (::mallopt(M_MMAP_THRESHOLD, 1 << 16) != 1) return 3;
    const rlim_t limit = static_cast<rlim_t>(virtualBytes() + (16L << 20));
    const rlimit as{limit, limit};
    if (::setrlimit(RLIMIT_AS, &as) != 0) return 3;
    try {
      fusion::fitTrajectory(in, o);
    } catch (const fusion::InputError& e) {
      std::FILE* f = std::fopen(message_file.c_str(), "w");
      if (f == nullptr) return 4;
      std::fputs(e.what(), f);
      std::fclose(f);
      return 0;
    }
    return 2;  // fitted within the limit
  });
  ASSERT_EQ(code, 0) << "2: the fit did not run out of memory; 3: mallopt or setrlimit failed; 99: another exception";
  std::ifstream f(message_file);
  std::stringstream m;
  m << f.rdbuf();
  const std::string msg = m.str();
  EXPECT_EQ(msg.rfind("out of memory while ", 0), 0u) << msg;
  EXPECT_NE(msg.find("fitting 12001 poses in 1 stream(s) and 24001 IMU samples over 120"), std::string::npos) << msg;
  EXPECT_NE(msg.find("try a coarser --knot-dt"), std::string::npos) << msg;
}

}  // namespace
