// Fuzzes the PNG/EXR output path (render::writeImage -> the OpenImageIO plugin -> OutputFile)
// with hostile image sizes and pixel values. Input: 1 byte format and options, int32 width,
// int32 height, then float RGBA samples (repeated to fill the image). Sizes are taken as given:
// zero, negative, huge, or not matching the pixel count (then only the given samples are
// passed). The write either succeeds, leaving exactly the file, or throws InputError /
// RenderError leaving nothing at all (no file, no temporary) in the scratch folder.
#include <cstring>
#include <filesystem>

#include "fuzz_support.h"
#include "render/errors.h"
#include "render/image_output.h"
#include "render/renderer.h"

using namespace dqpose;

using dqpose::fuzz::check;

namespace {

std::size_t entriesIn(const std::string& dir) {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++n;
  }
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 9) return 0;
  const std::uint8_t mode = data[0];
  std::int32_t width = 0, height = 0;
  std::memcpy(&width, data + 1, 4);
  std::memcpy(&height, data + 5, 4);
  const std::uint8_t* samples = data + 9;
  const std::size_t sample_count = (size - 9) / 4;

  render::Image image;
  image.width = width;
  image.height = height;
  // At most 2^18 pixels are made: beyond that (or for sizes that are not positive) the image
  // keeps only the given samples, so its size and its pixel count disagree.
  constexpr long long kMaxPixels = 1 << 18;
  const long long pixels = static_cast<long long>(width) * height;
  const bool consistent = (mode & 0x10) == 0 && width > 0 && height > 0 && pixels <= kMaxPixels;
  image.rgba.resize(consistent ? static_cast<std::size_t>(4 * pixels) : sample_count);
  for (std::size_t i = 0; i < image.rgba.size(); ++i) {
    if (sample_count == 0) break;
    std::memcpy(&image.rgba[i], samples + 4 * (i % sample_count), 4);
  }

  render::OutputOptions options;
  if (mode & 0x20) options.background_srgb = Eigen::Vector3f(0.2f, 0.4f, 0.6f);
  options.png_compression = (mode >> 6) * 3;  // 0, 3, 6, 9
  const std::string name = mode & 1 ? "frame.exr" : "frame.png";
  const std::string path = dqpose::fuzz::scratchDir() + "/" + name;
  try {
    render::writeImage(path, image, options);
  } catch (const render::InputError&) {
    check(entriesIn(dqpose::fuzz::scratchDir()) == 0, "a refused image left a file behind");
    return 0;
  } catch (const render::RenderError&) {
    check(entriesIn(dqpose::fuzz::scratchDir()) == 0, "a failed write left a file behind");
    return 0;
  }
  check(consistent || (width > 0 && height > 0 &&
                       image.rgba.size() ==
                           4 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height)),
        "an image whose size disagrees with its pixels was written");
  check(std::filesystem::file_size(path) > 0 && entriesIn(dqpose::fuzz::scratchDir()) == 1,
        "a written image is empty or left other files");
  dqpose::fuzz::removeScratch(name);
  return 0;
}
