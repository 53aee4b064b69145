// Image output: frame patterns, the exact sRGB quantizer, PNG (8-bit RGBA, colour type 6,
// unassociated alpha) and EXR (float RGBA, reproducible bytes), temporary files and renames,
// write errors reported (file-size limit), FIFOs and symlinks written through, the asynchronous
// writer's error handling.
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "render/color.h"
#include "render/errors.h"
#include "render/image_output.h"
#include "render_testing.h"
#include "support/fifo_reader.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;

TEST(FramePattern, FormatsLikePrintf) {
  EXPECT_EQ(render::FramePattern("out/f_%05d.png").path(12), "out/f_00012.png");
  EXPECT_EQ(render::FramePattern("f%d.exr").path(7), "f7.exr");
  EXPECT_EQ(render::FramePattern("f%4d.png").path(7), "f   7.png");
  EXPECT_EQ(render::FramePattern("f%04i.png").path(123456), "f123456.png");
  EXPECT_EQ(render::FramePattern("a%%b_%d.png").path(3), "a%b_3.png");
  EXPECT_EQ(render::FramePattern("100%%.png").path(3), "100%.png");
  const render::FramePattern fixed("still.png");
  EXPECT_FALSE(fixed.hasFrameNumber());
  EXPECT_EQ(fixed.path(9), "still.png");
  for (const char* bad :
       {"f_%s.png", "f_%d_%d.png", "f_%5", "f_%-5d.png", "f_%40d.png", "f_%x.png", ""}) {
    EXPECT_THROW(render::FramePattern{bad}, render::InputError) << bad;
  }
}

TEST(SrgbQuantizer, MatchesTheExactFormula) {
  const render::SrgbQuantizer q;
  int checked = 0;
  for (int i = 0; i <= 200000; ++i) {
    const float v = static_cast<float>(i) / 200000.0f;
    const double encoded = 255.0 * render::linearToSrgb(v);
    if (std::abs(encoded - std::floor(encoded) - 0.5) < 1e-4) continue;  // a tie within float noise
    ASSERT_EQ(q(v), static_cast<int>(std::lround(encoded))) << v;
    ++checked;
  }
  EXPECT_GT(checked, 199000);
  // The table lookup equals the binary search for (nearly) every float in [0, 1].
  std::uint32_t bits_one;
  const float one = 1.0f;
  std::memcpy(&bits_one, &one, sizeof(one));
  for (std::uint32_t bits = 0; bits <= bits_one; bits += 61) {
    float v;
    std::memcpy(&v, &bits, sizeof(v));
    ASSERT_EQ(q(v), q.search(v)) << v;
  }
  // ... and at every threshold and one float either side of it.
  for (int c = 0; c < 255; ++c) {
    const float t = static_cast<float>(render::srgbToLinear((c + 0.5) / 255.0));
    for (float v : {std::nextafter(t, 0.0f), t, std::nextafter(t, 2.0f)})
      EXPECT_EQ(q(v), q.search(v)) << c;
    EXPECT_EQ(q(t), c + 1);
    EXPECT_EQ(q(std::nextafter(t, 0.0f)), c);
  }
  // Every code is reachable, and out-of-range input is clamped.
  for (int c = 0; c < 256; ++c)
    EXPECT_EQ(q(static_cast<float>(render::srgbToLinear(c / 255.0))), c);
  EXPECT_EQ(q(-1.0f), 0);
  EXPECT_EQ(q(NAN), 0);
  EXPECT_EQ(q(1.5f), 255);
  EXPECT_EQ(q(INFINITY), 255);
}

render::Image fourPixels() {
  render::Image img;
  img.width = 2;
  img.height = 2;
  img.rgba = {0,     0,     0,     0,     // empty
              0.5f,  0.5f,  0.5f,  1,     // opaque linear 0.5
              0.25f, 0.1f,  0,     0.5f,  // half covered, premultiplied
              0.04f, 0.02f, 0.01f, 0.05f};
  return img;
}

TEST(Encode, Png8IsSrgbWithUnassociatedAlpha) {
  const render::SrgbQuantizer q;
  const std::vector<std::uint8_t> t = render::encodeRgba8(fourPixels(), {});
  ASSERT_EQ(t.size(), 16u);
  EXPECT_EQ(std::vector<std::uint8_t>(t.begin(), t.begin() + 4),
            (std::vector<std::uint8_t>{0, 0, 0, 0}));
  EXPECT_EQ(t[4], 188);  // round(255 * srgb(0.5))
  EXPECT_EQ(t[7], 255);
  EXPECT_EQ(t[8], q(0.5f));  // 0.25 / 0.5
  EXPECT_EQ(t[9], q(0.2f));
  EXPECT_EQ(t[10], 0);
  EXPECT_EQ(t[11], 128);
  EXPECT_EQ(t[12], q(0.8f));
  EXPECT_EQ(t[15], 13);  // round(0.05 * 255)

  render::OutputOptions bg;
  bg.background_srgb = Eigen::Vector3f(1.0f, 0.5f, 0.0f);
  const std::vector<std::uint8_t> b = render::encodeRgba8(fourPixels(), bg);
  EXPECT_EQ(b[0], 255);
  EXPECT_EQ(b[1], 128);
  EXPECT_EQ(b[2], 0);
  EXPECT_EQ(b[3], 255);  // over a background colour every pixel is opaque
  const float bg_g = static_cast<float>(render::srgbToLinear(0.5));
  EXPECT_EQ(b[9], q(0.1f + 0.5f * bg_g));  // composited over the background
  EXPECT_EQ(b[11], 255);
  EXPECT_EQ(b[15], 255);
}

TEST(Encode, FloatIsPremultipliedAndComposited) {
  const render::Image img = fourPixels();
  EXPECT_EQ(render::encodeRgbaFloat(img, {}), img.rgba);
  render::OutputOptions bg;
  bg.background_srgb = Eigen::Vector3f(1.0f, 1.0f, 1.0f);
  const std::vector<float> f = render::encodeRgbaFloat(img, bg);
  EXPECT_FLOAT_EQ(f[0], 1.0f);
  EXPECT_FLOAT_EQ(f[3], 1.0f);  // opaque over a background colour
  EXPECT_FLOAT_EQ(f[8], 0.75f);
  EXPECT_FLOAT_EQ(f[11], 1.0f);
}

TEST(WriteImage, PngIsEightBitRgbaColourType6AndRoundTrips) {
  test::ScratchDir dir;
  const std::string path = dir.file("a.png");
  const render::Image img = fourPixels();
  render::writeImage(path, img, {});
  const std::string bytes = test::readBytes(path);
  ASSERT_GT(bytes.size(), 33u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  EXPECT_EQ(static_cast<int>(bytes[24]), 8);  // bit depth
  EXPECT_EQ(static_cast<int>(bytes[25]), 6);  // colour type RGBA
  OIIO::ImageSpec raw;
  raw.attribute("oiio:UnassociatedAlpha", 1);  // the file's values, not premultiplied on read
  auto in = OIIO::ImageInput::open(path, &raw);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, 4);
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
  std::vector<std::uint8_t> pixels(16);
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, pixels.data()));
  EXPECT_EQ(pixels, render::encodeRgba8(img, {}));
  EXPECT_EQ(dir.list(), std::vector<std::string>{"a.png"});
}

TEST(WriteImage, ExrIsFloatRgbaAndReproducible) {
  test::ScratchDir dir;
  const render::Image img = fourPixels();
  render::writeImage(dir.file("a.exr"), img, {});
  render::writeImage(dir.file("b.exr"), img, {});
  EXPECT_EQ(test::readBytes(dir.file("a.exr")), test::readBytes(dir.file("b.exr")));
  auto in = OIIO::ImageInput::open(dir.file("a.exr"));
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, 4);
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(in->spec().get_string_attribute("DateTime"), render::kReproducibleDateTime);
  std::vector<float> pixels(16);
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, pixels.data()));
  EXPECT_EQ(pixels, img.rgba);
}

TEST(WriteImage, FailuresLeaveNothingBehind) {
  test::ScratchDir dir;
  const render::Image img = fourPixels();
  EXPECT_THROW(render::writeImage(dir.file("missing/a.png"), img, {}), render::RenderError);
  EXPECT_THROW(render::writeImage(dir.file("a.tif"), img, {}), render::InputError);
  render::Image empty;
  EXPECT_THROW(render::writeImage(dir.file("e.png"), empty, {}), render::RenderError);
  EXPECT_TRUE(dir.list().empty());
}

TEST(FrameWriter, WritesEverythingAndReportsTheFirstError) {
  test::ScratchDir dir;
  {
    render::FrameWriter writer({}, 2);
    for (int k = 0; k < 6; ++k)
      writer.submit(dir.file("f" + std::to_string(k) + ".png"), fourPixels());
    writer.finish();
  }
  EXPECT_EQ(dir.list().size(), 6u);
  render::FrameWriter writer({}, 1, 1);
  writer.submit(dir.file("nowhere/x.png"), fourPixels());
  EXPECT_THAT(
      [&] {
        for (int k = 0; k < 5; ++k)
          writer.submit(dir.file("g" + std::to_string(k) + ".png"), fourPixels());
        writer.finish();
      },
      ::testing::ThrowsMessage<render::RenderError>(HasSubstr("nowhere/x.png")));
}

TEST(FrameWriter, LoadsTheImageWriterBeforeTheFirstFrame) {
  // ctest runs each test in a process of its own; run with others, an earlier test may have
  // loaded the plugin already.
  if (render::imageWriterReady()) GTEST_SKIP() << "the image writer was loaded by an earlier test";
  render::FrameWriter writer({}, 1);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!render::imageWriterReady() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(render::imageWriterReady())
      << "nothing was submitted, yet the writer thread should load the plugin";
  EXPECT_TRUE(render::imageWriterInfo().error.empty()) << render::imageWriterInfo().error;
  writer.finish();
}

/// A 64x64 image of pseudo-random colours: its PNG does not compress to almost nothing.
render::Image noisyImage() {
  render::Image img;
  img.width = img.height = 64;
  img.rgba.resize(4 * 64 * 64);
  std::uint32_t state = 12345;
  for (float& v : img.rgba) {
    state = state * 1664525u + 1013904223u;
    v = static_cast<float>(state >> 8) / 16777216.0f;
  }
  return img;
}

// The PNG path used to ignore write and close errors (OIIO's PNG writer): a full disk gave a
// truncated PNG and success. A file-size limit in a child makes write() fail with EFBIG part way.
// PNG only here: OpenEXR's thread pool does not survive fork(); the EXR path is tested the same
// way in a fresh process (CliOutputs.RenderWriteFailuresExitOneAndLeaveNoFrame).
TEST(WriteImage, WriteErrorsAreReportedAndLeaveNoFile) {
  for (const char* ext : {".png"}) {
    SCOPED_TRACE(ext);
    test::ScratchDir dir;
    const render::Image img = noisyImage();
    const std::string ok = dir.file(std::string("ok") + ext);
    render::writeImage(ok, img, {});  // loads the plugin in this process before the fork
    const auto bytes = std::filesystem::file_size(ok);
    ASSERT_GT(bytes, 4000u);
    const std::string bad = dir.file(std::string("bad") + ext);
    const int code = test::runInChild([&] {
      const rlimit r{static_cast<rlim_t>(bytes / 2), static_cast<rlim_t>(bytes / 2)};
      if (::setrlimit(RLIMIT_FSIZE, &r) != 0) return 3;
      try {
        render::writeImage(bad, img, {});
      } catch (const render::RenderError& e) {
        const std::string m = e.what();
        return m.rfind(bad + ": cannot write: File too large", 0) == 0 ? 0 : 2;
      }
      return 1;
    });
    EXPECT_EQ(code, 0);
    EXPECT_EQ(dir.list(),
              std::vector<std::string>{std::string("ok") + ext});  // no bad file, no temporary
  }
}

TEST(WriteImage, FifosAndSymlinkTargetsAreWrittenThrough) {
  test::ScratchDir dir;
  const render::Image img = noisyImage();
  const std::string ok = dir.file("ok.png");
  render::writeImage(ok, img, {});
  const std::string expected = test::slurp(ok);

  std::filesystem::create_directories(dir.path() / "real");
  std::filesystem::create_symlink("real/target.png", dir.path() / "link.png");
  render::writeImage(dir.file("link.png"), img, {});
  EXPECT_TRUE(std::filesystem::is_symlink(dir.path() / "link.png"));
  EXPECT_EQ(test::slurp(dir.file("real/target.png")), expected);

  const std::string fifo = dir.file("pipe.png");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  test::FifoReader reader(fifo);
  render::writeImage(fifo, img, {});
  EXPECT_EQ(reader.finish(), expected);
  struct stat st {};
  ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_EQ(dir.list(), (std::vector<std::string>{"link.png", "ok.png", "pipe.png", "real"}));
}

}  // namespace
