// DualQuaternion class: construction, invariants, group operations, conjugates, transforms,
// normalization, casts, coefficient access, isApprox, adjoint. float / double / Jet.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ceres/jet.h"
#include "dq/dual_quaternion.h"
#include "dq_testing.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using dq::DualQuaternionf;
using test::kEps;
using Jet = ceres::Jet<double, 4>;

Eigen::Matrix4d homogeneous(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = q.toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

// Invariants |r| = 1 and r . d = 0, relative to the size of d.
template <typename Scalar>
void expectUnit(const dq::DualQuaternion<Scalar>& q, double tol) {
  // Measured in long double so the check is not limited by the rounding of the dot product.
  const dq::DualQuaternion<long double> ql = q.template cast<long double>();
  const double rn = static_cast<double>(ql.real().coeffs().norm());
  const double rd = static_cast<double>(ql.real().coeffs().dot(ql.dual().coeffs()));
  const double dn = static_cast<double>(ql.dual().coeffs().norm());
  EXPECT_NEAR(rn, 1.0, tol);
  EXPECT_LE(std::fabs(rd), tol * std::max(1.0, dn));
}

TEST(DualQuaternion, DefaultIsIdentity) {
  const DualQuaterniond a;
  const Eigen::Matrix<double, 8, 1> c = a.coeffs();
  Eigen::Matrix<double, 8, 1> expected;
  expected << 0, 0, 0, 1, 0, 0, 0, 0;
  EXPECT_EQ(c, expected);
  EXPECT_EQ(DualQuaterniond::identity().coeffs(), expected);
  EXPECT_EQ(a.translation(), Eigen::Vector3d::Zero());
}

TEST(DualQuaternion, RotationTranslationRoundTrip) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q = test::randomQuat(rng);
    const Eigen::Vector3d t = 100.0 * test::randomUnit(rng) * (i + 1) / 50.0;
    const DualQuaterniond a = DualQuaterniond::fromRotationTranslation(q, t);
    EXPECT_EQ(a.rotation().coeffs(), q.coeffs());
    EXPECT_LE((a.translation() - t).norm(), 4 * kEps * t.norm());
    expectUnit(a, 4 * kEps);
    // d = 1/2 (0, t) * r, literally.
    const Eigen::Quaterniond d = dq::pureQuat(t) * q;
    EXPECT_LE((a.dual().coeffs() - 0.5 * d.coeffs()).norm(), 4 * kEps * t.norm());
  }
}

TEST(DualQuaternion, FromRotationAndFromTranslation) {
  std::mt19937_64 rng(2);
  const Eigen::Quaterniond q = test::randomQuat(rng);
  const Eigen::Vector3d t(1.0, -2.0, 3.0);
  EXPECT_TRUE(DualQuaterniond::fromRotation(q).isApprox(
      DualQuaterniond::fromRotationTranslation(q, Eigen::Vector3d::Zero()), 0.0));
  EXPECT_TRUE(DualQuaterniond::fromTranslation(t).isApprox(
      DualQuaterniond::fromRotationTranslation(dq::quatIdentity<double>(), t), 0.0));
  EXPECT_EQ(DualQuaterniond::fromTranslation(t).translation(), t);
}

TEST(DualQuaternion, ProductMatchesMatrixComposition) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond qa = test::randomQuat(rng), qb = test::randomQuat(rng);
    const Eigen::Vector3d ta = 5 * test::randomUnit(rng), tb = 5 * test::randomUnit(rng);
    const DualQuaterniond ab = DualQuaterniond::fromRotationTranslation(qa, ta) *
                               DualQuaterniond::fromRotationTranslation(qb, tb);
    const Eigen::Matrix4d m = homogeneous(qa, ta) * homogeneous(qb, tb);
    EXPECT_LE((ab.matrix() - m).cwiseAbs().maxCoeff(), 32 * kEps);
    expectUnit(ab, 8 * kEps);
  }
}

TEST(DualQuaternion, GroupAxioms) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 30; ++i) {
    const DualQuaterniond a = test::randomPose(rng), b = test::randomPose(rng),
                          c = test::randomPose(rng);
    EXPECT_TRUE(
        test::sameDq(DualQuaterniond((a * b) * c), DualQuaterniond(a * (b * c)), 16 * kEps));
    EXPECT_TRUE(test::sameDq(DualQuaterniond(a * DualQuaterniond::identity()), a, 0.0));
    EXPECT_TRUE(test::sameDq(DualQuaterniond(DualQuaterniond::identity() * a), a, 0.0));
    EXPECT_TRUE(
        test::sameDq(DualQuaterniond(a * a.inverse()), DualQuaterniond::identity(), 8 * kEps));
    EXPECT_TRUE(
        test::sameDq(DualQuaterniond(a.inverse() * a), DualQuaterniond::identity(), 8 * kEps));
    DualQuaterniond ab = a;
    ab *= b;
    EXPECT_EQ(ab.coeffs(), (a * b).coeffs());
  }
}

TEST(DualQuaternion, InverseIsInversePose) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 30; ++i) {
    const DualQuaterniond a = test::randomPose(rng, 50.0);
    const DualQuaterniond ai = a.inverse();
    EXPECT_LE((ai.rotationMatrix() - a.rotationMatrix().transpose()).cwiseAbs().maxCoeff(),
              8 * kEps);
    const Eigen::Vector3d expected = -(a.rotationMatrix().transpose() * a.translation());
    EXPECT_LE((ai.translation() - expected).norm(), 16 * kEps * 50.0);
  }
}

TEST(DualQuaternion, Conjugates) {
  std::mt19937_64 rng(6);
  const DualQuaterniond a = test::randomPose(rng);
  const Eigen::Matrix<double, 8, 1> c = a.coeffs();
  Eigen::Matrix<double, 8, 1> quat_conj = c, dual_conj = c, combined = c;
  quat_conj.segment<3>(0) *= -1;
  quat_conj.segment<3>(4) *= -1;
  dual_conj.segment<4>(4) *= -1;
  combined.segment<3>(0) *= -1;
  combined[7] *= -1;
  EXPECT_EQ(a.quaternionConjugate().coeffs(), quat_conj);
  EXPECT_EQ(a.dualConjugate().coeffs(), dual_conj);
  EXPECT_EQ(a.combinedConjugate().coeffs(), combined);
  EXPECT_EQ(a.inverse().coeffs(), quat_conj);
  // Involutions.
  EXPECT_EQ(a.quaternionConjugate().quaternionConjugate().coeffs(), c);
  EXPECT_EQ(a.dualConjugate().dualConjugate().coeffs(), c);
  EXPECT_EQ(a.combinedConjugate().combinedConjugate().coeffs(), c);
  // (ab)^* = b^* a^*.
  const DualQuaterniond b = test::randomPose(rng);
  EXPECT_TRUE(test::sameDq(DualQuaterniond((a * b).quaternionConjugate()),
                           DualQuaterniond(b.quaternionConjugate() * a.quaternionConjugate()),
                           8 * kEps));
}

TEST(DualQuaternion, CombinedConjugateSandwichMovesPoints) {
  // q (1 + eps p) q_bar* = 1 + eps (R p + t) (Kavan et al. 2008, Eq. 6).
  std::mt19937_64 rng(7);
  for (int i = 0; i < 30; ++i) {
    const DualQuaterniond a = test::randomPose(rng, 10.0);
    const Eigen::Vector3d p = 3 * test::randomUnit(rng);
    const DualQuaterniond point(dq::quatIdentity<double>(), dq::pureQuat(p));
    const DualQuaterniond moved = a * point * a.combinedConjugate();
    EXPECT_LE((moved.dual().vec() - a.transformPoint(p)).norm(), 64 * kEps);
    EXPECT_NEAR(moved.dual().w(), 0.0, 64 * kEps);
    EXPECT_TRUE(moved.real().isApprox(dq::quatIdentity<double>(), 8 * kEps));
  }
}

TEST(DualQuaternion, TransformPointAndVector) {
  std::mt19937_64 rng(8);
  for (int i = 0; i < 30; ++i) {
    const Eigen::Quaterniond q = test::randomQuat(rng);
    const Eigen::Vector3d t = 10 * test::randomUnit(rng);
    const DualQuaterniond a = DualQuaterniond::fromRotationTranslation(q, t);
    const Eigen::Vector3d p = 2 * test::randomUnit(rng);
    EXPECT_LE((a.transformPoint(p) - (q.toRotationMatrix() * p + t)).norm(), 32 * kEps);
    EXPECT_LE((a.transformVector(p) - q.toRotationMatrix() * p).norm(), 16 * kEps);
    // Composition acts like function composition.
    const DualQuaterniond b = test::randomPose(rng);
    EXPECT_LE(((a * b).transformPoint(p) - a.transformPoint(b.transformPoint(p))).norm(),
              64 * kEps);
  }
}

TEST(DualQuaternion, NormalizedRestoresInvariants) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    Eigen::Matrix<double, 8, 1> c;
    for (int k = 0; k < 8; ++k) c[k] = n(rng);
    c.tail<4>() *= 20.0;
    const DualQuaterniond q = DualQuaterniond::fromCoeffs(c).normalized();
    expectUnit(q, 2 * kEps);
    // Idempotent up to rounding.
    EXPECT_TRUE(test::sameDq(q.normalized(), q, 4 * kEps * 20.0));
  }
}

TEST(DualQuaternion, NormalizedUndoesDualScalarScaling) {
  // (alpha + eps beta) q has dual-number norm alpha + eps beta; normalization must return q.
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> u(0.2, 5.0);
  for (int i = 0; i < 50; ++i) {
    const DualQuaterniond q = test::randomPose(rng, 5.0);
    const double alpha = u(rng), beta = u(rng) - 2.5;
    const Eigen::Vector4d r = alpha * q.real().coeffs();
    const Eigen::Vector4d d = alpha * q.dual().coeffs() + beta * q.real().coeffs();
    const DualQuaterniond scaled(dq::quatFromCoeffs(r), dq::quatFromCoeffs(d));
    EXPECT_TRUE(test::sameDq(scaled.normalized(), q, 16 * kEps * 5.0));
    DualQuaterniond in_place = scaled;
    in_place.normalize();
    EXPECT_EQ(in_place.coeffs(), scaled.normalized().coeffs());
  }
}

TEST(DualQuaternion, CoeffsRoundTripAndOrder) {
  std::mt19937_64 rng(11);
  const DualQuaterniond a = test::randomPose(rng);
  const Eigen::Matrix<double, 8, 1> c = a.coeffs();
  EXPECT_EQ(c.head<4>(), a.real().coeffs());
  EXPECT_EQ(c.tail<4>(), a.dual().coeffs());
  EXPECT_EQ(c[3], a.real().w());
  EXPECT_EQ(c[7], a.dual().w());
  EXPECT_EQ(DualQuaterniond::fromCoeffs(c).coeffs(), c);
}

TEST(DualQuaternion, NegationIsSamePose) {
  std::mt19937_64 rng(12);
  const DualQuaterniond a = test::randomPose(rng);
  const DualQuaterniond m = -a;
  EXPECT_EQ(m.coeffs(), -a.coeffs());
  EXPECT_EQ(m.translation(), a.translation());
  EXPECT_LE((m.rotationMatrix() - a.rotationMatrix()).cwiseAbs().maxCoeff(), 0.0);
}

TEST(DualQuaternion, IsApproxSignModes) {
  std::mt19937_64 rng(13);
  const DualQuaterniond a = test::randomPose(rng);
  EXPECT_TRUE(a.isApprox(a, 0.0));
  EXPECT_FALSE(a.isApprox(-a));
  EXPECT_TRUE(a.isApprox(-a, 1e-12, dq::DqSign::kEither));
  const DualQuaterniond b =
      a * DualQuaterniond::exp(test::twist(Eigen::Vector3d(1e-6, 0, 0), Eigen::Vector3d::Zero()));
  EXPECT_FALSE(a.isApprox(b, 1e-9));
  EXPECT_TRUE(a.isApprox(b, 1e-5));
  EXPECT_FALSE(a.isApprox(-b, 1e-9, dq::DqSign::kEither));
  EXPECT_TRUE(a.isApprox(-b, 1e-5, dq::DqSign::kEither));
}

TEST(DualQuaternion, CastRoundTrip) {
  std::mt19937_64 rng(14);
  const DualQuaterniond a = test::randomPose(rng);
  const DualQuaternionf f = a.cast<float>();
  EXPECT_LE((f.coeffs().cast<double>() - a.coeffs()).cwiseAbs().maxCoeff(), 2e-7 * 2);
  const dq::DualQuaternion<long double> l = a.cast<long double>();
  EXPECT_EQ(l.cast<double>().coeffs(), a.coeffs());
  const dq::DualQuaternion<Jet> j = a.cast<Jet>();
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(j.coeffs()[i].a, a.coeffs()[i]);
    EXPECT_EQ(j.coeffs()[i].v.norm(), 0.0);
  }
}

TEST(DualQuaternion, MatrixIsHomogeneous) {
  std::mt19937_64 rng(15);
  const Eigen::Quaterniond q = test::randomQuat(rng);
  const Eigen::Vector3d t(1, 2, 3);
  const Eigen::Matrix4d m = DualQuaterniond::fromRotationTranslation(q, t).matrix();
  EXPECT_LE((m - homogeneous(q, t)).cwiseAbs().maxCoeff(), 8 * kEps);
}

TEST(DualQuaternion, AdjointConjugatesTwists) {
  // q exp(xi) q^-1 = exp(Ad(q) xi).
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 30; ++i) {
    const DualQuaterniond q = test::randomPose(rng, 3.0);
    const test::Vector6d xi = test::twist(Eigen::Vector3d(u(rng), u(rng), u(rng)),
                                          Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const DualQuaterniond lhs = q * DualQuaterniond::exp(xi) * q.inverse();
    const test::Vector6d ad_xi = q.adjoint() * xi;
    EXPECT_TRUE(test::sameDq(lhs, DualQuaterniond::exp(ad_xi), 64 * kEps));
    EXPECT_LE((q.adjointTimes(xi) - ad_xi).cwiseAbs().maxCoeff(), 32 * kEps);
    // Ad is a homomorphism.
    const DualQuaterniond p = test::randomPose(rng, 3.0);
    EXPECT_LE(((q * p).adjoint() - q.adjoint() * p.adjoint()).cwiseAbs().maxCoeff(), 128 * kEps);
  }
}

TEST(DualQuaternion, FloatInstantiation) {
  std::mt19937_64 rng(17);
  const DualQuaterniond ad = test::randomPose(rng), bd = test::randomPose(rng);
  const DualQuaternionf a = ad.cast<float>(), b = bd.cast<float>();
  const DualQuaternionf ab = a * b;
  const double feps = std::numeric_limits<float>::epsilon();
  EXPECT_TRUE(test::sameDq(ab.cast<double>(), DualQuaterniond(ad * bd), 32 * feps));
  expectUnit(ab, 8 * feps);
  const Eigen::Vector3f p(0.5f, -1.0f, 2.0f);
  EXPECT_LE((a.transformPoint(p).cast<double>() - ad.transformPoint(p.cast<double>())).norm(),
            64 * feps);
  EXPECT_TRUE(test::sameDq(DualQuaternionf(a * a.inverse()), DualQuaternionf(), 8 * feps));
  expectUnit(DualQuaternionf::fromCoeffs(Eigen::Matrix<float, 8, 1>::Constant(0.7f)).normalized(),
             4 * feps);
}

TEST(DualQuaternion, JetInstantiation) {
  // The product is bilinear: its Jet derivative w.r.t. a's coefficient k is the product with
  // the unit basis element e_k.
  std::mt19937_64 rng(18);
  const DualQuaterniond a = test::randomPose(rng), b = test::randomPose(rng);
  Eigen::Matrix<Jet, 8, 1> ca = a.coeffs().cast<Jet>();
  for (int k = 0; k < 4; ++k) ca[k].v[k] = 1.0;
  const dq::DualQuaternion<Jet> ja = dq::DualQuaternion<Jet>::fromCoeffs(ca);
  const dq::DualQuaternion<Jet> jab = ja * b.cast<Jet>();
  for (int k = 0; k < 4; ++k) {
    Eigen::Matrix<double, 8, 1> e = Eigen::Matrix<double, 8, 1>::Zero();
    e[k] = 1.0;
    const Eigen::Matrix<double, 8, 1> expected = (DualQuaterniond::fromCoeffs(e) * b).coeffs();
    for (int i = 0; i < 8; ++i) EXPECT_NEAR(jab.coeffs()[i].v[k], expected[i], 4 * kEps);
  }
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(jab.coeffs()[i].a, (a * b).coeffs()[i], 4 * kEps);
  // Translation, point transform, normalization and inverse compile and agree with double.
  const Eigen::Matrix<Jet, 3, 1> p = Eigen::Vector3d(1, 2, 3).cast<Jet>();
  EXPECT_NEAR(ja.transformPoint(p)[0].a, a.transformPoint(Eigen::Vector3d(1, 2, 3))[0], 8 * kEps);
  EXPECT_NEAR(ja.normalized().translation()[1].a, a.normalized().translation()[1], 8 * kEps);
  EXPECT_TRUE(ja.inverse().isApprox(a.inverse().cast<Jet>(), 0.0));
}

}  // namespace
