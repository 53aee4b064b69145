// The keyframe (Bessel) tangents' reach limit and SQUAD's refusal of opposite inner points
// (issue 12, defect 5): a key 1 ns after the previous one must not throw the C1 curves (cubic
// R3, SQUAD, cubic Bezier) far out, and keys 180 degrees apart must not give SQUAD's
// non-unit quaternions.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <span>
#include <stdexcept>
#include <vector>

#include "dq/bezier.h"
#include "dq/cubic_r3.h"
#include "dq/squad.h"

using namespace dqpose;

namespace {

using Qd = Eigen::Quaterniond;
using V3 = Eigen::Vector3d;

/// The unlimited Bessel tangents (the formula of detail/keyframe_tangents.h without the limit).
std::vector<V3> plainBessel(const std::vector<V3>& p, const std::vector<double>& t) {
  const std::size_t n = p.size();
  std::vector<V3> m(n);
  m[0] = (p[1] - p[0]) / (t[1] - t[0]);
  m[n - 1] = (p[n - 1] - p[n - 2]) / (t[n - 1] - t[n - 2]);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double ha = t[i] - t[i - 1], hb = t[i + 1] - t[i];
    const V3 ca = (p[i] - p[i - 1]) / ha, cb = (p[i + 1] - p[i]) / hb;
    m[i] = (hb * ca + ha * cb) / (ha + hb);
  }
  return m;
}

/// A circle of radius 1 at 10 Hz (keys within 1.4 m of the origin, z = 0.1), key `moved` shifted
/// to 1 ns after its predecessor (its position kept: a 0.3 m step in 1 ns).
struct NanosecondKeys {
  std::vector<double> t;
  std::vector<V3> p;
  std::vector<Qd> q;
};
NanosecondKeys nanosecondKeys(int n, int moved) {
  NanosecondKeys k;
  for (int i = 0; i < n; ++i) {
    k.t.push_back(i == moved ? 0.1 * (i - 1) + 1e-9 : 0.1 * i);
    k.p.emplace_back(std::cos(0.3 * i), std::sin(0.3 * i), 0.1);
    k.q.emplace_back(Eigen::AngleAxisd(0.3 * i, V3(0.2, 0.3, 1.0).normalized()));
  }
  return k;
}

TEST(KeyframeTangents, BesselWhereNeighbouringIntervalsDifferAtMost3x) {
  // Random steps with every neighbour ratio <= 3: the tangents are the plain Bessel ones, bit for
  // bit.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> step(0.05, 0.15), coord(-2.0, 2.0);
  std::vector<double> t{0.0};
  std::vector<V3> p;
  for (int i = 0; i < 200; ++i) {
    t.push_back(t.back() + step(rng));
    p.emplace_back(coord(rng), coord(rng), coord(rng));
  }
  p.emplace_back(coord(rng), coord(rng), coord(rng));
  const std::vector<V3> m = dq::keyframeVelocities<double>(p, t);
  const std::vector<V3> ref = plainBessel(p, t);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(m[i], ref[i]) << i;
}

TEST(KeyframeTangents, ReachIsLimitedNextToANanosecondInterval) {
  const NanosecondKeys k = nanosecondKeys(12, 6);
  const std::vector<V3> plain = plainBessel(k.p, k.t);
  const std::vector<V3> m = dq::keyframeVelocities<double>(k.p, k.t);
  // Without the limit the handles next to the 1 ns interval reach ~1e7 m.
  EXPECT_GT(0.1 * plain[5].norm() / 3.0, 1e6);
  for (std::size_t i = 1; i + 1 < k.p.size(); ++i) {
    const double ha = k.t[i] - k.t[i - 1], hb = k.t[i + 1] - k.t[i];
    const double chords = std::hypot((k.p[i] - k.p[i - 1]).norm(), (k.p[i + 1] - k.p[i]).norm());
    EXPECT_LE(std::max(ha, hb) * m[i].norm(), 3.0 * chords * (1 + 1e-12)) << i;
    // Direction kept.
    EXPECT_NEAR(m[i].normalized().dot(plain[i].normalized()), 1.0, 1e-12) << i;
  }
  // Far from the short interval nothing changes.
  for (std::size_t i : {1, 2, 3, 9, 10}) EXPECT_EQ(m[i], plain[i]) << i;
}

TEST(KeyframeTangents, CurvesStayNearTheKeysWithANanosecondKey) {
  const NanosecondKeys k = nanosecondKeys(12, 6);
  const dq::CubicR3Curve<double> pos(std::span<const V3>(k.p), k.t);
  const dq::SquadCurve<double> squad(std::span<const Qd>(k.q), k.t);
  const dq::CubicBezierQuaternionCurve<double> bezier(std::span<const Qd>(k.q), k.t);
  double max_radius = 0, max_rate_squad = 0, max_rate_bezier = 0;
  for (std::size_t s = 0; s < pos.segmentCount(); ++s) {
    for (int j = 0; j <= 100; ++j) {
      const double u = j / 100.0;
      const dq::R3State<double> st = pos.state(s, u);
      ASSERT_TRUE(st.position.allFinite() && st.velocity.allFinite());
      max_radius = std::max(max_radius, st.position.norm());
      if (pos.duration(s) < 1e-6) continue;  // the 1 ns segment itself moves 0.3 m in 1 ns
      const dq::RotationState<double> a = squad.state(s, u), b = bezier.state(s, u);
      EXPECT_NEAR(a.q.norm(), 1.0, 1e-12);
      EXPECT_NEAR(b.q.norm(), 1.0, 1e-12);
      max_rate_squad = std::max(max_rate_squad, a.omega_body.norm());
      max_rate_bezier = std::max(max_rate_bezier, b.omega_body.norm());
    }
  }
  // Keys within 1.005 m of the origin, steps of 0.3 m / 0.3 rad: the curve stays within a few
  // chords (before the limit: ~1e7 m and ~1e7 rad/s).
  EXPECT_LT(max_radius, 2.0);
  EXPECT_LT(max_rate_squad, 40.0);
  EXPECT_LT(max_rate_bezier, 40.0);
}

TEST(KeyframeTangents, JetDerivativesThroughTheLimit) {
  using Jet = ceres::Jet<double, 1>;
  const NanosecondKeys k = nanosecondKeys(10, 5);
  std::vector<dq::Vector3<Jet>> pj;
  for (std::size_t i = 0; i < k.p.size(); ++i) pj.push_back(k.p[i].cast<Jet>());
  pj[4].x().v[0] = 1.0;  // d/dx of the key before the 1 ns interval
  const std::vector<dq::Vector3<Jet>> m = dq::keyframeVelocities<Jet>(pj, k.t);
  const double h = 1e-7;
  std::vector<V3> pp = k.p, pm = k.p;
  pp[4].x() += h;
  pm[4].x() -= h;
  const std::vector<V3> mp = dq::keyframeVelocities<double>(pp, k.t),
                        mm = dq::keyframeVelocities<double>(pm, k.t);
  for (int i : {3, 4, 5}) {
    const V3 fd = (mp[i] - mm[i]) / (2 * h);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(m[i][r].a, dq::keyframeVelocities<double>(k.p, k.t)[i][r], 1e-12);
      EXPECT_NEAR(m[i][r].v[0], fd[r], 1e-5 * (1 + std::abs(fd[r]))) << i << " " << r;
    }
  }
}

TEST(SquadCurve, RefusesKeysHalfATurnApartTurningBackAndForth) {
  // q alternating between identity and a half turn about x, every 0.1 s.
  std::vector<double> t;
  std::vector<Qd> q;
  for (int i = 0; i < 11; ++i) {
    t.push_back(0.1 * i);
    q.push_back(i % 2 == 0 ? Qd::Identity() : Qd(0.0, 1.0, 0.0, 0.0));
  }
  EXPECT_THROW(dq::SquadCurve<double>(std::span<const Qd>(q), t), std::invalid_argument);
  // Bezier takes them: unit everywhere, the keys exactly.
  const dq::CubicBezierQuaternionCurve<double> bezier(std::span<const Qd>(q), t);
  for (std::size_t s = 0; s + 1 < q.size(); ++s) {
    for (int j = 0; j <= 20; ++j)
      EXPECT_NEAR(bezier.evaluate(s, j / 20.0).norm(), 1.0, 1e-12) << s << " " << j;
    EXPECT_NEAR(std::abs(bezier.evaluate(s, 0.0).dot(q[s])), 1.0, 1e-15);
  }
  // 179 degrees apart is well defined: unit quaternions, no refusal.
  for (int i = 1; i < 11; i += 2) q[i] = Qd(Eigen::AngleAxisd(179.0 * M_PI / 180.0, V3::UnitX()));
  const dq::SquadCurve<double> squad(std::span<const Qd>(q), t);
  for (std::size_t s = 0; s < squad.segmentCount(); ++s) {
    for (int j = 0; j <= 20; ++j)
      EXPECT_NEAR(squad.evaluate(s, j / 20.0).norm(), 1.0, 1e-12) << s << " " << j;
  }
}

}  // namespace
