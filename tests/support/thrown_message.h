// The message of the exception of type E that f() throws, "" when f() throws nothing; an
// exception of another type propagates (and fails the test that called this). The one catcher
// behind the suites' message checks (test::inputErrorMessage, the CLI parser tests).
#pragma once

#include <string>
#include <utility>

namespace dqpose::test {

template <typename E, typename F>
std::string thrownMessage(F&& f) {
  try {
    std::forward<F>(f)();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

}  // namespace dqpose::test
