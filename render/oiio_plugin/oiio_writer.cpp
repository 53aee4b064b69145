// The OpenImageIO writer plugin (see render/io/image_writer_plugin.h): the only translation unit
// of dqpose that calls OpenImageIO. Built as a module and loaded with dlopen.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "render/io/image_writer_plugin.h"

namespace {

int fail(char* error, size_t size, const std::string& message) {
  if (error && size > 0) std::snprintf(error, size, "%s", message.c_str());
  return 1;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int dqpose_write_image_v1(
    const DqposeWriteJob* job, char* error, size_t error_size) {
  try {
    if (!job || job->abi != DQPOSE_WRITER_ABI || !job->sink)
      return fail(error, error_size, "image writer ABI mismatch");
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
    // Encode into memory: OpenImageIO's PNG writer does not report failed writes or closes of a
    // real file (a full disk gave truncated PNGs and success); memory cannot fail that way, and
    // the caller writes the bytes with every call checked.
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    void* proxy = &memory;
    spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
    if (!out->open(job->path, spec) || !out->write_image(type, job->pixels) || !out->close()) {
      return fail(error, error_size, out->geterror());
    }
    if (job->sink(job->sink_context, encoded.data(), encoded.size()) != 0)
      return fail(error, error_size, "");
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
