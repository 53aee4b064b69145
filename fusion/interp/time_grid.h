// Evenly spaced query times over a span (`--rate HZ`, `--fps F`), in int64 nanoseconds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dqpose::fusion {

/// t_k = start_ns + round(k * 1e9 / rate_hz) ns for k = 0, 1, ... while t_k <= end_ns
/// (round half away from zero, computed in long double so k / rate does not drift).
/// The first time is start_ns itself; end_ns is included when it falls on the grid.
/// Throws InputError if rate_hz is not a positive finite number, end_ns < start_ns, or more
/// than max_samples times would be made.
std::vector<std::int64_t> timeGrid(std::int64_t start_ns, std::int64_t end_ns, double rate_hz,
                                   std::size_t max_samples = 100'000'000);

}  // namespace dqpose::fusion
