// Exceptions thrown by the render library.
//
// InputError: the user's input is wrong (a mesh or point file, a flag value); it is the one
// fusion::InputError of fusion/io/input_error.h (path, line, message; what() is
// "FILE:LINE: message" or "FILE: message", ready for `dqpose: error: ...`, exit 1).
// RenderError: the renderer itself failed (Embree device, image writer, disk full).
// Nothing here is thrown through an Embree callback: callbacks record, callers throw.
#pragma once

#include <stdexcept>

#include "fusion/io/input_error.h"

namespace dqpose::render {

/// Bad user input (a file or a flag): the one InputError, with path and line.
using InputError = fusion::InputError;

/// A failure of the rendering machinery (Embree, OpenImageIO, the file system).
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace dqpose::render
