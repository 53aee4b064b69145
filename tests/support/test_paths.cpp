#include "support/test_paths.h"

namespace dqpose::test {

const std::string& sourceDir() {
  static const std::string s = DQPOSE_SOURCE_DIR;
  return s;
}
const std::string& testDataDir() {
  static const std::string s = DQPOSE_TEST_DATA_DIR;
  return s;
}
const std::string& sharedDir() {
  static const std::string s = DQPOSE_SHARED_DIR;
  return s;
}
const std::string& dqposeBinary() {
  static const std::string s = DQPOSE_BINARY;
  return s;
}

}  // namespace dqpose::test
