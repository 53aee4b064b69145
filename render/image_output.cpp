#include "render/image_output.h"

#include <dlfcn.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <cstdint>
#include <exception>
#include <mutex>
#include <new>
#include <string_view>
#include <system_error>
#include <utility>

#include "fusion/io/output_file.h"
#include "render/color.h"
#include "render/errors.h"
#include "render/image_writer_plugin.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace render {
namespace {

const SrgbQuantizer& quantizer() {
  static const SrgbQuantizer q;
  return q;
}

Eigen::Vector3f linearBackground(const OutputOptions& options) {
  if (!options.background_srgb) return Eigen::Vector3f::Zero();
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<float>(srgbToLinear(std::clamp(static_cast<double>((*options.background_srgb)[c]), 0.0, 1.0)));
  }
  return out;
}

/// The loaded writer plugin, or why it could not be loaded.
struct WriterPlugin {
  DqposeWriteImageFn write = nullptr;
  DqposeImageLibraryVersionFn library_version = nullptr;  ///< null for an older plugin
  std::string path;
  std::string error;
};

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
    if (std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
  };
  Dl_info info{};
  if (::dladdr(reinterpret_cast<const void*>(&codeFolders), &info) != 0 && info.dli_fname && *info.dli_fname) {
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
  if (const char* env = std::getenv("DQPOSE_OIIO_PLUGIN"); env && *env) candidates.emplace_back(env);
  for (const std::filesystem::path& folder : codeFolders()) {
    for (const char* relative : {".", DQPOSE_PLUGIN_FROM_LIBDIR, DQPOSE_PLUGIN_FROM_BINDIR}) {
      const std::string path = (folder / relative / kPluginName).lexically_normal().string();
      if (std::find(candidates.begin(), candidates.end(), path) == candidates.end()) candidates.push_back(path);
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
      plugin.library_version =
          reinterpret_cast<DqposeImageLibraryVersionFn>(::dlsym(handle, DQPOSE_IMAGE_LIBRARY_VERSION_SYMBOL));
      plugin.path = path;
      plugin.error.clear();
      return plugin;
    }
    plugin.error = path + ": no " DQPOSE_WRITE_IMAGE_SYMBOL;
  }
  if (plugin.error.empty()) {
    std::string looked;
    for (const std::string& path : candidates) looked += (looked.empty() ? "" : ", ") + path;
    plugin.error = std::string(kPluginName) + " not found (looked for " + looked + "; set DQPOSE_OIIO_PLUGIN to its path)";
  }
  return plugin;
}

std::atomic<bool> g_writer_ready{false};

const WriterPlugin& writerPlugin() {
  static std::once_flag once;
  static WriterPlugin plugin;
  std::call_once(once, [] {
    plugin = loadPlugin();
    g_writer_ready.store(true, std::memory_order_release);
  });
  return plugin;
}

}  // namespace

PixelBuffer::~PixelBuffer() { release(); }

PixelBuffer::PixelBuffer(PixelBuffer&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)),
      size_(std::exchange(other.size_, 0)),
      capacity_(std::exchange(other.capacity_, 0)),
      mapping_(std::exchange(other.mapping_, nullptr)),
      mapping_bytes_(std::exchange(other.mapping_bytes_, 0)) {}

PixelBuffer& PixelBuffer::operator=(PixelBuffer&& other) noexcept {
  if (this != &other) {
    release();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
    capacity_ = std::exchange(other.capacity_, 0);
    mapping_ = std::exchange(other.mapping_, nullptr);
    mapping_bytes_ = std::exchange(other.mapping_bytes_, 0);
  }
  return *this;
}

void PixelBuffer::release() {
  if (mapping_) {
    ::munmap(mapping_, mapping_bytes_);
  } else {
    ::operator delete(data_);
  }
  data_ = nullptr;
  mapping_ = nullptr;
  size_ = capacity_ = mapping_bytes_ = 0;
}

void PixelBuffer::resize(std::size_t bytes) {
  if (bytes <= capacity_) {
    size_ = bytes;
    return;
  }
  release();
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  if (bytes >= (std::size_t{1} << 20)) {
    // Whole huge pages, on a huge-page boundary inside a slightly larger mapping.
    const std::size_t capacity = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    const std::size_t length = capacity + kHugePage;
    void* map = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (map == MAP_FAILED) throw std::bad_alloc();
    const auto base = reinterpret_cast<std::uintptr_t>(map);
    const std::uintptr_t aligned = (base + kHugePage - 1) / kHugePage * kHugePage;
#ifdef MADV_HUGEPAGE
    ::madvise(reinterpret_cast<void*>(aligned), capacity, MADV_HUGEPAGE);  // a hint: fine if refused
#endif
    mapping_ = map;
    mapping_bytes_ = length;
    data_ = reinterpret_cast<std::uint8_t*>(aligned);
    capacity_ = capacity;
  } else {
    data_ = static_cast<std::uint8_t*>(::operator new(bytes));
    capacity_ = bytes;
  }
  size_ = bytes;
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

ImageFileFormat imageFormatFromPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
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
  const std::size_t n = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  const SrgbQuantizer& q = quantizer();
  const bool has_background = options.background_srgb.has_value();
  const Eigen::Vector3f bg = linearBackground(options);
  // Over a background colour every pixel is opaque; on the transparent default alpha is coverage.
  const std::uint8_t empty[4] = {has_background ? q(bg.x()) : std::uint8_t{0}, has_background ? q(bg.y()) : std::uint8_t{0},
                                 has_background ? q(bg.z()) : std::uint8_t{0}, has_background ? std::uint8_t{255} : std::uint8_t{0}};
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
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kChunk),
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

void encodeImage(const std::string& path, const Image& image, const OutputOptions& options, EncodedImage& out) {
  out.format = imageFormatFromPath(path);
  if (image.width < 1 || image.height < 1 ||
      image.rgba.size() != 4 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
    throw RenderError(path + ": image has no pixels");
  }
  out.width = image.width;
  out.height = image.height;
  if (out.format == ImageFileFormat::kPng) {
    out.rgba8.resize(4 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height));
    encodeRgba8(image, options, out.rgba8.data());
  } else {
    out.rgba_float = encodeRgbaFloat(image, options);
  }
}

void writeEncoded(const std::string& path, const EncodedImage& image, const OutputOptions& options) {
  const std::size_t values = 4 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  const bool png = image.format == ImageFileFormat::kPng;
  if (image.width < 1 || image.height < 1 || (png ? image.rgba8.size() : image.rgba_float.size()) != values) {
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

FramePattern::FramePattern(std::string pattern) : pattern_(std::move(pattern)) {
  std::string* part = &prefix_;
  for (std::size_t i = 0; i < pattern_.size(); ++i) {
    const char c = pattern_[i];
    if (c != '%') {
      part->push_back(c);
      continue;
    }
    if (i + 1 < pattern_.size() && pattern_[i + 1] == '%') {
      part->push_back('%');
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    bool zero = false;
    if (j < pattern_.size() && pattern_[j] == '0') {
      zero = true;
      ++j;
    }
    int width = 0;
    while (j < pattern_.size() && std::isdigit(static_cast<unsigned char>(pattern_[j]))) {
      width = width * 10 + (pattern_[j] - '0');
      if (width > 32) throw InputError("output pattern '" + pattern_ + "': field width above 32");
      ++j;
    }
    if (j >= pattern_.size() || (pattern_[j] != 'd' && pattern_[j] != 'i')) {
      throw InputError("output pattern '" + pattern_ + "': only %d-style conversions (%d, %04d ...) and %% are allowed");
    }
    if (has_number_) throw InputError("output pattern '" + pattern_ + "': more than one frame number");
    has_number_ = true;
    zero_pad_ = zero;
    width_ = width;
    part = &suffix_;
    i = j;
  }
  if (pattern_.empty()) throw InputError("output pattern is empty");
}

std::string FramePattern::path(std::int64_t frame) const {
  if (!has_number_) return prefix_;
  std::string digits = std::to_string(frame < 0 ? -frame : frame);
  const std::size_t sign = frame < 0 ? 1 : 0;
  std::string number;
  if (digits.size() + sign < static_cast<std::size_t>(width_)) {
    const std::size_t pad = static_cast<std::size_t>(width_) - digits.size() - sign;
    number = zero_pad_ ? std::string(sign ? "-" : "") + std::string(pad, '0') + digits
                       : std::string(pad, ' ') + (sign ? "-" : "") + digits;
  } else {
    number = (sign ? "-" : "") + digits;
  }
  return prefix_ + number + suffix_;
}

FrameWriter::FrameWriter(OutputOptions options, int threads, int queue_depth)
    : options_(std::move(options)),
      queue_depth_(static_cast<std::size_t>(std::max(queue_depth, 1))),
      thread_count_(static_cast<std::size_t>(std::max(threads, 1))) {
  for (std::size_t i = 0; i < thread_count_; ++i) threads_.emplace_back([this] { run(); });
}

FrameWriter::~FrameWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    queue_.clear();
  }
  changed_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void FrameWriter::writeOne(std::unique_lock<std::mutex>& lock) {
  auto job = std::move(queue_.front());
  queue_.pop_front();
  const bool skip = error_ != nullptr;
  ++busy_;
  lock.unlock();
  changed_.notify_all();
  std::exception_ptr failure;
  if (!skip) {
    try {
      writeEncoded(job.first, job.second, options_);
    } catch (...) {
      failure = std::current_exception();
    }
  }
  lock.lock();
  --busy_;
  if (failure && !error_) error_ = failure;
  if (free_.size() < queue_depth_ + thread_count_) free_.push_back(std::move(job.second));
  changed_.notify_all();
}

void FrameWriter::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stop_
    writeOne(lock);
  }
}

void FrameWriter::submit(std::string path, const Image& image) {
  EncodedImage encoded;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (error_) std::rethrow_exception(error_);
    if (!free_.empty()) {
      encoded = std::move(free_.back());
      free_.pop_back();
    }
  }
  encodeImage(path, image, options_, encoded);
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return queue_.size() < queue_depth_ || error_; });
  if (error_) std::rethrow_exception(error_);
  queue_.emplace_back(std::move(path), std::move(encoded));
  lock.unlock();
  changed_.notify_all();
}

void FrameWriter::finish() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!queue_.empty() && !error_) writeOne(lock);  // help with the backlog
  changed_.wait(lock, [this] { return (queue_.empty() && busy_ == 0) || error_; });
  if (error_) {
    queue_.clear();
    changed_.wait(lock, [this] { return busy_ == 0; });
    std::rethrow_exception(error_);
  }
}

}  // namespace render
