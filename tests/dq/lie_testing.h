// Test helpers for code written over the groups of dq/lie/ (So3Group, Se3Group): per group, the
// sample sets (identity, tiny, near pi, random, antipodal signs) as double tangents and
// elements, casts to any Scalar, and the comparisons every typed test uses.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "ceres/jet.h"
#include "dq/lie/se3.h"
#include "dq/lie/so3.h"
#include "dq_testing.h"
#include "support/quat_testing.h"

namespace dqpose::test {

/// The Jet type of the typed suites: six derivative slots, one per SE3 tangent coordinate.
using Jet6 = ceres::Jet<double, 6>;

template <typename T>
inline constexpr bool kIsJet = !std::is_floating_point_v<T>;

/// The value part of any Scalar as double.
template <typename Scalar>
double valueOf(const Scalar& x) {
  return static_cast<double>(dq::realValue(x));
}
template <typename Derived>
Eigen::MatrixXd valuesOf(const Eigen::MatrixBase<Derived>& m) {
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = valueOf(m(i, j));
  return out;
}

/// The group of G's family over another Scalar (WithScalar<So3Group<float>, double> =
/// So3Group<double>).
template <typename G, typename S>
struct WithScalarOf;
template <typename T, typename S>
struct WithScalarOf<dq::So3Group<T>, S> {
  using type = dq::So3Group<S>;
};
template <typename T, typename S>
struct WithScalarOf<dq::Se3Group<T>, S> {
  using type = dq::Se3Group<S>;
};
template <typename G, typename S>
using WithScalar = typename WithScalarOf<G, S>::type;

/// The double group of the family of G.
template <typename G>
struct DoubleGroupOf {
  using type = WithScalar<G, double>;
};

/// Sampling and comparison for one group family, on double values (GroupTesting<G> for any
/// Scalar of G casts them).
template <typename G>
struct GroupTesting;

template <typename S>
struct GroupTesting<dq::So3Group<S>> {
  using Element = Eigen::Quaterniond;
  using Tangent = Eigen::Vector3d;
  static constexpr const char* kName = "SO3";

  /// Hard tangents: zero, tiny (1e-12 .. 1e-4), moderate, near pi (pi - 1e-3 .. pi - 1e-12),
  /// random.
  static std::vector<Tangent> sampleTangents(int n_random = 12) {
    std::vector<Tangent> out = sampleRotationVectors(n_random);
    out.pop_back();  // keep |v| < pi: the log of exp(v) folds at pi
    return out;
  }
  static Element randomElement(std::mt19937_64& rng) { return randomQuat(rng); }
  static Tangent randomTangent(std::mt19937_64& rng, double max_angle,
                               double /*max_translation*/ = 1.0) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    return max_angle * u(rng) * randomUnit(rng);
  }
  static Eigen::VectorXd coefficients(const Element& x) { return x.coeffs(); }
  /// The angle of a^-1 b (long double).
  static double distance(const Element& a, const Element& b) {
    return static_cast<double>(angleBetween(a, b));
  }
  static double translationScale(const Element&) { return 1.0; }

  template <typename Scalar>
  static dq::Quaternion<Scalar> cast(const Element& x) {
    return dq::quatCast<Scalar>(x);
  }
  template <typename Scalar>
  static Element toDouble(const dq::Quaternion<Scalar>& x) {
    return dq::quatFromXyzw(valueOf(x.x()), valueOf(x.y()), valueOf(x.z()), valueOf(x.w()));
  }
};

template <typename S>
struct GroupTesting<dq::Se3Group<S>> {
  using Element = dq::DualQuaterniond;
  using Tangent = Vector6d;
  static constexpr const char* kName = "SE3";

  static std::vector<Tangent> sampleTangents(int n_random = 12) {
    std::vector<Tangent> out;
    for (const TwistSample& s : sampleTwists(n_random)) {
      if (s.xi.tail<3>().norm() < M_PI) out.push_back(s.xi);
    }
    return out;
  }
  static Element randomElement(std::mt19937_64& rng) { return randomPose(rng); }
  static Tangent randomTangent(std::mt19937_64& rng, double max_angle,
                               double max_translation = 1.0) {
    std::uniform_real_distribution<double> u(0.0, 1.0), s(-1.0, 1.0);
    return twist(max_translation * Eigen::Vector3d(s(rng), s(rng), s(rng)),
                 max_angle * u(rng) * randomUnit(rng));
  }
  static Eigen::VectorXd coefficients(const Element& x) { return x.coeffs(); }
  /// |log(a^-1 b)| with the translation part relative to max(1, |t_a|).
  static double distance(const Element& a, const Element& b) {
    const Tangent e = (a.inverse() * b).log();
    return std::max(e.tail<3>().norm(), e.head<3>().norm() / translationScale(a));
  }
  static double translationScale(const Element& x) { return std::max(1.0, x.translation().norm()); }

  template <typename Scalar>
  static dq::DualQuaternion<Scalar> cast(const Element& x) {
    return x.template cast<Scalar>();
  }
  template <typename Scalar>
  static Element toDouble(const dq::DualQuaternion<Scalar>& x) {
    return Element(GroupTesting<dq::So3Group<double>>::toDouble(x.real()),
                   GroupTesting<dq::So3Group<double>>::toDouble(x.dual()));
  }
};

/// Names of typed tests over groups: "SO3_double", "SE3_Jet", ... (the group's scalar only when
/// it is not double).
struct GroupNames {
  template <typename G>
  static std::string GetName(int) {
    using S = typename G::Scalar;
    if constexpr (std::is_same_v<S, double>) {
      return GroupTesting<G>::kName;
    } else {
      return std::string(GroupTesting<G>::kName) + (kIsJet<S> ? "_Jet" : "_float");
    }
  }
};

/// Cast of a double tangent to the Scalar of G.
template <typename G, typename Derived>
typename G::Tangent castTangent(const Eigen::MatrixBase<Derived>& v) {
  typename G::Tangent out;
  for (int i = 0; i < G::kDof; ++i) out[i] = typename G::Scalar(v[i]);
  return out;
}

/// Sign-invariant comparison of two elements of one family by coefficients (max abs
/// difference <= tol, after scaling the translation-carrying dual part by 1/translationScale).
template <typename G>
::testing::AssertionResult sameElement(const typename GroupTesting<G>::Element& a,
                                       const typename GroupTesting<G>::Element& b, double tol) {
  using T = GroupTesting<G>;
  const double scale = T::translationScale(a);
  const Eigen::VectorXd ca = T::coefficients(a), cb = T::coefficients(b);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(ca.size());
  if (ca.size() == 8) w.tail<4>().setConstant(1.0 / scale);
  const double dm = (ca - cb).cwiseProduct(w).cwiseAbs().maxCoeff();
  const double dp = (ca + cb).cwiseProduct(w).cwiseAbs().maxCoeff();
  if (std::min(dm, dp) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << T::kName << " elements differ: [" << ca.transpose() << "] vs [" << cb.transpose()
         << "], min(|a-b|,|a+b|) = " << std::min(dm, dp) << " > " << tol;
}

/// Fourth-order central difference of f: R -> R^m.
template <typename F>
Eigen::VectorXd diff4(const F& f, double x, double h) {
  return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h);
}

/// The machine epsilon of a Scalar's real type, as double.
template <typename Scalar>
constexpr double epsOf() {
  return static_cast<double>(std::numeric_limits<dq::RealOf<Scalar>>::epsilon());
}

}  // namespace dqpose::test
