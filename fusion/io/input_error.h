// InputError: the one exception for bad user input (a file's content, a flag's value), for
// every library of dqpose (render::InputError is this class too).
//
// It carries where the input came from: the path (or a flag name) and a 1-based line, when
// there is one. what() is the message ready for `dqpose: error: ...` (exit 1):
//   "PATH:LINE: message"  (path and line given)
//   "PATH: message"       (path only: missing file, no data rows, ...)
//   "message"             (the text already says where, e.g. "--rate: ...")
#pragma once

#include <stdexcept>
#include <string>

namespace dqpose::fusion {

/// Bad user input (file content, flags), with its source location when known.
class InputError : public std::runtime_error {
 public:
  /// A message that names its source itself; path() is empty and line() 0.
  explicit InputError(const std::string& message)
      : std::runtime_error(message), message_(message) {}
  /// "PATH: message".
  InputError(const std::string& path, const std::string& message)
      : std::runtime_error(path + ": " + message), path_(path), message_(message) {}
  /// "PATH:LINE: message" (line >= 1; a line of 0 or less gives "PATH: message").
  InputError(const std::string& path, int line, const std::string& message)
      : std::runtime_error(line > 0 ? path + ":" + std::to_string(line) + ": " + message
                                    : path + ": " + message),
        path_(path),
        line_(line > 0 ? line : 0),
        message_(message) {}

  /// The file (or flag) the input came from; empty when the message names it itself.
  const std::string& path() const { return path_; }
  /// 1-based line in path(), 0 when no line is to blame.
  int line() const { return line_; }
  /// The message without the location.
  const std::string& message() const { return message_; }

 private:
  std::string path_;
  int line_ = 0;
  std::string message_;
};

}  // namespace dqpose::fusion
