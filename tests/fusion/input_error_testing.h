// The message of the fusion::InputError that f() throws; a test failure (and "") when f throws
// nothing; another exception propagates and fails the test. Shared by the fusion tests of bad
// input.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "fusion/io/pose_log.h"
#include "support/thrown_message.h"

namespace dqpose::test {

template <typename F>
std::string inputErrorMessage(F&& f) {
  std::string message = test::thrownMessage<fusion::InputError>(std::forward<F>(f));
  if (message.empty()) ADD_FAILURE() << "no fusion::InputError was thrown";
  return message;
}

}  // namespace dqpose::test
