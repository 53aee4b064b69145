#include "golden_compare.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "render_testing.h"

namespace dqpose::test {

bool updatingGolden() {
  const char* v = std::getenv("DQPOSE_UPDATE_GOLDEN");
  return v && std::string(v) == "1";
}

std::string goldenDir() {
  const char* v = std::getenv("DQPOSE_GOLDEN_DIR");
  return v && *v ? std::string(v) : dataDir() + "/golden";
}

std::string goldenPath(const std::string& name) { return goldenDir() + "/" + name + ".png"; }

Comparison compareWithReference(const std::string& actual, const std::string& reference,
                                const std::string& diff_path) {
  Comparison c;
  OIIO::ImageBuf a(actual), b(reference);
  if (!a.read()) return c.error = actual + ": " + a.geterror(), c;
  if (!b.read()) return c.error = reference + ": " + b.geterror(), c;
  if (a.spec().width != b.spec().width || a.spec().height != b.spec().height ||
      a.spec().nchannels != b.spec().nchannels) {
    return c.error = "sizes or channel counts differ", c;
  }
  const OIIO::ImageBufAlgo::CompareResults cmp =
      OIIO::ImageBufAlgo::compare(a, b, kFailThreshold, 0.004f);
  // OIIO 2.4 also raises `error` when some pixel fails; a real failure leaves nothing counted.
  if (cmp.error && cmp.nfail == 0) return c.error = "compare: " + OIIO::geterror(), c;
  c.nfail = static_cast<std::size_t>(cmp.nfail);
  c.pixels = static_cast<double>(a.spec().width) * a.spec().height;
  c.maxerror = cmp.maxerror;
  c.maxx = cmp.maxx;
  c.maxy = cmp.maxy;
  c.ok = static_cast<double>(cmp.nfail) <= kFailFraction * c.pixels;
  if (!c.ok && !diff_path.empty()) {
    OIIO::ImageBuf diff = OIIO::ImageBufAlgo::absdiff(a, b);
    diff = OIIO::ImageBufAlgo::mul(diff, 16.0f);
    const int order[4] = {0, 1, 2, -1};
    const float fill[4] = {0, 0, 0, 1};
    diff = OIIO::ImageBufAlgo::channels(diff, 4, order, fill);
    if (!diff.write(diff_path)) c.error = diff_path + ": " + diff.geterror();
  }
  return c;
}

namespace {

std::filesystem::path outputDir() {
  const std::filesystem::path out_dir = DQPOSE_RENDER_TEST_OUTPUT_DIR;
  std::filesystem::create_directories(out_dir);
  return out_dir;
}

}  // namespace

void expectMatchesGolden(const std::string& name, const render::Image& image,
                         const render::OutputOptions& out) {
  const std::string actual = (outputDir() / (name + ".png")).string();
  render::writeImage(actual, image, out);
  expectFileMatchesGolden(name, actual);
}

void expectFileMatchesGolden(const std::string& name, const std::string& actual) {
  const std::filesystem::path out_dir = outputDir();
  const std::string diff = (out_dir / (name + "_diff.png")).string();
  std::error_code ec;
  std::filesystem::remove(diff, ec);  // a diff image is only ever from this run
  const std::string golden = goldenPath(name);
  if (updatingGolden()) {
    std::filesystem::create_directories(std::filesystem::path(golden).parent_path());
    std::filesystem::copy_file(actual, golden, std::filesystem::copy_options::overwrite_existing);
    GTEST_SKIP() << "updated " << golden;
  }
  ASSERT_TRUE(std::filesystem::exists(golden))
      << golden << " is missing: run with DQPOSE_UPDATE_GOLDEN=1";
  // Keep a copy of what was compared next to the diff (actual may live in a scratch folder).
  const std::string kept = (out_dir / (name + ".png")).string();
  if (std::filesystem::path(actual) != std::filesystem::path(kept)) {
    std::filesystem::copy_file(actual, kept, std::filesystem::copy_options::overwrite_existing, ec);
  }
  const Comparison c = compareWithReference(actual, golden, diff);
  EXPECT_TRUE(c.ok) << name << ": " << c.error << c.nfail << " of " << c.pixels
                    << " pixels differ by more than " << kFailThreshold << " (max " << c.maxerror
                    << " at " << c.maxx << "," << c.maxy << "); see " << kept << " and " << diff
                    << " (DQPOSE_UPDATE_GOLDEN=1 regenerates the references)";
}

}  // namespace dqpose::test
