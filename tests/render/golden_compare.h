// The golden-image harness of the render tests: references in tests/data/golden, compared with
// ImageBufAlgo::compare. A pixel fails when a channel differs by more than kFailThreshold
// (0.016, 4 of 255); an image fails when more than kFailFraction (0.1 %) of its pixels fail. On a
// failure the render and a diff image (|a - b| x 16) go to DQPOSE_RENDER_TEST_OUTPUT_DIR
// (build-*/tests/render/golden_out). DQPOSE_UPDATE_GOLDEN=1 rewrites the references instead (and
// skips the comparison); DQPOSE_GOLDEN_DIR=FOLDER reads / writes references there instead of
// tests/data/golden (e.g. regenerate into a scratch folder and cmp with the committed ones).
#pragma once

#include <cstddef>
#include <string>

#include "render/image_output.h"
#include "render/renderer.h"

namespace dqpose::test {

inline constexpr float kFailThreshold = 0.016f;
inline constexpr double kFailFraction = 0.001;

/// DQPOSE_UPDATE_GOLDEN=1 is set.
bool updatingGolden();

/// DQPOSE_GOLDEN_DIR when set, else tests/data/golden.
std::string goldenDir();
std::string goldenPath(const std::string& name);

struct Comparison {
  bool ok = false;
  std::string error;  ///< a file could not be read or the shapes differ (ok is false)
  std::size_t nfail = 0;
  double pixels = 0;
  double maxerror = 0;
  int maxx = 0, maxy = 0;
};

/// Compares two image files by the rule of the file comment. On a failure (not on a read error)
/// writes diff_path (unless empty): |actual - reference| x 16 in RGB, opaque.
Comparison compareWithReference(const std::string& actual, const std::string& reference,
                                const std::string& diff_path);

/// Writes `image` like `dqpose render` would to the output folder, then expectFileMatchesGolden.
void expectMatchesGolden(const std::string& name, const render::Image& image,
                         const render::OutputOptions& out);

/// Compares the image file `actual` with the reference `name` (or, with DQPOSE_UPDATE_GOLDEN=1,
/// makes it the reference and skips the test); a failure leaves the file and a diff in the
/// output folder.
void expectFileMatchesGolden(const std::string& name, const std::string& actual);

}  // namespace dqpose::test
