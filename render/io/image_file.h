// Writing one image file through the OpenImageIO plugin: encoded in memory by the plugin and
// written through fusion::OutputFile (fusion/io/output_file.h): temp + rename, every write,
// close and rename checked, so no partial file is ever visible; a FIFO or a symlink's target is
// written as that file describes. Files are byte-reproducible (the EXR DateTime attribute is
// fixed).
#pragma once

#include <string>

#include "render/io/image_encoding.h"
#include "render/renderer.h"

namespace dqpose::render {

/// The fixed EXR DateTime written to every file.
inline constexpr const char* kReproducibleDateTime = "2000:01:01 00:00:00";

/// Writes `image` to `path` (format from the extension) through fusion::OutputFile. Throws
/// InputError on an unknown extension, RenderError "PATH: cannot write: REASON" on any I/O
/// failure (no file is left under `path`, no temporary file either).
void writeImage(const std::string& path, const Image& image, const OutputOptions& options);

/// Writes encoded pixels to `path` through fusion::OutputFile (RenderError, as writeImage).
void writeEncoded(const std::string& path, const EncodedImage& image, const OutputOptions& options);

}  // namespace dqpose::render
