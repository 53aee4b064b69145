// Where the tests find their fixtures and the binary under test. The absolute paths are
// compiled into one translation unit (test_paths.cpp) only, so every other test object is the
// same for any checkout and a shared compiler cache (ccache with base_dir) can reuse it.
#pragma once

#include <string>

namespace dqpose::test {

const std::string& sourceDir();     ///< the project's root
const std::string& testDataDir();   ///< tests/data
const std::string& sharedDir();     ///< ../shared next to the project (may not exist)
const std::string& dqposeBinary();  ///< build/bin/dqpose

}  // namespace dqpose::test
