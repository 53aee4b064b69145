#include "render/io/image_encoding.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>

#include "render/color.h"
#include "render/errors.h"

namespace dqpose::render {
namespace {

const SrgbQuantizer& quantizer() {
  static const SrgbQuantizer q;
  return q;
}

Eigen::Vector3f linearBackground(const OutputOptions& options) {
  if (!options.background_srgb) return Eigen::Vector3f::Zero();
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<float>(
        srgbToLinear(std::clamp(static_cast<double>((*options.background_srgb)[c]), 0.0, 1.0)));
  }
  return out;
}

}  // namespace

ImageFileFormat imageFormatFromPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".png") return ImageFileFormat::kPng;
  if (ext == ".exr") return ImageFileFormat::kExr;
  throw InputError(path + ": unsupported image format '" + ext + "' (use .png or .exr)");
}

std::vector<std::uint8_t> encodeRgba8(const Image& image, const OutputOptions& options) {
  std::vector<std::uint8_t> out;
  encodeRgba8(image, options, out);
  return out;
}

void encodeRgba8(const Image& image, const OutputOptions& options, std::vector<std::uint8_t>& out) {
  out.resize(4 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height));
  encodeRgba8(image, options, out.data());
}

void encodeRgba8(const Image& image, const OutputOptions& options, std::uint8_t* out_pixels) {
  const std::size_t n =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  const SrgbQuantizer& q = quantizer();
  const bool has_background = options.background_srgb.has_value();
  const Eigen::Vector3f bg = linearBackground(options);
  // Over a background colour every pixel is opaque; on the transparent default alpha is coverage.
  const std::uint8_t empty[4] = {has_background ? q(bg.x()) : std::uint8_t{0},
                                 has_background ? q(bg.y()) : std::uint8_t{0},
                                 has_background ? q(bg.z()) : std::uint8_t{0},
                                 has_background ? std::uint8_t{255} : std::uint8_t{0}};
  auto pixels = [&](std::size_t begin, std::size_t end) {
    const float* src = image.rgba.data() + 4 * begin;
    std::uint8_t* dst = out_pixels + 4 * begin;
    for (std::size_t i = begin; i < end; ++i, src += 4, dst += 4) {
      float a = src[3];
      if (!(a > 0.0f)) {  // most pixels: nothing there (NaN too)
        std::memcpy(dst, empty, 4);
        continue;
      }
      if (a > 1.0f) a = 1.0f;
      if (has_background) {
        const float k = 1.0f - a;
        dst[0] = q(src[0] + k * bg[0]);
        dst[1] = q(src[1] + k * bg[1]);
        dst[2] = q(src[2] + k * bg[2]);
        dst[3] = 255;
        continue;
      } else {
        const float inv = 1.0f / a;
        dst[0] = q(src[0] * inv);
        dst[1] = q(src[1] * inv);
        dst[2] = q(src[2] * inv);
      }
      dst[3] = static_cast<std::uint8_t>(a * 255.0f + 0.5f);
    }
  };
  constexpr std::size_t kChunk = 16384;  // pixels; a pure function of each pixel, any split works
  if (n <= kChunk) {
    pixels(0, n);
  } else {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n, kChunk),
        [&](const tbb::blocked_range<std::size_t>& r) { pixels(r.begin(), r.end()); });
  }
}

std::vector<float> encodeRgbaFloat(const Image& image, const OutputOptions& options) {
  std::vector<float> out = image.rgba;
  if (options.background_srgb) {
    const Eigen::Vector3f bg = linearBackground(options);
    for (std::size_t i = 0; i < out.size(); i += 4) {
      const float k = 1.0f - std::min(out[i + 3], 1.0f);
      for (int c = 0; c < 3; ++c) out[i + static_cast<std::size_t>(c)] += k * bg[c];
      out[i + 3] = 1.0f;
    }
  }
  return out;
}

void encodeImage(const std::string& path, const Image& image, const OutputOptions& options,
                 EncodedImage& out) {
  out.format = imageFormatFromPath(path);
  if (image.width < 1 || image.height < 1 ||
      image.rgba.size() !=
          4 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
    throw RenderError(path + ": image has no pixels");
  }
  out.width = image.width;
  out.height = image.height;
  if (out.format == ImageFileFormat::kPng) {
    out.rgba8.resize(4 * static_cast<std::size_t>(image.width) *
                     static_cast<std::size_t>(image.height));
    encodeRgba8(image, options, out.rgba8.data());
  } else {
    out.rgba_float = encodeRgbaFloat(image, options);
  }
}

}  // namespace dqpose::render
