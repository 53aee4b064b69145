// Fast, strict text scanning for the log readers: the whole file in memory, lines by
// memchr, fields split in place (string_view, no copies), numbers by std::from_chars and an
// exact digit-by-digit seconds -> nanoseconds conversion. No iostream, no locale.
//
// The small hot functions are inline here so the readers' row loops can inline them.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

namespace dqpose::fusion::text {

/// The bytes of a whole file (not NUL-terminated). Large buffers are anonymous mappings
/// advised for transparent huge pages: on VMs a 4 KiB page fault can cost ~15 us, which
/// made first-touching a 90 MB buffer 20x slower than parsing it.
class FileBuffer {
 public:
  FileBuffer() = default;
  /// Room for `capacity` bytes, size 0.
  explicit FileBuffer(std::size_t capacity);
  FileBuffer(FileBuffer&& other) noexcept { swap(other); }
  FileBuffer& operator=(FileBuffer&& other) noexcept {
    FileBuffer(std::move(other)).swap(*this);
    return *this;
  }
  FileBuffer(const FileBuffer&) = delete;
  FileBuffer& operator=(const FileBuffer&) = delete;
  ~FileBuffer();

  char* data() { return data_; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  void setSize(std::size_t size) { size_ = size; }
  std::string_view view() const { return {data_, size_}; }

 private:
  void swap(FileBuffer& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    std::swap(capacity_, o.capacity_);
    std::swap(mapped_, o.mapped_);
  }
  char* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
  bool mapped_ = false;
};

/// Hints the kernel to back the (not yet touched) memory [data, data + bytes) with
/// transparent huge pages (Linux madvise, only the 2 MiB-aligned interior, only above
/// 4 MiB; a no-op elsewhere). Used on the reserved storage of large row vectors, whose
/// first-touch page faults otherwise cost as much as the parsing on virtual machines.
void adviseHugePages(const void* data, std::size_t bytes);

/// reserve(n) and adviseHugePages() on the new storage.
template <typename Vector>
void reserveRows(Vector& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(typename Vector::value_type));
}

/// Reads a whole file (regular file, pipe or device). Throws InputError
/// "PATH: cannot open: REASON" / "PATH: is a directory" / "PATH: cannot read: REASON" /
/// "PATH: out of memory while reading it".
FileBuffer readFile(const std::string& path);

/// Lines of a text split at '\n'; a trailing '\r' is dropped; numbers are 1-based.
/// A UTF-8 byte-order mark at the start of the text is skipped.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : rest_(text) {
    if (rest_.substr(0, 3) == "\xEF\xBB\xBF") rest_.remove_prefix(3);
  }

  /// The next line (without its terminator); false when the text is exhausted.
  bool next(std::string_view& line) {
    if (done_) return false;
    const void* nl = std::memchr(rest_.data(), '\n', rest_.size());
    std::size_t len;
    if (nl != nullptr) {
      len = static_cast<std::size_t>(static_cast<const char*>(nl) - rest_.data());
      line = rest_.substr(0, len);
      rest_.remove_prefix(len + 1);
    } else {
      if (rest_.empty()) {
        done_ = true;
        return false;
      }
      line = rest_;
      rest_ = {};
      done_ = true;
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++number_;
    return true;
  }
  /// 1-based number of the line last returned by next().
  int number() const { return number_; }

 private:
  std::string_view rest_;
  int number_ = 0;
  bool done_ = false;
};

/// ' ', '\t', '\r', '\v', '\f' (one compare and a bit test).
inline bool isBlank(char c) {
  constexpr std::uint64_t kBlanks =
      (1ull << ' ') | (1ull << '\t') | (1ull << '\r') | (1ull << '\v') | (1ull << '\f');
  const auto u = static_cast<unsigned char>(c);
  return u <= ' ' && ((kBlanks >> u) & 1u) != 0;
}
inline bool isDigit(char c) { return static_cast<unsigned char>(c - '0') < 10; }

/// s without leading and trailing blanks.
inline std::string_view trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && isBlank(s[b])) ++b;
  while (e > b && isBlank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

/// The data part of a line: trimmed; empty for blank lines and `#` comment lines.
inline std::string_view dataPart(std::string_view line) {
  const std::string_view s = trim(line);
  if (!s.empty() && s.front() == '#') return {};
  return s;
}

/// Splits s at runs of blanks. Stores at most max_fields fields; returns how many there are.
inline std::size_t splitBlanks(std::string_view s, std::string_view* fields,
                               std::size_t max_fields) {
  std::size_t n = 0;
  const char* p = s.data();
  const char* const end = p + s.size();
  while (true) {
    while (p < end && isBlank(*p)) ++p;
    if (p == end) return n;
    const char* b = p;
    while (p < end && !isBlank(*p)) ++p;
    if (n < max_fields) fields[n] = std::string_view(b, static_cast<std::size_t>(p - b));
    ++n;
  }
}

/// Splits s at commas, each field trimmed of blanks ("1, 2" -> "1", "2"; "1,,2" has an
/// empty middle field). Stores at most max_fields fields; returns how many there are.
inline std::size_t splitCommas(std::string_view s, std::string_view* fields,
                               std::size_t max_fields) {
  std::size_t n = 0;
  const char* p = s.data();
  const char* const end = p + s.size();
  while (true) {
    const char* b = p;
    while (p < end && *p != ',') ++p;
    if (n < max_fields) fields[n] = trim(std::string_view(b, static_cast<std::size_t>(p - b)));
    ++n;
    if (p == end) return n;
    ++p;  // the comma
  }
}

enum class NumberStatus { kOk, kNotNumber, kNotFinite, kOutOfRange, kNotInteger };

/// "not a number", "not finite", "out of range", "not an integer".
const char* describe(NumberStatus status);

/// True for nan, inf, infinity (any case, optional sign, nan(...) payloads).
inline bool isNonFiniteWord(std::string_view s) {
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) s.remove_prefix(1);
  auto iequal = [](std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if ((a[i] | 0x20) != b[i]) return false;
    }
    return true;
  };
  if (s.size() >= 3 && iequal(s.substr(0, 3), "nan")) return s.size() == 3 || s[3] == '(';
  return iequal(s, "inf") || iequal(s, "infinity");
}

/// Decimal text -> double (std::from_chars, correctly rounded). An optional leading '+'
/// is accepted. NaN/Inf -> kNotFinite; beyond the double range -> kOutOfRange.
inline NumberStatus parseDouble(std::string_view s, double& value) {
  const char* p = s.data();
  const char* const end = p + s.size();
  if (p < end && *p == '+' && p + 1 < end && (isDigit(p[1]) || p[1] == '.')) ++p;
  const std::from_chars_result r = std::from_chars(p, end, value);
  if (r.ec == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  if (r.ec != std::errc() || r.ptr != end) {
    return isNonFiniteWord(s) ? NumberStatus::kNotFinite : NumberStatus::kNotNumber;
  }
  if (!std::isfinite(value)) return NumberStatus::kNotFinite;
  return NumberStatus::kOk;
}

/// Decimal integer text -> int64 (optional sign). "1.5", "1e3" -> kNotInteger.
inline NumberStatus parseInt64(std::string_view s, std::int64_t& value) {
  const char* p = s.data();
  const char* const end = p + s.size();
  if (p < end && *p == '+' && p + 1 < end && isDigit(p[1])) ++p;
  const std::from_chars_result r = std::from_chars(p, end, value, 10);
  if (r.ec == std::errc() && r.ptr == end) return NumberStatus::kOk;
  if (r.ec == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  double d;
  const NumberStatus as_double = parseDouble(s, d);
  if (as_double == NumberStatus::kOk) return NumberStatus::kNotInteger;
  return as_double;
}

/// Decimal seconds -> int64 nanoseconds, exactly, digit by digit (no floating point).
/// Grammar: [+-] digits [. digits] [(e|E) [+-] digits], at least one mantissa digit
/// ("5", "5.", ".5", "1.5e-3", "1e9"). Digits below 1 ns are rounded to the nearest ns,
/// halves away from zero (the first dropped digit decides: >= 5 rounds the magnitude up).
/// |t| >= 2^63 ns -> kOutOfRange; nan/inf -> kNotFinite.
inline NumberStatus parseSecondsToNs(std::string_view s, std::int64_t& t_ns) {
  const char* p = s.data();
  const char* const end = p + s.size();
  bool negative = false;
  if (p < end && (*p == '-' || *p == '+')) {
    negative = *p == '-';
    ++p;
  }
  const char* const int_begin = p;
  while (p < end && isDigit(*p)) ++p;
  const char* const int_end = p;
  const char* frac_begin = p;
  const char* frac_end = p;
  if (p < end && *p == '.') {
    frac_begin = ++p;
    while (p < end && isDigit(*p)) ++p;
    frac_end = p;
  }
  const long n_int = int_end - int_begin;
  const long n_frac = frac_end - frac_begin;
  if (n_int + n_frac == 0)
    return isNonFiniteWord(s) ? NumberStatus::kNotFinite : NumberStatus::kNotNumber;
  long exponent = 0;
  if (p < end && (*p == 'e' || *p == 'E')) {
    ++p;
    bool exp_negative = false;
    if (p < end && (*p == '-' || *p == '+')) {
      exp_negative = *p == '-';
      ++p;
    }
    if (p == end || !isDigit(*p)) return NumberStatus::kNotNumber;
    while (p < end && isDigit(*p)) {
      if (exponent < 1000000) exponent = exponent * 10 + (*p - '0');
      ++p;
    }
    if (exp_negative) exponent = -exponent;
  }
  if (p != end) return NumberStatus::kNotNumber;

  // The mantissa digits D (integer digits then fraction digits) mean D * 10^(exponent -
  // n_frac) s; the first `keep` of them form the integer number of nanoseconds.
  const long total = n_int + n_frac;
  const long keep = n_int + exponent + 9;
  auto digit = [&](long k) { return k < n_int ? int_begin[k] - '0' : frac_begin[k - n_int] - '0'; };
  const std::uint64_t limit = negative ? (std::uint64_t{1} << 63) : (std::uint64_t{1} << 63) - 1;
  std::uint64_t acc = 0;
  const long stop = keep < total ? keep : total;
  for (long k = 0; k < stop; ++k) {
    const auto d = static_cast<std::uint64_t>(digit(k));
    if (acc > (limit - d) / 10) return NumberStatus::kOutOfRange;
    acc = acc * 10 + d;
  }
  for (long k = total; k < keep && acc != 0; ++k) {  // trailing zeros of a positive exponent
    if (acc > limit / 10) return NumberStatus::kOutOfRange;
    acc *= 10;
  }
  if (keep >= 0 && keep < total && digit(keep) >= 5) {
    if (acc == limit) return NumberStatus::kOutOfRange;
    ++acc;
  }
  t_ns =
      negative ? static_cast<std::int64_t>(std::uint64_t{0} - acc) : static_cast<std::int64_t>(acc);
  return NumberStatus::kOk;
}

/// Appends t_ns as seconds with exactly 9 decimals ("-0.000000001", "1403636580.838555648").
inline void appendSeconds(std::string& out, std::int64_t t_ns) {
  const bool negative = t_ns < 0;
  const std::uint64_t magnitude = negative ? std::uint64_t{0} - static_cast<std::uint64_t>(t_ns)
                                           : static_cast<std::uint64_t>(t_ns);
  char buf[32];
  char* p = buf;
  if (negative) *p++ = '-';
  p = std::to_chars(p, buf + sizeof(buf), magnitude / 1000000000u).ptr;
  *p++ = '.';
  std::uint64_t frac = magnitude % 1000000000u;
  for (int i = 8; i >= 0; --i) {
    p[i] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  p += 9;
  out.append(buf, static_cast<std::size_t>(p - buf));
}

/// Appends the shortest decimal text that reads back as exactly `value` (std::to_chars).
inline void appendShortest(std::string& out, double value) {
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof(buf), value);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}

/// A double for a message: shortest round-trip digits, plain notation for 1e-4 <= |v| < 1e15
/// ("1000000", "0.5", "nan", "1e-300").
std::string messageNumber(double value);

/// A token quoted for a message, cut at 40 bytes: 'abc', 'aaaa...'; control bytes (NUL, tab,
/// ESC ...) are shown as \xNN, so a NUL in a file cannot cut the message short.
std::string quoted(std::string_view token);

}  // namespace dqpose::fusion::text
