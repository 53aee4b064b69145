#include "render/png_encoder.h"

#include <png.h>

#include <algorithm>
#include <cstddef>

#include "render/errors.h"

namespace render {
namespace {

struct PngContext {
  std::vector<unsigned char>* out;
  std::string error;
};

void appendBytes(png_structp png, png_bytep data, png_size_t size) {
  auto* context = static_cast<PngContext*>(png_get_io_ptr(png));
  context->out->insert(context->out->end(), data, data + size);
}

void flushNothing(png_structp) {}

[[noreturn]] void onError(png_structp png, png_const_charp message) {
  auto* context = static_cast<PngContext*>(png_get_error_ptr(png));
  context->error = message ? message : "libpng error";
  png_longjmp(png, 1);
}

void onWarning(png_structp, png_const_charp) {}

}  // namespace

void encodePng(const std::string& path, const std::uint8_t* rgba, int width, int height, int level,
               std::vector<unsigned char>& out) {
  out.clear();
  PngContext context{&out, {}};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &context, &onError, &onWarning);
  if (!png) throw RenderError(path + ": cannot encode: libpng could not start");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw RenderError(path + ": cannot encode: libpng could not start");
  }
  // libpng reports errors by longjmp to here; nothing below owns a C++ object across it.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw RenderError(path + ": cannot encode: " + context.error);
  }
  png_set_write_fn(png, &context, &appendBytes, &flushNothing);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB_ALPHA,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_set_compression_level(png, std::clamp(level, 0, 9));
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  png_write_info(png, info);
  const std::size_t stride = 4 * static_cast<std::size_t>(width);
  for (int y = 0; y < height; ++y) {
    png_write_row(png, rgba + static_cast<std::size_t>(y) * stride);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

}  // namespace render
