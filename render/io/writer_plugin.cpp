#include "render/io/writer_plugin.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <system_error>
#include <vector>

namespace dqpose::render {
namespace {

// Where the plugin is, relative to a folder that holds dqpose code (CMake passes the install
// layout's relative paths; the defaults are those of the default layout).
#ifndef DQPOSE_PLUGIN_FROM_LIBDIR
#define DQPOSE_PLUGIN_FROM_LIBDIR "dqpose"
#endif
#ifndef DQPOSE_PLUGIN_FROM_BINDIR
#define DQPOSE_PLUGIN_FROM_BINDIR "../lib/dqpose"
#endif
constexpr const char* kPluginName = "libdqpose_oiio.so";

/// The folders that hold this code: the object it is in (libdqpose_render.so, or the program it
/// is linked into; dladdr) and the running executable (/proc/self/exe); no duplicates.
std::vector<std::filesystem::path> codeFolders() {
  std::vector<std::filesystem::path> folders;
  auto add = [&](const std::filesystem::path& file) {
    std::error_code ec;
    const std::filesystem::path folder = std::filesystem::weakly_canonical(file, ec).parent_path();
    if (ec || folder.empty()) return;
    if (std::find(folders.begin(), folders.end(), folder) == folders.end())
      folders.push_back(folder);
  };
  Dl_info info{};
  if (::dladdr(reinterpret_cast<const void*>(&codeFolders), &info) != 0 && info.dli_fname &&
      *info.dli_fname) {
    add(info.dli_fname);
  }
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) add(exe);
  return folders;
}

/// Candidate plugin files in search order: $DQPOSE_OIIO_PLUGIN, then in each code folder F:
/// F/libdqpose_oiio.so (the build tree: next to the executables), F/<libdir-relative>/ (an
/// installed libdqpose_render.so in <prefix>/lib), F/<bindir-relative>/ (an installed program
/// in <prefix>/bin). Never a path of the build tree compiled in: an installed copy must not
/// depend on the build folder still being there.
std::vector<std::string> pluginCandidates() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("DQPOSE_OIIO_PLUGIN"); env && *env)
    candidates.emplace_back(env);
  for (const std::filesystem::path& folder : codeFolders()) {
    for (const char* relative : {".", DQPOSE_PLUGIN_FROM_LIBDIR, DQPOSE_PLUGIN_FROM_BINDIR}) {
      const std::string path = (folder / relative / kPluginName).lexically_normal().string();
      if (std::find(candidates.begin(), candidates.end(), path) == candidates.end())
        candidates.push_back(path);
    }
  }
  return candidates;
}

WriterPlugin loadPlugin() {
  const std::vector<std::string> candidates = pluginCandidates();
  WriterPlugin plugin;
  for (const std::string& path : candidates) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) continue;
    // Lazy binding: ~10 % cheaper than RTLD_NOW for OpenImageIO's dependency tree.
    void* handle = ::dlopen(path.c_str(), RTLD_LAZY | RTLD_LOCAL);  // kept for the process' life
    if (!handle) {
      const char* why = ::dlerror();
      plugin.error = path + ": " + (why ? why : "dlopen failed");
      continue;
    }
    plugin.write = reinterpret_cast<DqposeWriteImageFn>(::dlsym(handle, DQPOSE_WRITE_IMAGE_SYMBOL));
    if (plugin.write) {
      plugin.library_version = reinterpret_cast<DqposeImageLibraryVersionFn>(
          ::dlsym(handle, DQPOSE_IMAGE_LIBRARY_VERSION_SYMBOL));
      plugin.path = path;
      plugin.error.clear();
      return plugin;
    }
    plugin.error = path + ": no " DQPOSE_WRITE_IMAGE_SYMBOL;
  }
  if (plugin.error.empty()) {
    std::string looked;
    for (const std::string& path : candidates) looked += (looked.empty() ? "" : ", ") + path;
    plugin.error = std::string(kPluginName) + " not found (looked for " + looked +
                   "; set DQPOSE_OIIO_PLUGIN to its path)";
  }
  return plugin;
}

std::atomic<bool> g_writer_ready{false};

}  // namespace

const WriterPlugin& writerPlugin() {
  static std::once_flag once;
  static WriterPlugin plugin;
  std::call_once(once, [] {
    plugin = loadPlugin();
    g_writer_ready.store(true, std::memory_order_release);
  });
  return plugin;
}

void preloadImageWriter() { writerPlugin(); }

bool imageWriterReady() { return g_writer_ready.load(std::memory_order_acquire); }

ImageWriterInfo imageWriterInfo() {
  const WriterPlugin& plugin = writerPlugin();
  ImageWriterInfo info;
  info.path = plugin.path;
  info.error = plugin.error;
  if (plugin.library_version) info.library_version = plugin.library_version();
  return info;
}

}  // namespace dqpose::render
