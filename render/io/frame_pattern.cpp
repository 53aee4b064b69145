#include "render/io/frame_pattern.h"

#include <cctype>
#include <utility>

#include "render/errors.h"

namespace dqpose::render {

FramePattern::FramePattern(std::string pattern) : pattern_(std::move(pattern)) {
  std::string* part = &prefix_;
  for (std::size_t i = 0; i < pattern_.size(); ++i) {
    const char c = pattern_[i];
    if (c != '%') {
      part->push_back(c);
      continue;
    }
    if (i + 1 < pattern_.size() && pattern_[i + 1] == '%') {
      part->push_back('%');
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    bool zero = false;
    if (j < pattern_.size() && pattern_[j] == '0') {
      zero = true;
      ++j;
    }
    int width = 0;
    while (j < pattern_.size() && std::isdigit(static_cast<unsigned char>(pattern_[j]))) {
      width = width * 10 + (pattern_[j] - '0');
      if (width > 32) throw InputError("output pattern '" + pattern_ + "': field width above 32");
      ++j;
    }
    if (j >= pattern_.size() || (pattern_[j] != 'd' && pattern_[j] != 'i')) {
      throw InputError("output pattern '" + pattern_ +
                       "': only %d-style conversions (%d, %04d ...) and %% are allowed");
    }
    if (has_number_)
      throw InputError("output pattern '" + pattern_ + "': more than one frame number");
    has_number_ = true;
    zero_pad_ = zero;
    width_ = width;
    part = &suffix_;
    i = j;
  }
  if (pattern_.empty()) throw InputError("output pattern is empty");
}

std::string FramePattern::path(std::int64_t frame) const {
  if (!has_number_) return prefix_;
  std::string digits = std::to_string(frame < 0 ? -frame : frame);
  const std::size_t sign = frame < 0 ? 1 : 0;
  std::string number;
  if (digits.size() + sign < static_cast<std::size_t>(width_)) {
    const std::size_t pad = static_cast<std::size_t>(width_) - digits.size() - sign;
    number = zero_pad_ ? std::string(sign ? "-" : "") + std::string(pad, '0') + digits
                       : std::string(pad, ' ') + (sign ? "-" : "") + digits;
  } else {
    number = (sign ? "-" : "") + digits;
  }
  return prefix_ + number + suffix_;
}

}  // namespace dqpose::render
