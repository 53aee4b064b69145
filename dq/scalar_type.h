// The real type under every dq Scalar (float, double, long double, ceres::Jet<T, N>).
#pragma once

#include <limits>
#include <type_traits>

namespace ceres {
template <typename T, int N>
struct Jet;
}  // namespace ceres

namespace dqpose::dq {

/// The floating-point type under a Scalar: T for ceres::Jet<T, N>, else Scalar itself.
template <typename Scalar>
struct ScalarTraits {
  using Real = Scalar;
};
template <typename T, int N>
struct ScalarTraits<ceres::Jet<T, N>> {
  using Real = T;
};
template <typename Scalar>
using RealOf = typename ScalarTraits<Scalar>::Real;

/// The value part of a scalar (x for floating point, x.a for a Jet).
template <typename Scalar>
RealOf<Scalar> realValue(const Scalar& x) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    return x;
  } else {
    return x.a;
  }
}

/// Machine epsilon of the real type under Scalar.
template <typename Scalar>
constexpr RealOf<Scalar> epsilon() {
  return std::numeric_limits<RealOf<Scalar>>::epsilon();
}

/// pi in the real type under Scalar.
template <typename Scalar>
constexpr RealOf<Scalar> kPi = RealOf<Scalar>(3.141592653589793238462643383279502884L);

}  // namespace dqpose::dq
