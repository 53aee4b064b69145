// Pixels as the image files take them: 8-bit sRGB RGBA with unassociated alpha for PNG, float
// linear premultiplied RGBA for OpenEXR, composited over the background colour when there is
// one; the file format from the file name.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "render/io/pixel_buffer.h"
#include "render/renderer.h"

namespace dqpose::render {

enum class ImageFileFormat { kPng, kExr };

/// Format from the file name's extension (.png or .exr, any case); InputError otherwise.
ImageFileFormat imageFormatFromPath(const std::string& path);

struct OutputOptions {
  /// Colour behind the geometry, sRGB-encoded in [0, 1]; nullopt: transparent. With a colour the
  /// image is composited over it and every pixel is opaque (alpha 1); transparent: alpha is the
  /// geometry coverage.
  std::optional<Eigen::Vector3f> background_srgb;
  /// zlib level 0..9. With level 1 and no PNG row filter a 640x480 frame encodes ~3x faster
  /// than libpng's defaults (adaptive filters, level 6) for files ~50 % larger.
  int png_compression = 1;
};

/// 8-bit RGBA as written to PNG: sRGB-encoded, unassociated alpha (colour / coverage, alpha =
/// round(255 coverage)), or the composite over the background when there is one (alpha 255).
std::vector<std::uint8_t> encodeRgba8(const Image& image, const OutputOptions& options);
/// The same into `out` (resized; its storage is reused).
void encodeRgba8(const Image& image, const OutputOptions& options, std::vector<std::uint8_t>& out);

/// Float RGBA as written to EXR: linear, premultiplied; composited over the background if any
/// (then alpha 1).
std::vector<float> encodeRgbaFloat(const Image& image, const OutputOptions& options);

/// encodeRgba8 into raw storage of 4 * width * height bytes.
void encodeRgba8(const Image& image, const OutputOptions& options, std::uint8_t* out);

/// Pixels ready for the file: 8-bit sRGB RGBA (PNG) or float RGBA (EXR), as encodeRgba8 /
/// encodeRgbaFloat make them.
struct EncodedImage {
  ImageFileFormat format = ImageFileFormat::kPng;
  int width = 0;
  int height = 0;
  PixelBuffer rgba8;              ///< PNG
  std::vector<float> rgba_float;  ///< EXR
};

/// encodeRgba8 or encodeRgbaFloat into `out` (storage reused), by the format of `path`.
void encodeImage(const std::string& path, const Image& image, const OutputOptions& options,
                 EncodedImage& out);

}  // namespace dqpose::render
