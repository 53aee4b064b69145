// Golden images that verify interpolation itself (issue 13): for every method of
// dq::PoseInterpolator, on keyframes with large rotations, a near-pi step and antipodal sign
// flips (interpolation_scenes.h), (a) the sphere view of the rotation curve and (b) spot strobed
// at 12 in-between poses, compared with references in tests/data/golden (golden_compare.h:
// 0.016 per channel, 0.1 % of the pixels per image). Then two checks that the comparison can
// see what matters:
//  - every pair of methods differs in at least one of its two references by more than the
//    tolerance (NLERP / SLERP / ScLERP share arcs: the equal-time dots and the strobe tell them
//    apart);
//  - curves with deliberate bugs (the long way round on the near-pi step; no sign alignment of
//    the input keys) render images the comparison rejects.
// Regenerate: DQPOSE_UPDATE_GOLDEN=1 build/bin/render_tests --gtest_filter='GoldenInterpolation*',
// then run the same without DQPOSE_UPDATE_GOLDEN (the set checks are skipped while references are
// written).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dq/quaternion.h"
#include "dq/slerp.h"
#include "golden_compare.h"
#include "interpolation_scenes.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using test::Comparison;

TEST(GoldenInterpolationKeys, HaveLargeRotationsANearPiStepAndAntipodalSignFlips) {
  const test::Keyframes keys = test::goldenKeyframes();
  ASSERT_EQ(keys.t_s.size(), 6u);
  std::vector<double> step_deg;
  int flips = 0;
  for (std::size_t i = 1; i < keys.t_s.size(); ++i) {
    const double dot = keys.rotation[i].coeffs().dot(keys.rotation[i - 1].coeffs());
    flips += dot < 0 ? 1 : 0;
    step_deg.push_back(2 * std::acos(std::min(1.0, std::abs(dot))) * 180 / M_PI);
  }
  EXPECT_EQ(flips, 2) << "key 3 is given as -q: the input flips sign twice";
  EXPECT_NEAR(step_deg[2], 172.0, 1e-9) << "the near-pi step";
  for (double d : step_deg) EXPECT_GE(d, 100.0) << "every step is a large rotation";
}

class GoldenInterpolation : public ::testing::TestWithParam<test::GoldenMethod> {};

TEST_P(GoldenInterpolation, SphereViewAndStrobe) {
  const test::GoldenMethod& m = GetParam();
  const test::Keyframes keys = test::goldenKeyframes();
  const render::PoseSampler sampler = test::interpolatedSampler(keys, m.options);
  test::expectMatchesGolden("interp_" + m.name + "_sphere",
                            test::sphereImage(keys, sampler, m.label), test::goldenOutput());
  test::expectMatchesGolden("interp_" + m.name + "_strobe", test::strobeImage(keys, sampler),
                            test::goldenOutput());
}

INSTANTIATE_TEST_SUITE_P(GoldenInterpolationMethods, GoldenInterpolation,
                         ::testing::ValuesIn(test::goldenMethods()),
                         [](const ::testing::TestParamInfo<test::GoldenMethod>& p) {
                           return p.param.name;
                         });

TEST(GoldenInterpolationSet, EveryPairOfMethodsDiffersInAtLeastOneImage) {
  // On the references themselves: the golden set must tell every two methods apart.
  if (test::updatingGolden())
    GTEST_SKIP() << "references are being rewritten: run again without DQPOSE_UPDATE_GOLDEN";
  const std::vector<test::GoldenMethod> methods = test::goldenMethods();
  for (std::size_t i = 0; i < methods.size(); ++i) {
    for (std::size_t j = i + 1; j < methods.size(); ++j) {
      std::string seen;
      bool differ = false;
      for (const char* kind : {"sphere", "strobe"}) {
        const Comparison c = test::compareWithReference(
            test::goldenPath("interp_" + methods[i].name + "_" + kind),
            test::goldenPath("interp_" + methods[j].name + "_" + kind), "");
        ASSERT_EQ(c.error, "") << methods[i].name << " / " << methods[j].name << " " << kind;
        seen += std::string(" ") + kind + ": " + std::to_string(c.nfail) + " failing pixels;";
        differ = differ || !c.ok;
      }
      EXPECT_TRUE(differ) << methods[i].name << " and " << methods[j].name
                          << " look the same within the tolerance:" << seen;
      std::printf("%-14s %-14s%s\n", methods[i].name.c_str(), methods[j].name.c_str(),
                  seen.c_str());
    }
  }
}

/// Renders both pictures of `wrong` and compares them with the references of `method`: each must
/// fail, by far more pixels than the tolerance allows (writes them to the output folder).
void expectRejected(const std::string& tag, const render::PoseSampler& wrong,
                    const std::string& method) {
  if (test::updatingGolden())
    GTEST_SKIP() << "references are being rewritten: run again without DQPOSE_UPDATE_GOLDEN";
  const test::Keyframes keys = test::goldenKeyframes();
  const std::filesystem::path out = DQPOSE_RENDER_TEST_OUTPUT_DIR;
  std::filesystem::create_directories(out);
  const struct {
    const char* kind;
    render::Image image;
  } pictures[] = {{"sphere", test::sphereImage(keys, wrong, method)},
                  {"strobe", test::strobeImage(keys, wrong)}};
  for (const auto& p : pictures) {
    const std::string actual = (out / (tag + "_" + p.kind + ".png")).string();
    render::writeImage(actual, p.image, test::goldenOutput());
    const Comparison c =
        test::compareWithReference(actual, test::goldenPath("interp_" + method + "_" + p.kind),
                                   (out / (tag + "_" + p.kind + "_diff.png")).string());
    ASSERT_EQ(c.error, "") << tag << " " << p.kind;
    EXPECT_FALSE(c.ok) << tag << " " << p.kind << ": a wrong curve passed the comparison";
    EXPECT_GT(static_cast<double>(c.nfail), 5 * test::kFailFraction * c.pixels)
        << tag << " " << p.kind << ": " << c.nfail
        << " failing pixels, not far beyond the tolerance";
  }
}

TEST(GoldenInterpolationRejects, SlerpTheLongWayOnTheNearPiStep) {
  // The bug of a wrong branch near pi: segment 2 -> 3 (172 degrees) taken the other way round
  // (188 degrees), every other segment as slerp takes it.
  const test::Keyframes keys = test::goldenKeyframes();
  dq::PoseInterpolatorOptions slerp;
  slerp.method = dq::InterpolationMethod::kSlerp;
  const dq::PoseInterpolator<double> right(keys.t_s, keys.rotation, keys.position, slerp);
  const render::PoseSampler wrong = [&right](double t) {
    const std::size_t s = right.segment(t);
    const double u =
        std::clamp((t - right.keyTime(s)) / (right.keyTime(s + 1) - right.keyTime(s)), 0.0, 1.0);
    const dq::Path path = s == 2 ? dq::Path::kLong : dq::Path::kShortest;
    return test::makePose(dq::slerp(right.keyRotation(s), right.keyRotation(s + 1), u, path),
                          (1 - u) * right.keyPosition(s) + u * right.keyPosition(s + 1));
  };
  // The bug is real: halfway along segment 2 the two curves are far apart.
  EXPECT_GT(wrong(2.5).rotation.angularDistance(right.evaluate(2.5).rotation), 1.0);
  expectRejected("wrong_slerp_long_path", wrong, "slerp");
}

TEST(GoldenInterpolationRejects, NlerpWithoutSignAlignment) {
  // The bug of dropping the sign alignment: NLERP blends the input quaternions as given, so the
  // segments into and out of the flipped key 3 pass near the zero quaternion (and the long way).
  const test::Keyframes keys = test::goldenKeyframes();
  const render::PoseSampler wrong = [keys](double t) {
    t = std::clamp(t, keys.t_s.front(), keys.t_s.back());
    const std::size_t s = std::min<std::size_t>(static_cast<std::size_t>(t), keys.t_s.size() - 2);
    const double u = t - keys.t_s[s];
    const Eigen::Vector4d c =
        (1 - u) * keys.rotation[s].coeffs() + u * keys.rotation[s + 1].coeffs();
    return test::makePose(dq::quatFromCoeffs(Eigen::Vector4d(c.normalized())),
                          (1 - u) * keys.position[s] + u * keys.position[s + 1]);
  };
  expectRejected("wrong_nlerp_no_sign_alignment", wrong, "nlerp");
}

}  // namespace
