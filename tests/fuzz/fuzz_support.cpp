#include "fuzz_support.h"

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace dqpose::fuzz {
namespace {

struct Scratch {
  std::string path;
  Scratch() {
    std::string templ = (std::filesystem::temp_directory_path() / "dqpose-fuzz-XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path = templ;
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

const std::string& scratchDir() {
  static const Scratch scratch;
  return scratch.path;
}

std::string writeScratch(const std::string& name, std::string_view bytes) {
  const std::string p = scratchDir() + "/" + name;
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error("cannot write " + p);
  return p;
}

void removeScratch(const std::string& name) {
  std::error_code ec;
  std::filesystem::remove(scratchDir() + "/" + name, ec);
}

}  // namespace dqpose::fuzz
