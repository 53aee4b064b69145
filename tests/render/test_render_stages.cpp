// The renderer's stage helpers: instance poses (checkedPose, columnMajor3x4, normalMatrix), the
// direction helpers (safeNormalize, orthonormalBasis), the one shade() of surface_hit.h and
// setCameraRay. Identity, tiny (1e-8), near-pi and random inputs, antipodal quaternion signs.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "render/camera_ray.h"
#include "render/direction_math.h"
#include "render/errors.h"
#include "render/instance_pose.h"
#include "render/surface_hit.h"

using namespace dqpose;

namespace {

using Eigen::Matrix3f;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::Vector3f;

render::Pose pose(const Quaterniond& q, const Vector3d& p) {
  render::Pose out;
  out.rotation = q;
  out.position = p;
  return out;
}

/// The rotation part of a columnMajor3x4 matrix and its translation.
Matrix3f linearPart(const std::array<float, 12>& m) {
  return Eigen::Map<const Eigen::Matrix<float, 3, 4>>(m.data()).leftCols<3>();
}
Vector3f translationPart(const std::array<float, 12>& m) {
  return Eigen::Map<const Eigen::Matrix<float, 3, 4>>(m.data()).col(3);
}

std::vector<Quaterniond> testRotations() {
  std::vector<Quaterniond> qs = {
      Quaterniond::Identity(), Quaterniond(Eigen::AngleAxisd(1e-8, Vector3d(1, 2, 3).normalized())),
      Quaterniond(Eigen::AngleAxisd(M_PI - 1e-7, Vector3d(-1, 0.5, 2).normalized()))};
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (int i = 0; i < 20; ++i)
    qs.push_back(Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized());
  return qs;
}

TEST(InstancePose, ColumnMajorMatrixIsTheRotationAndTranslation) {
  for (const Quaterniond& q : testRotations()) {
    const Vector3d p(0.5, -2.0, 3.25);
    const std::array<float, 12> m = render::columnMajor3x4(pose(q, p));
    EXPECT_TRUE(linearPart(m).isApprox(q.toRotationMatrix().cast<float>(), 1e-6f))
        << q.coeffs().transpose();
    EXPECT_TRUE(translationPart(m).isApprox(p.cast<float>(), 1e-7f));
    // q and -q are the same rotation: the same matrix, bit for bit.
    const Quaterniond minus_q(-q.w(), -q.x(), -q.y(), -q.z());
    const std::array<float, 12> m2 = render::columnMajor3x4(pose(minus_q, p));
    for (std::size_t i = 0; i < 12; ++i) EXPECT_NEAR(m[i], m2[i], 1e-7f) << i;
  }
}

TEST(InstancePose, NormalMatrixOfARotationIsTheRotation) {
  for (const Quaterniond& q : testRotations()) {
    const std::array<float, 12> m = render::columnMajor3x4(pose(q, Vector3d(1, 2, 3)));
    EXPECT_TRUE(render::normalMatrix(m).isApprox(linearPart(m), 1e-5f));
  }
}

TEST(InstancePose, NormalMatrixIsTheInverseTransposeAndIdentityWhenSingular) {
  const Matrix3f a = (Eigen::Vector3f(2.0f, 0.5f, 4.0f)).asDiagonal();
  const Matrix3f n = render::normalMatrix(a);
  EXPECT_TRUE(n.isApprox(Matrix3f(Eigen::Vector3f(0.5f, 2.0f, 0.25f).asDiagonal())));
  // A tangent t of a surface with normal nrm stays perpendicular: (A t) . (N nrm) = 0.
  const Vector3f t(1, 1, 0), nrm(1, -1, 0.3f);
  ASSERT_NEAR(t.dot(nrm), 0.0f, 1e-6f);
  const Matrix3f b = Eigen::AngleAxisf(0.7f, Vector3f(0, 0, 1)).toRotationMatrix() * a;
  EXPECT_NEAR((b * t).dot(render::normalMatrix(b) * nrm), 0.0f, 1e-5f);
  EXPECT_TRUE(render::normalMatrix(Matrix3f::Zero()).isIdentity());
  Matrix3f bad = Matrix3f::Identity();
  bad(1, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(render::normalMatrix(bad).isIdentity());
}

TEST(InstancePose, CheckedPoseNormalizesAndRefusesBadPoses) {
  const render::Pose p = render::checkedPose(pose(Quaterniond(2, 0, 0, 0), Vector3d(1, 2, 3)), 1.5);
  EXPECT_DOUBLE_EQ(p.rotation.norm(), 1.0);
  EXPECT_EQ(p.position, Vector3d(1, 2, 3));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(render::checkedPose(pose(Quaterniond(nan, 0, 0, 0), Vector3d::Zero()), 0),
               render::InputError);
  EXPECT_THROW(render::checkedPose(pose(Quaterniond(1e-8, 0, 0, 0), Vector3d::Zero()), 0),
               render::InputError);
  EXPECT_THROW(render::checkedPose(pose(Quaterniond::Identity(), Vector3d(0, nan, 0)), 0),
               render::InputError);
  EXPECT_THROW(render::checkedPose(pose(Quaterniond::Identity(), Vector3d(0, 0, 2e12)), 0),
               render::InputError);
  try {
    render::checkedPose(pose(Quaterniond::Identity(), Vector3d(0, nan, 0)), 2.5);
  } catch (const render::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t = 2.5"), std::string::npos) << e.what();
  }
}

TEST(DirectionMath, SafeNormalizeTinyAndDegenerate) {
  const Vector3f fallback(0, 0, -1);
  EXPECT_TRUE(render::safeNormalize(Vector3f(3, 0, 4), fallback).isApprox(Vector3f(0.6f, 0, 0.8f)));
  EXPECT_TRUE(render::safeNormalize(Vector3f(1e-8f, 0, 0), fallback)
                  .isApprox(Vector3f(1, 0, 0)));  // |v|^2 = 1e-16
  EXPECT_EQ(render::safeNormalize(Vector3f(1e-16f, 0, 0), fallback),
            fallback);  // |v|^2 below 1e-30
  EXPECT_EQ(render::safeNormalize(Vector3f::Zero(), fallback), fallback);
  EXPECT_EQ(render::safeNormalize(Vector3f(std::numeric_limits<float>::infinity(), 0, 0), fallback),
            fallback);
}

TEST(DirectionMath, OrthonormalBasisForAnyUnitNormal) {
  std::vector<Vector3f> normals = {Vector3f(0, 0, 1), Vector3f(0, 0, -1), Vector3f(1, 0, 0),
                                   Vector3f(0, -1e-8f, -1).normalized(),
                                   Vector3f(1e-8f, 0, 1).normalized()};
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  for (int i = 0; i < 50; ++i) normals.push_back(Vector3f(g(rng), g(rng), g(rng)).normalized());
  for (const Vector3f& n : normals) {
    Vector3f b1, b2;
    render::orthonormalBasis(n, b1, b2);
    EXPECT_NEAR(b1.norm(), 1.0f, 1e-5f) << n.transpose();
    EXPECT_NEAR(b2.norm(), 1.0f, 1e-5f) << n.transpose();
    EXPECT_NEAR(b1.dot(b2), 0.0f, 1e-5f) << n.transpose();
    EXPECT_NEAR(b1.dot(n), 0.0f, 1e-5f) << n.transpose();
    EXPECT_NEAR(b2.dot(n), 0.0f, 1e-5f) << n.transpose();
    EXPECT_NEAR(b1.cross(b2).dot(n), 1.0f, 1e-5f) << n.transpose();  // right-handed (b1, b2, n)
  }
}

TEST(Shade, LambertSumOfShadingOptions) {
  render::ShadingOptions s;
  render::SampleHit h;
  h.dir = Vector3f(0, 0, 1);
  h.ns = Vector3f(0, 0.6f, -0.8f);  // cos to the eye 0.8
  h.albedo = Vector3f(0.5f, 1.0f, 0.25f);
  h.key_cos = 0.5f;
  const float lit = s.headlight * 0.8f + s.key * 0.5f + s.ambient;
  EXPECT_TRUE(render::shade(s, h, 1.0f).isApprox(lit * h.albedo));
  // Shadowed, half occluded, behind a ghost that lets 40 % through.
  h.visible = 0.0f;
  h.ao_open = 0.5f;
  EXPECT_TRUE(render::shade(s, h, 0.4f)
                  .isApprox((0.4f * (s.headlight * 0.8f + 0.5f * s.ambient)) * h.albedo));
  // Seen from behind the shading normal: no headlight term.
  h.ns = -h.ns;
  h.visible = 1.0f;
  h.ao_open = 1.0f;
  EXPECT_TRUE(render::shade(s, h, 1.0f).isApprox((s.key * 0.5f + s.ambient) * h.albedo));
  // visible = ao_open = weight = 1 give exactly the unshadowed sum (the unstaged path's pixels).
  const float light =
      s.headlight * std::max(0.0f, -h.ns.dot(h.dir)) + s.key * h.key_cos + s.ambient;
  const Vector3f exact = light * h.albedo;
  EXPECT_EQ(render::shade(s, h, 1.0f), exact);
}

TEST(CameraRay, SetsAnUnboundedRayWithNoHit) {
  RTCRayHit r;
  std::memset(&r, 0x5a, sizeof(r));
  render::setCameraRay(r, Vector3f(1, 2, 3), Vector3f(0, 0.6f, 0.8f), 0.25f, 17u);
  EXPECT_EQ(r.ray.org_x, 1.0f);
  EXPECT_EQ(r.ray.org_y, 2.0f);
  EXPECT_EQ(r.ray.org_z, 3.0f);
  EXPECT_EQ(r.ray.dir_y, 0.6f);
  EXPECT_EQ(r.ray.dir_z, 0.8f);
  EXPECT_EQ(r.ray.dir_x, 0.0f);
  EXPECT_EQ(r.ray.tnear, 0.0f);
  EXPECT_EQ(r.ray.tfar, std::numeric_limits<float>::infinity());
  EXPECT_EQ(r.ray.time, 0.25f);
  EXPECT_EQ(r.ray.mask, 0xffffffffu);
  EXPECT_EQ(r.ray.id, 17u);
  EXPECT_EQ(r.ray.flags, 0u);
  EXPECT_EQ(r.hit.geomID, RTC_INVALID_GEOMETRY_ID);
  EXPECT_EQ(r.hit.instID[0], RTC_INVALID_GEOMETRY_ID);
}

}  // namespace
