// sRGB transfer functions (IEC 61966-2-1) and the exact 8-bit quantizer used for PNG output.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace dqpose::render {

/// sRGB-encoded value in [0, 1] to linear: c / 12.92 below 0.04045, ((c + 0.055) / 1.055)^2.4
/// above.
inline double srgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

/// Linear value in [0, 1] to sRGB encoding: 12.92 v below 0.0031308, 1.055 v^(1/2.4) - 0.055 above.
inline double linearToSrgb(double v) {
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

/// Linear value to the nearest 8-bit sRGB code, exactly round(255 * linearToSrgb(clamp(v, 0, 1)))
/// (ties up) but without pow: the 255 linear values where the code changes are precomputed;
/// a table indexed by the top 11 mantissa bits and the exponent gives the code at the start of
/// the value's bucket, and one comparison with the next threshold finishes (a bucket is 2^-11
/// relative wide, narrower than the gap between two thresholds, so it holds at most one).
/// NaN and values below 2^-13 give 0, values >= 1 give 255.
class SrgbQuantizer {
 public:
  SrgbQuantizer() {
    for (int c = 0; c < 255; ++c) {
      // Code c+1 starts where the encoded value reaches (c + 0.5) / 255.
      thresholds_[static_cast<std::size_t>(c)] =
          static_cast<float>(srgbToLinear((c + 0.5) / 255.0));
    }
    thresholds_[255] = 2.0f;  // sentinel
    for (std::uint32_t b = 0; b < kBuckets; ++b) {
      float start;
      const std::uint32_t bits = kMinBits + (b << kShift);
      std::memcpy(&start, &bits, sizeof(start));
      table_[b] = search(start);
    }
  }

  std::uint8_t operator()(float v) const {
    if (!(v >= kMin)) return 0;  // also NaN
    if (v >= 1.0f) return 255;
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof(bits));
    const std::uint8_t code = table_[(bits - kMinBits) >> kShift];
    return static_cast<std::uint8_t>(code + (v >= thresholds_[code] ? 1 : 0));
  }

  /// The same result by a branchless binary search over the thresholds (the reference).
  std::uint8_t search(float v) const {
    unsigned idx = 0;
    for (unsigned step = 128; step >= 1; step >>= 1) {
      idx += (v >= thresholds_[idx + step - 1]) ? step : 0u;
    }
    return static_cast<std::uint8_t>(idx);
  }

 private:
  static constexpr float kMin = 0x1p-13f;                 // below: code 0 (code 1 starts at 1.5e-4)
  static constexpr std::uint32_t kMinBits = 0x39000000u;  // bit pattern of 2^-13
  static constexpr std::uint32_t kShift = 12;             // keep 11 of the 23 mantissa bits
  static constexpr std::uint32_t kBuckets = 13u << (23 - kShift);  // exponents 2^-13 .. 2^-1

  std::array<float, 256> thresholds_{};
  std::array<std::uint8_t, kBuckets> table_{};
};

}  // namespace dqpose::render
