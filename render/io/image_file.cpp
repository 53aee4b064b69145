#include "render/io/image_file.h"

#include <algorithm>
#include <exception>
#include <string_view>

#include "fusion/io/output_file.h"
#include "render/errors.h"
#include "render/io/writer_plugin.h"

namespace dqpose::render {

void writeEncoded(const std::string& path, const EncodedImage& image,
                  const OutputOptions& options) {
  const std::size_t values =
      4 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  const bool png = image.format == ImageFileFormat::kPng;
  if (image.width < 1 || image.height < 1 ||
      (png ? image.rgba8.size() : image.rgba_float.size()) != values) {
    throw RenderError(path + ": image has no pixels");
  }
  const WriterPlugin& plugin = writerPlugin();
  if (!plugin.write) throw RenderError(path + ": cannot write: no image writer: " + plugin.error);
  try {
    fusion::OutputFile file(path);  // every write, the close and the rename checked
    struct Sink {
      fusion::OutputFile* file;
      std::exception_ptr error;
      static int write(void* context, const void* bytes, std::size_t size) {
        auto* sink = static_cast<Sink*>(context);
        try {
          sink->file->write(std::string_view(static_cast<const char*>(bytes), size));
          return 0;
        } catch (...) {
          sink->error = std::current_exception();
          return 1;
        }
      }
    } sink{&file, nullptr};
    DqposeWriteJob job{};
    job.abi = DQPOSE_WRITER_ABI;
    job.path = path.c_str();
    job.sink = &Sink::write;
    job.sink_context = &sink;
    job.width = image.width;
    job.height = image.height;
    job.channels = 4;
    if (png) {
      job.format = "png";
      job.pixels = image.rgba8.data();
      job.unassociated_alpha = 1;  // we hand over unassociated values: OIIO must not divide
      job.color_space = "sRGB";
      job.png_compression = std::clamp(options.png_compression, 0, 9);
      job.png_filter = 0x08;  // PNG_FILTER_NONE: libpng's adaptive filtering doubles the time
    } else {
      job.format = "openexr";
      job.is_float = 1;
      job.pixels = image.rgba_float.data();
      job.color_space = "Linear";
      job.compression = "zip";
      job.date_time = kReproducibleDateTime;  // else OpenEXR files differ run to run
    }
    char error[1024] = {0};
    if (plugin.write(&job, error, sizeof(error)) != 0) {
      if (sink.error) std::rethrow_exception(sink.error);
      throw RenderError(path + ": cannot write: " + error);
    }
    file.commit();
  } catch (const fusion::OutputError& e) {
    throw RenderError(e.what());
  }
}

void writeImage(const std::string& path, const Image& image, const OutputOptions& options) {
  thread_local EncodedImage encoded;  // storage reused by this thread's next frame
  encodeImage(path, image, options, encoded);
  writeEncoded(path, encoded, options);
}

}  // namespace dqpose::render
