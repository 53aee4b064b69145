// Polynomial kernels of every series in dq: coefficient tables built at compile time in long
// double, and their evaluation by Horner's rule or Estrin's scheme for any Scalar.
#pragma once

#include <array>
#include <cstddef>
#include <utility>

#include "dq/scalar_type.h"

namespace dqpose::dq::detail {

constexpr long double factorial(int n) {
  long double f = 1.0L;
  for (int i = 2; i <= n; ++i) f *= static_cast<long double>(i);
  return f;
}

/// +1 for even k, -1 for odd k (the sign of the k-th term of an alternating series).
constexpr long double alternatingSign(int k) { return k % 2 ? -1.0L : 1.0L; }

/// The coefficient table {term(0), ..., term(N - 1)} in long double, at compile time.
template <std::size_t N, typename Term>
constexpr std::array<long double, N> seriesTable(Term term) {
  std::array<long double, N> c{};
  for (std::size_t k = 0; k < N; ++k) c[k] = term(static_cast<int>(k));
  return c;
}

/// Series coefficients rounded to Real at compile time (no run-time long double conversion).
template <typename Real, std::size_t N>
constexpr std::array<Real, N> roundedSeries(const std::array<long double, N>& c) {
  std::array<Real, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = static_cast<Real>(c[i]);
  return out;
}

/// Horner evaluation of sum_k c[k] y^k with coefficients stored in long double.
template <typename Scalar, std::size_t N>
Scalar horner(const Scalar& y, const std::array<long double, N>& c) {
  using Real = RealOf<Scalar>;
  Scalar acc = Scalar(static_cast<Real>(c[N - 1]));
  for (std::size_t k = N - 1; k-- > 0;) acc = acc * y + Scalar(static_cast<Real>(c[k]));
  return acc;
}

/// One Estrin level: q[i] = p[2i] + p[2i+1] x (the odd last element carries over), unrolled.
template <typename Scalar, std::size_t N, std::size_t... I>
std::array<Scalar, (N + 1) / 2> estrinPairs(const std::array<Scalar, N>& p, const Scalar& x,
                                            std::index_sequence<I...>) {
  if constexpr (N % 2 == 1) {
    return {(p[2 * I] + p[2 * I + 1] * x)..., p[N - 1]};
  } else {
    return {(p[2 * I] + p[2 * I + 1] * x)...};
  }
}

template <typename Scalar, std::size_t N>
Scalar estrinReduce(const std::array<Scalar, N>& p, const Scalar& x) {
  if constexpr (N == 1) {
    return p[0];
  } else {
    const std::array<Scalar, (N + 1) / 2> q = estrinPairs(p, x, std::make_index_sequence<N / 2>{});
    if constexpr ((N + 1) / 2 == 1) {
      return q[0];
    } else {
      return estrinReduce(q, Scalar(x * x));
    }
  }
}

template <typename Scalar, typename Real, std::size_t N, std::size_t... I>
std::array<Scalar, N> estrinCoefficients(const std::array<Real, N>& c, std::index_sequence<I...>) {
  return {Scalar(c[I])...};
}

/// sum_k c[k] y^k by Estrin's scheme: adjacent pairs c[2i] + c[2i+1] y, then pairs of those with
/// y^2, y^4, ... (a tree of depth log2(N) instead of Horner's chain of N - 1 dependent
/// multiply-adds: ~3x lower latency for N = 12). As accurate as Horner for the decreasing
/// series used here (every level adds a small correction to a dominant term). c holds the
/// coefficients already rounded to the real type (see roundedSeries).
template <typename Scalar, std::size_t N>
Scalar estrin(const Scalar& y, const std::array<RealOf<Scalar>, N>& c) {
  return estrinReduce(estrinCoefficients<Scalar>(c, std::make_index_sequence<N>{}), y);
}

}  // namespace dqpose::dq::detail
