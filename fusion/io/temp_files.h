// Temporary files removed when the process is interrupted.
//
// OutputFile registers each hidden temporary file it creates; on SIGINT, SIGTERM or SIGHUP a
// handler unlinks every registered file (only unlink: async-signal-safe) and then lets the
// signal take its default effect (the process ends as it would have). The handlers are
// installed on the first registration, and only over the default disposition (a program that
// set its own keeps it). SIGXFSZ is ignored from then on too (when it was at its default), so a
// file-size limit (ulimit -f) makes the write fail with EFBIG, which is reported with the file
// name, instead of killing the process with the temporary file left behind.
#pragma once

#include <string>

namespace dqpose::fusion {

/// Installs the handlers described above (once; thread-safe). Called by registerTempFile, and
/// by OutputFile for every output (also standard output and FIFOs, for SIGXFSZ).
void installTempFileHandlers() noexcept;

/// Registers `path` for removal on SIGINT / SIGTERM / SIGHUP. Returns the slot to pass to
/// unregisterTempFile(), or -1 when not registered (the table of 64 slots is full, or the path
/// is longer than PATH_MAX); the file is then still removed by its owner on any normal exit.
int registerTempFile(const std::string& path) noexcept;

/// Forgets a registration (the file was renamed or removed). slot -1 is ignored.
void unregisterTempFile(int slot) noexcept;

}  // namespace dqpose::fusion
