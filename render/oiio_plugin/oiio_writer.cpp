// The OpenImageIO writer plugin (see render/image_writer_plugin.h): the only translation unit
// of dqpose that calls OpenImageIO. Built as a module and loaded with dlopen.
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "render/image_writer_plugin.h"

namespace {

int fail(char* error, size_t size, const std::string& message) {
  if (error && size > 0) std::snprintf(error, size, "%s", message.c_str());
  return 1;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int dqpose_write_image_v1(const DqposeWriteJob* job, char* error,
                                                                            size_t error_size) {
  try {
    if (!job || job->abi != DQPOSE_WRITER_ABI) return fail(error, error_size, "image writer ABI mismatch");
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(job->format);
    if (!out) return fail(error, error_size, OIIO::geterror());
    const OIIO::TypeDesc type = job->is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(job->width, job->height, job->channels, type);
    if (job->unassociated_alpha) spec.attribute("oiio:UnassociatedAlpha", 1);
    if (job->color_space) spec.attribute("oiio:ColorSpace", job->color_space);
    if (std::string(job->format) == "png") {
      spec.attribute("png:compressionLevel", job->png_compression);
      if (job->png_filter) spec.attribute("png:filter", job->png_filter);
    }
    if (job->compression) spec.attribute("compression", job->compression);
    if (job->date_time) spec.attribute("DateTime", job->date_time);
    if (!out->open(job->path, spec) || !out->write_image(type, job->pixels) || !out->close()) {
      return fail(error, error_size, out->geterror());
    }
    return 0;
  } catch (const std::exception& e) {
    return fail(error, error_size, e.what());
  } catch (...) {
    return fail(error, error_size, "unknown error in the image writer");
  }
}

extern "C" __attribute__((visibility("default"))) int dqpose_image_library_version_v1(void) {
  return OIIO::openimageio_version();
}
