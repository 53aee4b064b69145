// Writing frames through OpenImageIO: PNG 8-bit RGBA (sRGB, unassociated alpha) or OpenEXR
// float RGBA (linear, premultiplied), encoded in memory by the plugin and written through
// fusion::OutputFile (fusion/io/output_file.h): temp + rename, every write, close and rename
// checked, so no partial file is ever visible; a FIFO or a symlink's target is written as that
// file describes. Files are byte-reproducible (the EXR DateTime attribute is fixed).
#pragma once

#include <Eigen/Core>

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "render/renderer.h"

namespace render {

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

/// The fixed EXR DateTime written to every file.
inline constexpr const char* kReproducibleDateTime = "2000:01:01 00:00:00";

/// 8-bit RGBA as written to PNG: sRGB-encoded, unassociated alpha (colour / coverage, alpha =
/// round(255 coverage)), or the composite over the background when there is one (alpha 255).
std::vector<std::uint8_t> encodeRgba8(const Image& image, const OutputOptions& options);
/// The same into `out` (resized; its storage is reused).
void encodeRgba8(const Image& image, const OutputOptions& options, std::vector<std::uint8_t>& out);

/// Float RGBA as written to EXR: linear, premultiplied; composited over the background if any
/// (then alpha 1).
std::vector<float> encodeRgbaFloat(const Image& image, const OutputOptions& options);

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

/// Writes `image` to `path` (format from the extension) through fusion::OutputFile. Throws
/// InputError on an unknown extension, RenderError "PATH: cannot write: REASON" on any I/O
/// failure (no file is left under `path`, no temporary file either).
void writeImage(const std::string& path, const Image& image, const OutputOptions& options);

/// A printf-style frame pattern with at most one integer conversion: %d, %i, %5d, %05d ...;
/// "%%" is a literal '%'. Formatted by us (the pattern never reaches printf).
class FramePattern {
 public:
  /// Throws InputError on any other conversion, on two conversions, or on widths above 32.
  explicit FramePattern(std::string pattern);

  std::string path(std::int64_t frame) const;
  bool hasFrameNumber() const { return has_number_; }
  const std::string& pattern() const { return pattern_; }

 private:
  std::string pattern_;
  std::string prefix_;
  std::string suffix_;
  int width_ = 0;
  bool zero_pad_ = false;
  bool has_number_ = false;
};

/// Uninitialised byte storage for frames waiting to be written, reused from frame to frame.
/// Blocks of 1 MiB and more are mapped directly, with transparent huge pages requested: a
/// sequence can queue dozens of encoded frames while the writer starts, and faulting them in
/// 4 KiB pages after zero-filling them (what std::vector::resize does) cost ~15 % of a
/// 640x480 run's CPU time.
class PixelBuffer {
 public:
  PixelBuffer() = default;
  ~PixelBuffer();
  PixelBuffer(PixelBuffer&& other) noexcept;
  PixelBuffer& operator=(PixelBuffer&& other) noexcept;
  PixelBuffer(const PixelBuffer&) = delete;
  PixelBuffer& operator=(const PixelBuffer&) = delete;

  /// Makes size() == bytes; the contents are unspecified (not kept when the storage grows).
  /// Throws std::bad_alloc.
  void resize(std::size_t bytes);
  std::size_t size() const { return size_; }
  std::uint8_t* data() { return data_; }
  const std::uint8_t* data() const { return data_; }

 private:
  void release();
  std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
  void* mapping_ = nullptr;  // mmap'ed region (large blocks), else data_ is from operator new
  std::size_t mapping_bytes_ = 0;
};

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
void encodeImage(const std::string& path, const Image& image, const OutputOptions& options, EncodedImage& out);

/// Writes encoded pixels to `path` through fusion::OutputFile (RenderError, as writeImage).
void writeEncoded(const std::string& path, const EncodedImage& image, const OutputOptions& options);

/// Writes frames on background threads while the caller renders the next ones. submit()
/// converts the frame to the file's pixel format on the calling thread (cheap, and the caller
/// keeps its float image) and queues it; it blocks while `queue_depth` frames are waiting.
/// The first write error is rethrown by the next submit() or by finish(); after an error,
/// queued frames are dropped, not written. Destroying the writer without finish() drops the
/// frames not yet started.
class FrameWriter {
 public:
  explicit FrameWriter(OutputOptions options, int threads = 1, int queue_depth = 2);
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  void submit(std::string path, const Image& image);
  /// Writes what is still queued on the calling thread too, waits until everything submitted
  /// is written; rethrows the first error.
  void finish();

 private:
  void run();
  /// Pops and writes one queued frame (lock held on entry and exit, released while writing).
  void writeOne(std::unique_lock<std::mutex>& lock);

  OutputOptions options_;
  std::size_t queue_depth_;
  std::size_t thread_count_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::pair<std::string, EncodedImage>> queue_;
  std::vector<EncodedImage> free_;  // buffers of written frames, for the next ones
  std::exception_ptr error_;
  int busy_ = 0;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace render
