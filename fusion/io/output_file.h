// OutputFile: the one writer of output files in dqpose (-o, --report, rendered frames). It
// never replaces what a name stands for with something else, and never leaves a partial file
// under the final name. How a name is written depends on what it names (outputMode()):
//
//   nothing yet, or a regular file   temp + rename: the bytes go to a hidden temporary file in
//                                    the same folder (".NAME.tmp-PID-N", cut to fit NAME_MAX),
//                                    which is renamed onto NAME when complete; an existing
//                                    file's permission bits are kept.
//   a regular file with hard links   in place, staged: the bytes go to the temporary file
//   (st_nlink > 1)                   first; when complete, the space is reserved in the file
//                                    (posix_fallocate: a full disk fails before a byte of it
//                                    changes), the bytes are copied into it and it is cut to
//                                    size. Its other links see the new content (a rename
//                                    would leave them on the old file).
//   a FIFO or a character device     straight through (opened for writing, no temporary):
//                                    /dev/null stays /dev/null.
//   "-" where the caller allows it   straight through to standard output.
//   a symbolic link                  followed (chains too): its final target is written as
//                                    above, atomically in the target's folder; the link stays.
//   a directory, socket, block       refused (OutputError), nothing written.
//   device
//
// Every write, flush, close, copy and rename is checked; any failure throws OutputError
// "PATH: cannot write: REASON" and removes the temporary file (a stream already written to
// cannot be taken back). A temporary file is registered for removal if the process is
// interrupted (SIGINT, SIGTERM, SIGHUP; see temp_files.h). Durability: no fsync (a crash of
// the machine may lose the last file, never expose a partial one under its name).
#pragma once

#include <sys/stat.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace dqpose::fusion {

/// A file that could not be written (disk full, no permission, ...): "PATH: cannot write: ...".
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class OutputMode {
  kReplace,         ///< temp + rename (new name or regular file with one link)
  kInPlace,         ///< regular file with other hard links: staged, then copied in place
  kStreamThrough,   ///< FIFO or character device: written directly
  kStandardOutput,  ///< "-"
};

/// The mode for a target whose stat (following links) is `st`, or nullptr if it does not
/// exist. Pure: no file is touched. Throws OutputError naming `shown` for a directory, a
/// socket or a block device.
OutputMode outputMode(const struct stat* st, const std::string& shown);

/// The final target of `path`: symbolic links followed (relative targets against the link's
/// folder, at most 40 links) up to a name that is not a link (it need not exist).
/// Throws OutputError on a loop.
std::string resolveSymlinks(const std::string& path);

/// The hidden temporary name used for `target` in its folder: ".NAME.tmp-PID-N", the NAME part
/// cut (at a UTF-8 character boundary) so the whole stays within NAME_MAX (255 bytes).
std::string temporaryName(const std::string& target, unsigned serial);

class OutputFile {
 public:
  /// Opens `path` for writing now, so an unwritable output fails before any work: creates
  /// the temporary file, or opens the FIFO / device; "-" is standard output if allow_stdout
  /// (else a file named "-"). Throws OutputError.
  explicit OutputFile(const std::string& path, bool allow_stdout = false);
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&&) = delete;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  /// Without commit(): closes and removes the temporary file (the final name is untouched).
  ~OutputFile();

  /// Appends bytes (every write checked, EINTR and short writes handled). Throws OutputError.
  void write(std::string_view bytes);
  /// Closes the file (checked); nothing is visible under the final name yet. Throws OutputError.
  void close();
  /// close() if not done, then makes the bytes appear under the final name (rename, or the
  /// in-place copy). Throws OutputError (and the temporary file is removed).
  void commit();

  const std::string& path() const { return path_; }
  OutputMode mode() const { return mode_; }

 private:
  [[noreturn]] void fail(const char* what, int err);
  void discard() noexcept;
  void copyInPlace();

  std::string path_;    // as given (for messages)
  std::string target_;  // symlinks resolved
  std::string temp_;    // temporary file (kReplace, kInPlace)
  OutputMode mode_ = OutputMode::kReplace;
  int fd_ = -1;
  int temp_slot_ = -1;  // temp_files registration
  mode_t keep_mode_ = 0;
  bool keep_mode_set_ = false;
  bool closed_ = false;
  bool committed_ = false;
};

/// Checks now that `path` can be written, leaving no trace: the folder takes a new file (one
/// is created and removed again), a FIFO or device is writable (access, not opened), an
/// existing file can be opened for writing. Throws OutputError. For outputs written later
/// (a frame sequence) or by another step.
void probeOutput(const std::string& path, bool allow_stdout = false);

/// probeOutput for a file whose missing folders the caller will make (render makes its output
/// folder): where the folder does not exist yet, the nearest existing folder above it must take
/// a new entry instead (one is created and removed; no folder is made here). Throws OutputError
/// (also when that nearest existing entry is not a folder).
void probeOutputMakingFolders(const std::string& path);

/// Writes `bytes` to `path` through OutputFile (write + commit). Throws OutputError.
void writeOutputFile(const std::string& path, std::string_view bytes, bool allow_stdout = false);

}  // namespace dqpose::fusion
