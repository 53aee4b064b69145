// Output file names of a frame sequence: printf-style patterns, formatted by us.
#pragma once

#include <cstdint>
#include <string>

namespace dqpose::render {

/// A printf-style frame pattern with at most one integer conversion: %d, %i, %5d, %05d ...;
/// "%%" is a literal '%'. Formatted by us (the pattern never reaches printf).
class FramePattern {
 public:
  /// Throws InputError on any other conversion, on two conversions, or on widths above 32.
  explicit FramePattern(std::string pattern);

  std::string path(std::int64_t frame) const;
  bool hasFrameNumber() const { return has_number_; }
  const std::string& pattern() const { return pattern_; }

 private:
  std::string pattern_;
  std::string prefix_;
  std::string suffix_;
  int width_ = 0;
  bool zero_pad_ = false;
  bool has_number_ = false;
};

}  // namespace dqpose::render
