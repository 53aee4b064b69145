// The Lie groups of dq/lie/ (So3Group, Se3Group) through their one interface, typed over
// {SO3, SE3} x {float, double, ceres::Jet} in the manner of Sophus' LieGroupTests and manif's
// common tester: identity, tiny (1e-12 .. 1e-4), near-pi and random tangents, antipodal signs,
// the group axioms, adjoints and brackets, the Jacobian identities, the Jacobians as first-order
// perturbations (central differences in double, exact Jet derivatives, float against double),
// and Jl = sum_n ad^n / (n+1)! in long double.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dq/lie/se3.h"
#include "dq/lie/so3.h"
#include "lie_testing.h"
#include "support/numdiff.h"

using namespace dqpose;

namespace {

using test::GroupTesting;
using test::Jet6;
using test::valuesOf;

template <typename G>
class LieGroupTest : public ::testing::Test {};

using Groups = ::testing::Types<dq::So3Group<float>, dq::So3Group<double>, dq::So3Group<Jet6>,
                                dq::Se3Group<float>, dq::Se3Group<double>, dq::Se3Group<Jet6>>;

TYPED_TEST_SUITE(LieGroupTest, Groups, test::GroupNames);

/// The sample tangents as G's Tangent, without those whose rotation part reaches pi once cast
/// to G's Scalar (float rounds pi - 1e-12 up to beyond pi, where the log folds).
template <typename G>
std::vector<typename G::Tangent> tangents(double max_angle = M_PI) {
  std::vector<typename G::Tangent> out;
  for (const auto& v : GroupTesting<G>::sampleTangents()) {
    const typename G::Tangent x = test::castTangent<G>(v);
    const Eigen::VectorXd xd = valuesOf(x);
    if (xd.tail(3).norm() < max_angle) out.push_back(x);
  }
  return out;
}

template <typename G>
std::vector<typename G::Element> elements(int n = 8) {
  std::mt19937_64 rng(3);
  std::vector<typename G::Element> out;
  for (const auto& v : tangents<G>()) out.push_back(G::exp(v));
  for (int i = 0; i < n; ++i)
    out.push_back(
        GroupTesting<G>::template cast<typename G::Scalar>(GroupTesting<G>::randomElement(rng)));
  return out;
}

template <typename G>
typename GroupTesting<G>::Element toDouble(const typename G::Element& x) {
  return GroupTesting<G>::toDouble(x);
}

/// Tolerance k eps of G's real type, relative to max(1, scale).
template <typename G>
double tol(double k, double scale = 1.0) {
  return k * test::epsOf<typename G::Scalar>() * std::max(1.0, scale);
}

TYPED_TEST(LieGroupTest, IdentityIsExact) {
  using G = TypeParam;
  const typename G::Element e = G::identity();
  EXPECT_EQ(valuesOf(G::log(e)).norm(), 0.0);
  EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::exp(G::Tangent::Zero())), toDouble<G>(e), 0.0));
  EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::inverse(e)), toDouble<G>(e), 0.0));
  for (const typename G::Element& x : elements<G>()) {
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::compose(e, x)), toDouble<G>(x), 0.0));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::compose(x, e)), toDouble<G>(x), 0.0));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::between(x, x)), toDouble<G>(e),
                                     tol<G>(4, GroupTesting<G>::translationScale(toDouble<G>(x)))));
  }
  const typename G::Matrix I = G::Matrix::Identity();
  EXPECT_EQ(valuesOf(G::rightJacobian(G::Tangent::Zero())), valuesOf(I));
  EXPECT_EQ(valuesOf(G::rightJacobianInverse(G::Tangent::Zero())), valuesOf(I));
  EXPECT_EQ(valuesOf(G::adjoint(e)), valuesOf(I));
}

TYPED_TEST(LieGroupTest, LogInvertsExpOnHardTangents) {
  using G = TypeParam;
  for (const typename G::Tangent& v : tangents<G>()) {
    const Eigen::VectorXd vd = valuesOf(v);
    SCOPED_TRACE(testing::Message() << "v = " << vd.transpose());
    const typename G::Element x = G::exp(v);
    EXPECT_LE((valuesOf(G::log(x)) - vd).cwiseAbs().maxCoeff(), tol<G>(16, vd.norm()));
    // exp lands on the group: unit rotation (and r . d = 0 for SE3).
    const Eigen::VectorXd c = GroupTesting<G>::coefficients(toDouble<G>(x));
    EXPECT_NEAR(c.head(4).norm(), 1.0, tol<G>(4));
    if (c.size() == 8) {
      EXPECT_NEAR(c.head(4).dot(c.tail(4)), 0.0, tol<G>(4, vd.norm()));
    }
  }
}

TYPED_TEST(LieGroupTest, LogIsTheSameForAntipodalSigns) {
  using G = TypeParam;
  for (const typename G::Element& x : elements<G>()) {
    const Eigen::VectorXd a = valuesOf(G::log(x)), b = valuesOf(G::log(G::antipode(x)));
    EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol<G>(2, a.norm())) << a.transpose();
    EXPECT_TRUE(G::oppositeSign(x, G::antipode(x)));
    EXPECT_FALSE(G::oppositeSign(x, x));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::antipode(x)), toDouble<G>(x), 0.0));
  }
}

TYPED_TEST(LieGroupTest, GroupAxioms) {
  using G = TypeParam;
  const std::vector<typename G::Element> xs = elements<G>();
  std::mt19937_64 rng(4);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const typename G::Element& a = xs[i];
    const typename G::Element& b = xs[(i + 3) % xs.size()];
    const typename G::Element& c = xs[(i + 7) % xs.size()];
    const double s = GroupTesting<G>::translationScale(toDouble<G>(a)) +
                     GroupTesting<G>::translationScale(toDouble<G>(b)) +
                     GroupTesting<G>::translationScale(toDouble<G>(c));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::compose(G::compose(a, b), c)),
                                     toDouble<G>(G::compose(a, G::compose(b, c))), tol<G>(16, s)));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::compose(a, G::inverse(a))),
                                     toDouble<G>(G::identity()), tol<G>(8, s)));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::between(a, b)),
                                     toDouble<G>(G::compose(G::inverse(a), b)), tol<G>(8, s)));
    const typename G::Tangent d =
        test::castTangent<G>(GroupTesting<G>::randomTangent(rng, 2.0, 1.0));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(G::plus(a, d)),
                                     toDouble<G>(G::compose(a, G::exp(d))), tol<G>(8, s)));
    // A one-parameter subgroup: exp(s v) exp(t v) = exp((s + t) v).
    EXPECT_TRUE(test::sameElement<G>(
        toDouble<G>(G::compose(G::exp(typename G::Tangent(typename G::Scalar(0.3) * d)),
                               G::exp(typename G::Tangent(typename G::Scalar(0.5) * d)))),
        toDouble<G>(G::exp(typename G::Tangent(typename G::Scalar(0.8) * d))), tol<G>(16, s)));
  }
}

TYPED_TEST(LieGroupTest, AdjointConjugatesExp) {
  using G = TypeParam;
  std::mt19937_64 rng(5);
  for (const typename G::Element& a : elements<G>()) {
    const double s = GroupTesting<G>::translationScale(toDouble<G>(a));
    const typename G::Tangent v =
        test::castTangent<G>(GroupTesting<G>::randomTangent(rng, 2.5, 1.0));
    // a exp(v) a^-1 = exp(Ad(a) v)
    const typename G::Element lhs = G::compose(G::compose(a, G::exp(v)), G::inverse(a));
    const typename G::Element rhs = G::exp(typename G::Tangent(G::adjoint(a) * v));
    EXPECT_TRUE(test::sameElement<G>(toDouble<G>(lhs), toDouble<G>(rhs), tol<G>(64, s * s)));
    const Eigen::MatrixXd ad = valuesOf(G::adjoint(a)), adinv = valuesOf(G::adjointInverse(a));
    EXPECT_LE(test::relativeError(adinv * ad, Eigen::MatrixXd::Identity(G::kDof, G::kDof)),
              tol<G>(32, s));
    // The written-out products equal Eigen's on matrices of the group's form.
    const typename G::Matrix m1 = G::adjointInverse(a), m2 = G::rightJacobian(v);
    EXPECT_LE(test::relativeError(valuesOf(G::mul(m1, m2)), valuesOf(typename G::Matrix(m1 * m2))),
              tol<G>(8, s));
    EXPECT_LE(test::relativeError(valuesOf(G::apply(m1, v)), valuesOf(typename G::Tangent(m1 * v))),
              tol<G>(8, s));
  }
}

TYPED_TEST(LieGroupTest, BracketIsAd) {
  using G = TypeParam;
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const typename G::Tangent v =
        test::castTangent<G>(GroupTesting<G>::randomTangent(rng, 2.0, 2.0));
    const typename G::Tangent w =
        test::castTangent<G>(GroupTesting<G>::randomTangent(rng, 2.0, 2.0));
    const Eigen::VectorXd b = valuesOf(G::bracket(v, w));
    EXPECT_LE((b - valuesOf(typename G::Tangent(G::ad(v) * w))).cwiseAbs().maxCoeff(),
              tol<G>(8, 4));
    EXPECT_LE((b + valuesOf(G::bracket(w, v))).cwiseAbs().maxCoeff(), tol<G>(8, 4));
    EXPECT_LE(valuesOf(G::bracket(v, v)).cwiseAbs().maxCoeff(), tol<G>(8, 4));
  }
  // ad(a) = d/ds Ad(exp(s a)) at 0 (double only: central differences).
  if constexpr (std::is_same_v<typename G::Scalar, double>) {
    const typename G::Tangent a = GroupTesting<G>::randomTangent(rng, 1.0, 1.0);
    const auto f = [&](const Eigen::VectorXd& s) {
      return Eigen::VectorXd(G::adjoint(G::exp(typename G::Tangent(s[0] * a))).reshaped());
    };
    const Eigen::MatrixXd num =
        test::centralDiff(f, Eigen::VectorXd::Zero(1), 1e-6).reshaped(G::kDof, G::kDof);
    EXPECT_LE((G::ad(a) - num).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TYPED_TEST(LieGroupTest, JacobianIdentities) {
  using G = TypeParam;
  using M = typename G::Matrix;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(G::kDof, G::kDof);
  for (const typename G::Tangent& v : tangents<G>(M_PI - 1e-3)) {
    const Eigen::VectorXd vd = valuesOf(v);
    const double s = std::max(1.0, vd.squaredNorm());
    SCOPED_TRACE(testing::Message() << "v = " << vd.transpose());
    const M jr = G::rightJacobian(v), jl = G::leftJacobian(v);
    const M jri = G::rightJacobianInverse(v), jli = G::leftJacobianInverse(v);
    EXPECT_LE(
        test::relativeError(valuesOf(jl), valuesOf(G::rightJacobian(typename G::Tangent(-v)))),
        tol<G>(4, s));
    EXPECT_LE(test::relativeError(valuesOf(jl), valuesOf(M(G::adjoint(G::exp(v)) * jr))),
              tol<G>(64, s));
    EXPECT_LE(test::relativeError(valuesOf(jr) * valuesOf(jri), I), tol<G>(64, s));
    EXPECT_LE(test::relativeError(valuesOf(jl) * valuesOf(jli), I), tol<G>(64, s));
    EXPECT_LE((valuesOf(jr) * vd - vd).cwiseAbs().maxCoeff(), tol<G>(16, s));  // Jr(v) v = v
    // The fused pair of the spline chain rule equals the single inverses to a few ulp.
    M pr, pl;
    G::jacobianInverses(v, &pr, &pl);
    EXPECT_LE(test::relativeError(valuesOf(pr), valuesOf(jri)), tol<G>(16, s));
    EXPECT_LE(test::relativeError(valuesOf(pl), valuesOf(jli)), tol<G>(16, s));
  }
}

/// Jl(v) = sum_n ad(v)^n / (n+1)!, summed in long double (|v| <= 4).
TYPED_TEST(LieGroupTest, LeftJacobianIsTheAdjointSeries) {
  using G = TypeParam;
  using L = test::WithScalar<G, long double>;
  for (const typename G::Tangent& v : tangents<G>()) {
    const Eigen::VectorXd vd = valuesOf(v);
    if (vd.norm() > 4.0) continue;
    const typename L::Matrix ad = L::ad(typename L::Tangent(vd.cast<long double>()));
    typename L::Matrix term = L::Matrix::Identity(), sum = term;
    for (int n = 1; n < 80; ++n) {
      term = term * ad / static_cast<long double>(n + 1);
      sum += term;
    }
    EXPECT_LE(test::relativeError(valuesOf(G::leftJacobian(v)), sum.template cast<double>()),
              tol<G>(8, vd.squaredNorm()))
        << vd.transpose();
  }
}

/// The Jacobians are the first-order perturbations they claim to be:
///   exp(v + d) = exp(v) exp(Jr d),  exp(v + d) = exp(Jl d) exp(v),
///   log(exp(v) exp(d)) = v + Jr^-1 d,  log(exp(d) exp(v)) = v + Jl^-1 d  (to first order in d).
/// double: central differences; Jet: the exact derivative in d; float: the double Jacobians.
TYPED_TEST(LieGroupTest, JacobiansAreFirstOrderPerturbations) {
  using G = TypeParam;
  using S = typename G::Scalar;
  using D = typename test::DoubleGroupOf<G>::type;
  constexpr int n = G::kDof;
  for (const typename G::Tangent& v : tangents<G>(M_PI - 1e-3)) {
    const Eigen::VectorXd vd = valuesOf(v);
    const double s = std::max(1.0, vd.squaredNorm());
    SCOPED_TRACE(testing::Message() << "v = " << vd.transpose());
    Eigen::MatrixXd jr(n, n), jl(n, n), jri(n, n), jli(n, n);
    if constexpr (std::is_same_v<S, double>) {
      const typename G::Element x = G::exp(v), x_inv = G::inverse(x);
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
      jr = test::centralDiff(
          [&](const Eigen::VectorXd& d) {
            return Eigen::VectorXd(G::log(G::compose(x_inv, G::exp(typename G::Tangent(v + d)))));
          },
          zero);
      jl = test::centralDiff(
          [&](const Eigen::VectorXd& d) {
            return Eigen::VectorXd(G::log(G::compose(G::exp(typename G::Tangent(v + d)), x_inv)));
          },
          zero);
      jri = test::centralDiff(
          [&](const Eigen::VectorXd& d) {
            return Eigen::VectorXd(G::log(G::compose(x, G::exp(typename G::Tangent(d)))));
          },
          zero);
      jli = test::centralDiff(
          [&](const Eigen::VectorXd& d) {
            return Eigen::VectorXd(G::log(G::compose(G::exp(typename G::Tangent(d)), x)));
          },
          zero);
      const double tol_cd = 2e-8 * s;
      EXPECT_LE(test::relativeError(G::rightJacobian(v), jr), tol_cd);
      EXPECT_LE(test::relativeError(G::leftJacobian(v), jl), tol_cd);
      EXPECT_LE(test::relativeError(G::rightJacobianInverse(v), jri), tol_cd);
      EXPECT_LE(test::relativeError(G::leftJacobianInverse(v), jli), tol_cd);
    } else if constexpr (test::kIsJet<S>) {
      // v + d with d = the Jet's derivative directions (v's own derivative parts are zero).
      typename G::Tangent vd_jet = v, d;
      for (int i = 0; i < n; ++i) d[i] = S(0.0, i);
      for (int i = 0; i < n; ++i) vd_jet[i] = S(vd[i], i);
      const typename G::Element x = G::exp(v);
      const typename G::Tangent er = G::log(G::compose(G::inverse(x), G::exp(vd_jet)));
      const typename G::Tangent el = G::log(G::compose(G::exp(vd_jet), G::inverse(x)));
      const typename G::Tangent eri = G::log(G::compose(x, G::exp(d)));
      const typename G::Tangent eli = G::log(G::compose(G::exp(d), x));
      for (int r = 0; r < n; ++r) {
        jr.row(r) = er[r].v.transpose();
        jl.row(r) = el[r].v.transpose();
        jri.row(r) = eri[r].v.transpose();
        jli.row(r) = eli[r].v.transpose();
      }
      EXPECT_LE(test::relativeError(valuesOf(G::rightJacobian(v)), jr), 1e-12 * s);
      EXPECT_LE(test::relativeError(valuesOf(G::leftJacobian(v)), jl), 1e-12 * s);
      EXPECT_LE(test::relativeError(valuesOf(G::rightJacobianInverse(v)), jri), 1e-12 * s);
      EXPECT_LE(test::relativeError(valuesOf(G::leftJacobianInverse(v)), jli), 1e-12 * s);
    } else {
      const typename D::Tangent v64 = vd;
      EXPECT_LE(test::relativeError(valuesOf(G::rightJacobian(v)), D::rightJacobian(v64)),
                tol<G>(16, s));
      EXPECT_LE(test::relativeError(valuesOf(G::leftJacobian(v)), D::leftJacobian(v64)),
                tol<G>(16, s));
      EXPECT_LE(
          test::relativeError(valuesOf(G::rightJacobianInverse(v)), D::rightJacobianInverse(v64)),
          tol<G>(64, s));
      EXPECT_LE(
          test::relativeError(valuesOf(G::leftJacobianInverse(v)), D::leftJacobianInverse(v64)),
          tol<G>(64, s));
    }
  }
}

/// The Jacobians are smooth functions of the tangent for Jets (series branches at 0, no NaN):
/// d/dv of Jr(v) u and Jr^-1(v) u against central differences of the double functions.
TYPED_TEST(LieGroupTest, JacobiansAreSmoothForJets) {
  using G = TypeParam;
  using S = typename G::Scalar;
  if constexpr (test::kIsJet<S>) {
    using D = typename test::DoubleGroupOf<G>::type;
    constexpr int n = G::kDof;
    std::mt19937_64 rng(7);
    const Eigen::VectorXd u = GroupTesting<G>::randomTangent(rng, 1.0, 1.0);
    for (const typename G::Tangent& v : tangents<G>(M_PI - 1e-3)) {
      const Eigen::VectorXd vd = valuesOf(v);
      typename G::Tangent x;
      for (int i = 0; i < n; ++i) x[i] = S(vd[i], i);
      const typename G::Tangent y = G::rightJacobian(x) * test::castTangent<G>(u);
      const typename G::Tangent yi = G::rightJacobianInverse(x) * test::castTangent<G>(u);
      Eigen::MatrixXd J(n, n), Ji(n, n);
      for (int r = 0; r < n; ++r) {
        J.row(r) = y[r].v.transpose();
        Ji.row(r) = yi[r].v.transpose();
      }
      const auto f = [&](const Eigen::VectorXd& z) {
        return Eigen::VectorXd(D::rightJacobian(typename D::Tangent(z)) * u);
      };
      const auto g = [&](const Eigen::VectorXd& z) {
        return Eigen::VectorXd(D::rightJacobianInverse(typename D::Tangent(z)) * u);
      };
      const double s = std::max(1.0, vd.squaredNorm());
      EXPECT_LE(test::relativeError(J, test::centralDiff(f, vd, 1e-6)), 1e-8 * s) << vd.transpose();
      EXPECT_LE(test::relativeError(Ji, test::centralDiff(g, vd, 1e-6)), 1e-8 * s)
          << vd.transpose();
    }
  }
}

/// The Estrin evaluation of the Jr^-1 coefficient (Se3Group) equals jrInvCoefficient (Horner) to
/// a few ulp, on a grid and one ulp either side of the threshold, in double and float.
template <typename Real>
void expectJrInvEstrinAgrees() {
  const Real thr = dq::kJrInvSeriesMaxX2<Real>;
  std::vector<Real> ys{Real(0),     Real(1e-12),
                       Real(1e-6),  std::nextafter(thr, Real(0)),
                       thr,         std::nextafter(thr, Real(10)),
                       Real(9.8696)};
  for (int i = 0; i <= 100; ++i) ys.push_back(Real(9.8) * Real(i) / Real(100));
  for (Real y : ys) {
    const Real ref = dq::jrInvCoefficient(y), got = dq::detail::jrInvCoefficientEstrin(y);
    EXPECT_LE(std::abs(got - ref), 4 * std::numeric_limits<Real>::epsilon() * std::abs(ref))
        << "y=" << y;
  }
}

TEST(Se3Group, JrInvCoefficientEstrinAgreesWithHorner) {
  expectJrInvEstrinAgrees<double>();
  expectJrInvEstrinAgrees<float>();
}

/// Every 6x6 matrix of the Jacobian code has the dual form [A B; 0 A], on which mul and apply
/// equal Eigen's products.
TEST(Se3Group, DualFormProducts) {
  using G = dq::Se3Group<double>;
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0.0, 1.0);
  auto randomDualForm = [&] {
    G::Matrix m = G::Matrix::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 6; ++j) m(i, j) = g(rng);
    m.bottomRightCorner<3, 3>() = m.topLeftCorner<3, 3>();
    return m;
  };
  auto isDualForm = [](const G::Matrix& m) {
    return m.bottomLeftCorner<3, 3>().isZero(0.0) &&
           m.topLeftCorner<3, 3>() == m.bottomRightCorner<3, 3>();
  };
  for (int trial = 0; trial < 20; ++trial) {
    const G::Matrix a = randomDualForm(), b = randomDualForm();
    EXPECT_LE(test::relativeError(G::mul(a, b), a * b), 8 * test::kEps);
    EXPECT_TRUE(isDualForm(G::mul(a, b)));
    const G::Tangent v = G::Tangent::Random();
    EXPECT_LE(test::relativeError(G::apply(a, v), a * v), 8 * test::kEps);
  }
  for (const test::Vector6d& xi : GroupTesting<G>::sampleTangents()) {
    G::Matrix jr, jl;
    G::jacobianInverses(xi, &jr, &jl);
    EXPECT_TRUE(isDualForm(G::rightJacobian(xi)) && isDualForm(jr) && isDualForm(jl));
    EXPECT_TRUE(isDualForm(G::adjointInverse(G::exp(xi))));
  }
}

}  // namespace
