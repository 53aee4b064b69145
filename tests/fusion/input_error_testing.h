// The message of the fusion::InputError that f() throws; a test failure (and "") when f throws
// nothing or another exception. Shared by the fusion tests of bad input.
#pragma once

#include <gtest/gtest.h>

#include <exception>
#include <string>

#include "fusion/io/pose_log.h"

namespace fusiontest {

template <typename F>
std::string inputErrorMessage(F&& f) {
  try {
    f();
  } catch (const fusion::InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no fusion::InputError was thrown";
  return {};
}

}  // namespace fusiontest
