// Tests of dq/hemisphere.h: alignment to a reference and of sequences (every consecutive dot
// >= 0, rotations unchanged, flip counts, ties at dot = 0), float and Jet instantiations.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "dq/exp_log.h"
#include "dq/hemisphere.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using Qd = Eigen::Quaterniond;

TEST(Hemisphere, AlignedTo) {
  const Qd r = dq::quatExp(Eigen::Vector3d(0.1, 0.2, 0.3));
  const Qd q = dq::quatExp(Eigen::Vector3d(-0.5, 0.2, 1.0));
  EXPECT_EQ(dq::alignedTo(q, r).coeffs(), q.coeffs());
  EXPECT_EQ(dq::alignedTo(dq::negated(q), r).coeffs(), q.coeffs());
  // Tie: q . r = 0 keeps q.
  const Qd a = Qd::Identity(), b = dq::quatFromXyzw(1.0, 0.0, 0.0, 0.0);
  EXPECT_EQ(dq::alignedTo(b, a).coeffs(), b.coeffs());
  EXPECT_EQ(dq::alignedTo(dq::negated(b), a).coeffs(), dq::negated(b).coeffs());
}

TEST(Hemisphere, SequenceAndReference) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Qd> qs = {test::randomQuat(rng)};
  for (int i = 1; i < 200; ++i)
    qs.push_back(qs.back() * dq::quatExp(Eigen::Vector3d(0.5 * test::randomUnit(rng))));
  std::vector<Qd> flipped = qs;
  std::size_t expected_flips = 0;
  for (std::size_t i = 1; i < flipped.size(); ++i) {
    if (u(rng) < 0.4) flipped[i] = dq::negated(flipped[i]);
  }
  std::vector<Qd> aligned = flipped;
  const std::size_t flips = dq::alignSequence(aligned);
  for (std::size_t i = 1; i < aligned.size(); ++i) {
    EXPECT_GE(aligned[i].dot(aligned[i - 1]), 0.0);
    EXPECT_TRUE(test::sameRotation(aligned[i], flipped[i], 0.0));
    if (aligned[i].coeffs() != flipped[i].coeffs()) ++expected_flips;
  }
  EXPECT_EQ(flips, expected_flips);
  EXPECT_EQ(aligned[0].coeffs(), flipped[0].coeffs());
  // The steps are < pi/2 (4D angle < pi/4): aligning the flipped copy restores the original walk.
  for (std::size_t i = 0; i < qs.size(); ++i) EXPECT_EQ(aligned[i].coeffs(), qs[i].coeffs());
  const std::vector<Qd> copy = dq::alignedSequence(std::span<const Qd>(flipped));
  for (std::size_t i = 0; i < qs.size(); ++i) EXPECT_EQ(copy[i].coeffs(), qs[i].coeffs());
  // Alignment to a reference.
  const Qd ref = test::randomQuat(rng);
  std::vector<Qd> to_ref = flipped;
  const std::size_t n_ref = dq::alignToReference(to_ref, ref);
  std::size_t count = 0;
  for (std::size_t i = 0; i < to_ref.size(); ++i) {
    EXPECT_GE(to_ref[i].dot(ref), 0.0);
    if (to_ref[i].coeffs() != flipped[i].coeffs()) ++count;
  }
  EXPECT_EQ(n_ref, count);
  // Empty and single sequences.
  std::vector<Qd> empty;
  EXPECT_EQ(dq::alignSequence(empty), 0u);
  std::vector<Qd> one = {dq::negated(ref)};
  EXPECT_EQ(dq::alignSequence(one), 0u);
}

TEST(Hemisphere, FloatAndJet) {
  std::vector<Eigen::Quaternionf> f = {Eigen::Quaternionf::Identity(),
                                       dq::negated(Eigen::Quaternionf::Identity())};
  EXPECT_EQ(dq::alignSequence(f), 1u);
  EXPECT_EQ(f[1].w(), 1.0f);
  using J = ceres::Jet<double, 2>;
  std::vector<Eigen::Quaternion<J>> j = {dq::quatIdentity<J>(), dq::negated(dq::quatIdentity<J>())};
  j[1].w().v[0] = 1.0;
  EXPECT_EQ(dq::alignSequence(j), 1u);
  EXPECT_EQ(j[1].w().a, 1.0);
  EXPECT_EQ(j[1].w().v[0], -1.0);  // the derivative part flips with the value
}

}  // namespace
