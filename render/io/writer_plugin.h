// Loading the OpenImageIO writer plugin (libdqpose_oiio.so, its C interface in
// image_writer_plugin.h) with dlopen on first use: found through $DQPOSE_OIIO_PLUGIN, next to
// the code (the build tree), or relative to an installed library or program.
#pragma once

#include <string>

#include "render/io/image_writer_plugin.h"

namespace dqpose::render {

/// Loads the OpenImageIO writer plugin (libdqpose_oiio.so, see image_writer_plugin.h) now
/// instead of at the first write; thread-safe, loads once (~0.3 s of one core). While it loads,
/// glibc's loader lock is held: other threads that create threads, dlopen or throw wait.
void preloadImageWriter();

/// True once the writer plugin is loaded (or failed to load); never blocks.
bool imageWriterReady();

/// The writer plugin as loaded (loading it now if it is not yet, see preloadImageWriter): the
/// file it came from and the OpenImageIO version it runs with, or why it could not be loaded
/// (`error`; then path is empty).
struct ImageWriterInfo {
  std::string path;
  int library_version = 0;  ///< 10000 major + 100 minor + patch (20407: 2.4.7); 0: not known
  std::string error;
};
ImageWriterInfo imageWriterInfo();

/// The loaded writer plugin, or why it could not be loaded.
struct WriterPlugin {
  DqposeWriteImageFn write = nullptr;
  DqposeImageLibraryVersionFn library_version = nullptr;  ///< null for an older plugin
  std::string path;
  std::string error;
};

/// The plugin, loaded on the first call (thread-safe, once; see preloadImageWriter).
const WriterPlugin& writerPlugin();

}  // namespace dqpose::render
