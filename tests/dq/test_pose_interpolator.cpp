// Tests of dq/pose_interpolator.h, over every method: passage through the keyframes (bit for
// bit at the key times, 1e-12 one ulp either side), sign-flip invariance (bit for bit),
// screw motion reproduced exactly by sclerp and not by slerp, C1 / C2 continuity of squad,
// bezier and bspline (and the jumps of the per-segment methods, so the checks can fail),
// analytic velocities vs central differences, the segment search against std::upper_bound,
// edge cases (one or two keyframes, keys q / -q, keys near pi apart, tiny motions, clamping),
// option names and refusals, float and ceres::Jet instantiations.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dq/dual_quaternion.h"
#include "dq/exp_log.h"
#include "dq/pose_interpolator.h"
#include "support/interpolation_names.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using dq::InterpolationMethod;
using dq::PoseInterpolator;
using dq::PoseInterpolatorOptions;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Pose = dq::InterpolatedPose<double>;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Keys {
  std::vector<double> t;
  std::vector<Quaterniond> q;
  std::vector<Vector3d> p;
};

/// Smooth motion at non-uniform times (steps 0.05 .. 0.15 s) in [0, ~n/10] s, about 1 rad/s
/// and 1 m/s, with random key signs.
Keys smoothKeys(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(0.05, 0.15);
  std::bernoulli_distribution flip(0.5);
  Keys k;
  double t = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vector3d phi(std::sin(1.1 * t) + 0.3 * t, 0.8 * std::cos(0.7 * t),
                       0.5 * std::sin(1.9 * t + 0.4));
    Quaterniond q = dq::quatExp(phi);
    if (flip(rng)) q = dq::negated(q);
    k.t.push_back(t);
    k.q.push_back(q);
    k.p.emplace_back(std::sin(0.9 * t), std::cos(1.3 * t) - 1.0, 0.4 * t + 0.2 * std::sin(2.3 * t));
    t += step(rng);
  }
  return k;
}

PoseInterpolatorOptions optionsFor(InterpolationMethod m, int order = 4,
                                   dq::PoseCoupling coupling = dq::PoseCoupling::kSplit) {
  PoseInterpolatorOptions o;
  o.method = m;
  o.order = order;
  o.coupling = coupling;
  return o;
}

PoseInterpolatorOptions splineOptions(int order, dq::PoseCoupling coupling) {
  return optionsFor(InterpolationMethod::kBSpline, order, coupling);
}

constexpr std::array<dq::PoseCoupling, 2> kCouplings = {dq::PoseCoupling::kSplit,
                                                        dq::PoseCoupling::kDualQuaternion};

/// Every method; the B-spline in orders 2..8, split and dual-quaternion coupled.
std::vector<PoseInterpolatorOptions> allConfigurations() {
  std::vector<PoseInterpolatorOptions> out;
  for (InterpolationMethod m : dq::kInterpolationMethods) {
    if (m != InterpolationMethod::kBSpline) out.push_back(optionsFor(m));
  }
  for (dq::PoseCoupling c : kCouplings) {
    for (int k = 2; k <= 8; ++k) out.push_back(splineOptions(k, c));
  }
  return out;
}

std::string name(const PoseInterpolatorOptions& o) {
  std::string s = test::methodName(o.method);
  if (o.method == InterpolationMethod::kBSpline) {
    s += std::string(" ") + test::couplingName(o.coupling) + " order " + std::to_string(o.order);
  }
  return s;
}

PoseInterpolator<double> build(const Keys& k, const PoseInterpolatorOptions& o) {
  return PoseInterpolator<double>(k.t, k.q, k.p, o);
}

TEST(PoseInterpolator, Continuity) {
  EXPECT_EQ(dq::interpolationContinuity(InterpolationMethod::kSlerp), 0);
  EXPECT_EQ(dq::interpolationContinuity(InterpolationMethod::kBezier), 1);
  EXPECT_EQ(dq::interpolationContinuity(InterpolationMethod::kBSpline, 6), 4);
}

TEST(PoseInterpolator, ExactAtKeyframesAndWithin1e12OneUlpAway) {
  const Keys k = smoothKeys(40, 1);
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> f = build(k, o);
    if (o.method == InterpolationMethod::kBSpline) {
      EXPECT_TRUE(f.solveReport().converged);
    }
    for (std::size_t i = 0; i < k.t.size(); ++i) {
      const Pose at = f.evaluate(k.t[i]);
      EXPECT_TRUE(test::sameRotation(at.rotation, k.q[i], 0.0)) << i;  // bit for bit, up to sign
      EXPECT_EQ(at.position, k.p[i]) << i;
      EXPECT_EQ(at.rotation.coeffs(), f.keyRotation(i).coeffs()) << i;
      // One ulp either side: the curves of both neighbouring segments reach the key.
      for (double dir : {-kInf, kInf}) {
        if ((i == 0 && dir < 0) || (i + 1 == k.t.size() && dir > 0)) continue;
        const Pose near = f.evaluate(std::nextafter(k.t[i], dir));
        EXPECT_LE(test::angleBetween(near.rotation, k.q[i]), 1e-12L) << i << " " << dir;
        EXPECT_LE((near.position - k.p[i]).norm(), 1e-12) << i << " " << dir;
      }
    }
  }
}

TEST(PoseInterpolator, SignFlipsNeverChangeTheOutput) {
  Keys a = smoothKeys(30, 2);
  Keys b = a;
  std::mt19937_64 rng(3);
  std::bernoulli_distribution flip(0.5);
  for (Quaterniond& q : b.q) {
    if (flip(rng)) q = dq::negated(q);
  }
  b.q[0] = dq::negated(a.q[0]);  // the first key too
  // A key exactly a half-turn from its predecessor (q . q_prev = 0): the tie goes to the canonical
  // sign.
  a.q[9] = dq::quatFromXyzw(0.6, 0.0, 0.0, 0.8);
  a.q[10] = dq::quatFromXyzw(0.0, 0.6, 0.8, 0.0);
  b.q[9] = a.q[9];
  b.q[10] = dq::negated(a.q[10]);
  ASSERT_EQ(a.q[10].coeffs().dot(a.q[9].coeffs()), 0.0);
  std::uniform_real_distribution<double> when(a.t.front(), a.t.back());
  std::vector<double> queries(a.t.begin(), a.t.end());
  for (int j = 0; j < 200; ++j) queries.push_back(when(rng));
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> fa = build(a, o), fb = build(b, o);
    for (double t : queries) {
      const Pose pa = fa.evaluate(t, 1), pb = fb.evaluate(t, 1);
      ASSERT_EQ(pa.rotation.coeffs(), pb.rotation.coeffs()) << t;
      ASSERT_EQ(pa.position, pb.position) << t;
      ASSERT_EQ(pa.angular_velocity, pb.angular_velocity) << t;
      ASSERT_EQ(pa.velocity, pb.velocity) << t;
    }
  }
}

TEST(PoseInterpolator, OutputIsUnitAndContinuousInSign) {
  const Keys k = smoothKeys(40, 4);
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> f = build(k, o);
    Quaterniond prev = f.evaluate(k.t.front()).rotation;
    for (double t = k.t.front(); t <= k.t.back(); t += 1e-3) {
      const Quaterniond q = f.evaluate(t).rotation;
      ASSERT_LE(std::abs(q.norm() - 1.0), 2 * DBL_EPSILON) << t;
      ASSERT_GT(q.coeffs().dot(prev.coeffs()), 0.99)
          << t;  // no sign jump between neighbouring samples
      prev = q;
    }
  }
}

TEST(PoseInterpolator, ScrewMotionExactForSclerpNotForSlerp) {
  // T(t) = T0 exp(t xi): a constant twist (rotation about a fixed line with a slide along it).
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.4, -0.2, 0.9, 0.7, -1.1, 0.5;  // [v; omega]
  const dq::DualQuaterniond T0 = dq::DualQuaterniond::fromRotationTranslation(
      dq::quatFromXyzw(0.2, -0.1, 0.3, 0.9).normalized(), Vector3d(1.0, -2.0, 0.5));
  auto screw = [&](double t) {
    return T0 * dq::DualQuaterniond::exp(Eigen::Matrix<double, 6, 1>(t * xi));
  };
  Keys k;
  for (double t : {0.0, 0.3, 0.45, 1.0, 1.2, 1.9, 2.5}) {
    k.t.push_back(t);
    k.q.push_back(screw(t).rotation());
    k.p.push_back(screw(t).translation());
  }
  const PoseInterpolator<double> sc = build(k, optionsFor(InterpolationMethod::kSclerp));
  const PoseInterpolator<double> sl = build(k, optionsFor(InterpolationMethod::kSlerp));
  double sclerp_pos = 0, sclerp_rot = 0, slerp_pos = 0, slerp_rot = 0;
  Eigen::Vector3d sclerp_vel_err = Vector3d::Zero();
  for (double t = 0.0; t <= 2.5; t += 0.01) {
    const dq::DualQuaterniond want = screw(t);
    const Pose a = sc.evaluate(t, 1), b = sl.evaluate(t, 1);
    sclerp_pos = std::max(sclerp_pos, (a.position - want.translation()).norm());
    sclerp_rot =
        std::max(sclerp_rot, static_cast<double>(test::angleBetween(a.rotation, want.rotation())));
    slerp_pos = std::max(slerp_pos, (b.position - want.translation()).norm());
    slerp_rot =
        std::max(slerp_rot, static_cast<double>(test::angleBetween(b.rotation, want.rotation())));
    // The body twist is xi everywhere: omega_body = omega, R^T dp/dt = v.
    sclerp_vel_err = sclerp_vel_err.cwiseMax((a.angular_velocity - xi.tail<3>()).cwiseAbs());
    sclerp_vel_err =
        sclerp_vel_err.cwiseMax((a.rotation.conjugate() * a.velocity - xi.head<3>()).cwiseAbs());
  }
  EXPECT_LE(sclerp_pos, 1e-13);
  EXPECT_LE(sclerp_rot, 1e-13);
  EXPECT_LE(sclerp_vel_err.maxCoeff(), 1e-13);
  EXPECT_LE(slerp_rot, 1e-13);  // the rotation alone is a constant-rate turn: slerp gets it
  EXPECT_GT(slerp_pos, 1e-3);   // but the helix is cut by chords
  // The dual-quaternion B-spline keeps screw motion (its end conditions repeat the twist); the
  // split one turns right but moves its position on a cubic, not on the helix.
  for (int order : {3, 4, 5}) {
    SCOPED_TRACE(order);
    const PoseInterpolator<double> coupled =
        build(k, splineOptions(order, dq::PoseCoupling::kDualQuaternion));
    const PoseInterpolator<double> split = build(k, splineOptions(order, dq::PoseCoupling::kSplit));
    double coupled_pos = 0, split_pos = 0;
    for (double t = 0.0; t <= 2.5; t += 0.01) {
      coupled_pos =
          std::max(coupled_pos, (coupled.evaluate(t).position - screw(t).translation()).norm());
      split_pos = std::max(split_pos, (split.evaluate(t).position - screw(t).translation()).norm());
    }
    EXPECT_LE(coupled_pos, 1e-12);
    EXPECT_GT(split_pos, 1e-3);
  }
}

/// Largest jump at interior keys of the output velocity (derivative order 1: the analytic
/// velocities one step either side) or acceleration (order 2: one-sided differences of them).
double largestJump(const PoseInterpolator<double>& f, const Keys& k, int order) {
  const double d = order == 1 ? 1e-9 : 1e-6;
  double worst = 0.0;
  auto both = [](const Pose& p) {
    Eigen::Matrix<double, 6, 1> v;
    v << p.angular_velocity, p.velocity;
    return v;
  };
  for (std::size_t i = 1; i + 1 < k.t.size(); ++i) {
    const double t = k.t[i];
    Eigen::Matrix<double, 6, 1> jump;
    if (order == 1) {
      jump = both(f.evaluate(t + d, 1)) - both(f.evaluate(t - d, 1));
    } else {
      const Eigen::Matrix<double, 6, 1> left =
          (both(f.evaluate(t - d, 1)) - both(f.evaluate(t - 3 * d, 1))) / (2 * d);
      const Eigen::Matrix<double, 6, 1> right =
          (both(f.evaluate(t + 3 * d, 1)) - both(f.evaluate(t + d, 1))) / (2 * d);
      jump = right - left;
    }
    worst = std::max(worst, jump.cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(PoseInterpolator, ContinuityOfVelocityAndAcceleration) {
  const Keys k = smoothKeys(25, 5);
  // C1: squad, bezier and every B-spline of order >= 3; the per-segment methods jump.
  for (InterpolationMethod m : {InterpolationMethod::kSquad, InterpolationMethod::kBezier}) {
    SCOPED_TRACE(test::methodName(m));
    EXPECT_LE(largestJump(build(k, optionsFor(m)), k, 1), 1e-7);
    EXPECT_GT(largestJump(build(k, optionsFor(m)), k, 2), 1e-2);  // C1 only
  }
  for (dq::PoseCoupling c : kCouplings) {
    for (int order = 3; order <= 8; ++order) {
      SCOPED_TRACE(name(splineOptions(order, c)));
      EXPECT_LE(largestJump(build(k, splineOptions(order, c)), k, 1), 1e-7);
    }
    EXPECT_GT(largestJump(build(k, splineOptions(2, c)), k, 1), 1e-2);
  }
  for (InterpolationMethod m : {InterpolationMethod::kNlerp, InterpolationMethod::kSlerp,
                                InterpolationMethod::kSclerp, InterpolationMethod::kDlb}) {
    SCOPED_TRACE(test::methodName(m));
    EXPECT_GT(largestJump(build(k, optionsFor(m)), k, 1), 1e-2);
  }
  // C2: B-splines of order >= 4 (at the keyframes; the knots are checked in
  // SplineIsCkMinus2AtEveryKnot).
  for (dq::PoseCoupling c : kCouplings) {
    for (int order = 4; order <= 8; ++order) {
      SCOPED_TRACE(name(splineOptions(order, c)));
      EXPECT_LE(largestJump(build(k, splineOptions(order, c)), k, 2), 1e-3);
    }
  }
}

TEST(PoseInterpolator, SplineIsCkMinus2AtEveryKnot) {
  // The spline's own pieces meeting at each interior knot agree in value, velocity and (k >= 4)
  // acceleration: C^(k-2). Order 3 is C1 only: its acceleration jumps (so the check can fail).
  const Keys k = smoothKeys(20, 6);
  for (dq::PoseCoupling c : kCouplings) {
    double worst_order3_jump = 0.0;
    for (int order = 3; order <= 8; ++order) {
      SCOPED_TRACE(name(splineOptions(order, c)));
      const PoseInterpolator<double> f = build(k, splineOptions(order, c));
      const dq::KnotVector& kv = *f.splineKnots();
      for (int seg = 1; seg < kv.numSegments(); ++seg) {
        const double t = kv.segmentStart(seg);
        // [rotation angle, position, angular velocity, velocity, angular acceleration,
        // acceleration]
        std::array<double, 6> d;
        if (f.bspline() != nullptr) {
          const dq::PoseSpline<double>& s = *f.bspline();
          const dq::So3Sample<double> a = s.rotationSpline().evaluateSegment(seg - 1, t, 2);
          const dq::So3Sample<double> b = s.rotationSpline().evaluateSegment(seg, t, 2);
          const dq::R3Sample<double> pa = s.positionSpline().evaluateSegment(seg - 1, t, 2);
          const dq::R3Sample<double> pb = s.positionSpline().evaluateSegment(seg, t, 2);
          d = {static_cast<double>(test::angleBetween(a.rotation, b.rotation)),
               (pa.position - pb.position).norm(),
               (a.angular_velocity - b.angular_velocity).norm(),
               (pa.velocity - pb.velocity).norm(),
               (a.angular_acceleration - b.angular_acceleration).norm(),
               (pa.acceleration - pb.acceleration).norm()};
        } else {
          const dq::DualQuaternionSpline<double>& s = *f.dqBspline();
          const dq::Se3Sample<double> a = s.evaluateSegment(seg - 1, t, 2);
          const dq::Se3Sample<double> b = s.evaluateSegment(seg, t, 2);
          d = {static_cast<double>(test::angleBetween(a.pose.rotation(), b.pose.rotation())),
               (a.pose.translation() - b.pose.translation()).norm(),
               (a.twist.tail<3>() - b.twist.tail<3>()).norm(),
               (a.twist.head<3>() - b.twist.head<3>()).norm(),
               (a.twist_rate.tail<3>() - b.twist_rate.tail<3>()).norm(),
               (a.twist_rate.head<3>() - b.twist_rate.head<3>()).norm()};
        }
        EXPECT_LE(d[0], 1e-13);
        EXPECT_LE(d[1], 1e-13);
        EXPECT_LE(d[2], 1e-11);
        EXPECT_LE(d[3], 1e-11);
        const double acc_jump = std::max(d[4], d[5]);
        if (order >= 4) {
          EXPECT_LE(acc_jump, 1e-8);
        } else {
          worst_order3_jump = std::max(worst_order3_jump, acc_jump);
        }
      }
    }
    EXPECT_GT(worst_order3_jump, 1e-2);
  }
}

TEST(PoseInterpolator, VelocitiesMatchCentralDifferences) {
  const Keys k = smoothKeys(20, 7);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> when(k.t.front() + 1e-3, k.t.back() - 1e-3);
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> f = build(k, o);
    for (int j = 0; j < 40; ++j) {
      double t = when(rng);
      // Stay inside one piece (keyframe segment, or spline segment) so the difference sees
      // one smooth polynomial.
      if (f.splineKnots() != nullptr) {
        const dq::KnotVector& kv = *f.splineKnots();
        const int s = kv.segment(t);
        t = std::clamp(t, kv.segmentStart(s) + 2e-5, kv.segmentEnd(s) - 2e-5);
      } else {
        const std::size_t s = f.segment(t);
        t = std::clamp(t, k.t[s] + 2e-5, k.t[s + 1] - 2e-5);
      }
      const double h = 1e-6;
      const Pose p = f.evaluate(t, 1), lo = f.evaluate(t - h), hi = f.evaluate(t + h);
      const Vector3d omega =
          dq::quatLog(Quaterniond(lo.rotation.conjugate() * hi.rotation)) / (2 * h);
      const Vector3d vel = (hi.position - lo.position) / (2 * h);
      EXPECT_LE((p.angular_velocity - omega).norm(), 1e-8 * (1 + omega.norm())) << t;
      EXPECT_LE((p.velocity - vel).norm(), 1e-8 * (1 + vel.norm())) << t;
    }
  }
}

TEST(PoseInterpolator, SegmentSearchAgreesWithUpperBound) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int layout = 0; layout < 3; ++layout) {
    // 0: uniform with jitter, 1: random steps, 2: uniform with a few long dropouts.
    std::vector<double> t = {0.0};
    for (int i = 1; i < 2000; ++i) {
      double step = layout == 1 ? 1e-3 + unit(rng) : 0.01 * (1 + 1e-4 * (unit(rng) - 0.5));
      if (layout == 2 && i % 500 == 0) step = 5.0;
      t.push_back(t.back() + step);
    }
    std::vector<Quaterniond> q(t.size(), Quaterniond::Identity());
    std::vector<Vector3d> p(t.size(), Vector3d::Zero());
    const PoseInterpolator<double> f(t, q, p);
    auto reference = [&](double x) -> std::size_t {
      if (x <= t.front()) return 0;
      const std::size_t i =
          static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin()) - 1;
      return std::min(i, t.size() - 2);
    };
    std::vector<double> queries(t.begin(), t.end());
    for (int j = 0; j < 3000; ++j)
      queries.push_back(t.front() - 1 + (t.back() - t.front() + 2) * unit(rng));
    for (double x : queries) {
      for (std::size_t hint : {std::size_t{0}, reference(x), reference(x) + 1, t.size() - 2,
                               t.size() + 5, static_cast<std::size_t>(unit(rng) * t.size())}) {
        ASSERT_EQ(f.segment(x, hint), reference(x)) << layout << " " << x << " " << hint;
      }
    }
    // A cursor along an increasing stream gives the same poses as stateless calls.
    PoseInterpolator<double>::Cursor cursor;
    for (double x = t.front(); x <= t.back(); x += 0.37) {
      f.evaluate(x, 0, cursor);
      ASSERT_EQ(cursor.segment, reference(x)) << x;
    }
  }
}

TEST(PoseInterpolator, ClampsOutsideTheSpan) {
  const Keys k = smoothKeys(10, 10);
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> f = build(k, o);
    EXPECT_EQ(f.evaluate(k.t.front() - 3.0).rotation.coeffs(), f.keyRotation(0).coeffs());
    EXPECT_EQ(f.evaluate(k.t.front() - 3.0).position, k.p.front());
    EXPECT_EQ(f.evaluate(k.t.back() + 1e9).rotation.coeffs(),
              f.keyRotation(k.t.size() - 1).coeffs());
    EXPECT_EQ(f.evaluate(k.t.back() + 1e9).position, k.p.back());
  }
}

TEST(PoseInterpolator, OneAndTwoKeyframes) {
  const Keys k = smoothKeys(2, 11);
  Keys one;
  one.t = {k.t[0]};
  one.q = {k.q[0]};
  one.p = {k.p[0]};
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> c = build(one, o);
    for (double t : {-1.0, 0.0, 2.0}) {
      const Pose p = c.evaluate(t, 1);
      EXPECT_TRUE(test::sameRotation(p.rotation, one.q[0], 0.0));
      EXPECT_EQ(p.position, one.p[0]);
      EXPECT_EQ(p.angular_velocity, Vector3d::Zero());
      EXPECT_EQ(p.velocity, Vector3d::Zero());
    }
    const PoseInterpolator<double> f = build(k, o);
    EXPECT_TRUE(test::sameRotation(f.evaluate(k.t[1]).rotation, k.q[1], 0.0));
    EXPECT_EQ(f.evaluate(k.t[1]).position, k.p[1]);
    // Two keys: every method follows the geodesic's rotation (B-spline end conditions repeat
    // the one step) ...
    const double mid = 0.5 * (k.t[0] + k.t[1]);
    const Quaterniond geodesic = dq::slerp(k.q[0], k.q[1], 0.5);
    const Pose m = f.evaluate(mid);
    if (o.method == InterpolationMethod::kNlerp || o.method == InterpolationMethod::kDlb ||
        o.method == InterpolationMethod::kSclerp) {
      EXPECT_LE(test::angleBetween(m.rotation, geodesic), 1e-14L);  // the midpoint of the same arc
    } else {
      EXPECT_LE(test::angleBetween(m.rotation, geodesic), 1e-12L);
    }
  }
}

TEST(PoseInterpolator, HardKeyPairs) {
  // Key pairs: the same rotation with opposite signs, tiny steps, and (nearly) a half turn.
  const Quaterniond q0 = dq::quatFromXyzw(0.3, -0.5, 0.1, 0.8).normalized();
  const Vector3d axis = Vector3d(0.2, 0.9, -0.4).normalized();
  for (double angle : {0.0, 1e-12, 1e-8, std::sqrt(2.2e-16), 1e-4, 1.0, M_PI - 1e-6}) {
    for (bool opposite : {false, true}) {
      Keys k;
      k.t = {0.0, 1.0, 2.5};
      Quaterniond q1 = q0 * dq::quatExp(Vector3d(angle * axis));
      if (opposite) q1 = dq::negated(q1);
      k.q = {q0, q1, q0};
      k.p = {Vector3d(0, 0, 0), Vector3d(1e-9, 0, 0), Vector3d(1, 2, 3)};
      for (const PoseInterpolatorOptions& o : allConfigurations()) {
        SCOPED_TRACE(name(o) + " angle " + std::to_string(angle) + (opposite ? " opposite" : ""));
        const PoseInterpolator<double> f = build(k, o);
        for (double t = 0.0; t <= 1.0; t += 0.125) {
          const Pose p = f.evaluate(t, 1);
          ASSERT_TRUE(p.rotation.coeffs().allFinite() && p.position.allFinite() &&
                      p.angular_velocity.allFinite() && p.velocity.allFinite());
          ASSERT_LE(std::abs(p.rotation.norm() - 1.0), 1e-15);
          // Never the long way round: within the keys' angle of key 0 (splines may overshoot
          // a little, by their neighbours' pull).
          const long double from0 = test::angleBetween(p.rotation, q0);
          ASSERT_LE(from0, static_cast<long double>(angle) * 2.0L + 1e-12L) << t;
          if (angle == 0.0) {
            ASSERT_LE(from0, 1e-15L) << t;
          }
        }
      }
    }
  }
}

TEST(PoseInterpolator, Refusals) {
  const Keys k = smoothKeys(5, 12);
  auto bad = [&](std::vector<double> t, std::vector<Quaterniond> q, std::vector<Vector3d> p,
                 PoseInterpolatorOptions o = {}) {
    EXPECT_THROW((PoseInterpolator<double>(t, q, p, o)), std::invalid_argument);
  };
  bad({}, {}, {});
  bad(k.t, k.q, {k.p.begin(), k.p.end() - 1});
  bad(k.t, {k.q.begin(), k.q.end() - 1}, k.p);
  std::vector<double> dup = k.t;
  dup[2] = dup[1];
  bad(dup, k.q, k.p);
  std::vector<double> nan = k.t;
  nan[3] = std::numeric_limits<double>::quiet_NaN();
  bad(nan, k.q, k.p);
  std::vector<Quaterniond> long_q = k.q;
  long_q[1].coeffs() *= 1.001;
  bad(k.t, long_q, k.p);
  std::vector<Vector3d> inf_p = k.p;
  inf_p[4].y() = kInf;
  bad(k.t, k.q, inf_p);
  std::vector<Vector3d> nan_p = k.p;
  nan_p[0].z() = std::numeric_limits<double>::quiet_NaN();
  bad(k.t, k.q, nan_p);
  bad(k.t, k.q, k.p, optionsFor(InterpolationMethod::kBSpline, 1));
  bad(k.t, k.q, k.p, optionsFor(InterpolationMethod::kBSpline, 9));
  // The order is only checked where it is used.
  EXPECT_NO_THROW(
      (PoseInterpolator<double>(k.t, k.q, k.p, optionsFor(InterpolationMethod::kSquad, 1))));
}

// ---------------------------------------------------------------------------------------
// float and ceres::Jet.

TEST(PoseInterpolator, FloatInstantiation) {
  const Keys k = smoothKeys(12, 13);
  std::vector<Eigen::Quaternionf> qf;
  std::vector<Eigen::Vector3f> pf;
  for (std::size_t i = 0; i < k.t.size(); ++i) {
    qf.push_back(dq::quatCast<float>(k.q[i]));
    pf.push_back(k.p[i].cast<float>());
  }
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> fd = build(k, o);
    const PoseInterpolator<float> ff(k.t, qf, pf, o);
    for (double t = k.t.front(); t <= k.t.back(); t += 0.031) {
      const Pose a = fd.evaluate(t, 1);
      const dq::InterpolatedPose<float> b = ff.evaluate(t, 1);
      EXPECT_LE(test::angleBetween(dq::quatCast<double>(b.rotation), a.rotation), 2e-5L) << t;
      EXPECT_LE((b.position.cast<double>() - a.position).norm(), 2e-5) << t;
      EXPECT_LE((b.angular_velocity.cast<double>() - a.angular_velocity).norm(),
                2e-3 * (1 + a.angular_velocity.norm()))
          << t;
      EXPECT_LE((b.velocity.cast<double>() - a.velocity).norm(), 2e-3 * (1 + a.velocity.norm()))
          << t;
    }
  }
}

TEST(PoseInterpolator, JetDerivativesWithRespectToAKeyframe) {
  // d pose(t) / d (key 3 moved by dp, then turned by dphi on the right), one parameter per
  // Jet<double, 1> run (one dual part keeps this file's compile time down): the Jet part
  // against central differences of the double interpolator.
  using J = ceres::Jet<double, 1>;
  const Keys k = smoothKeys(8, 14);
  const std::size_t moved = 3;
  auto moveKey = [&](int param, double h) {
    Keys c = k;
    if (param < 3) {
      c.p[moved][param] += h;
    } else {
      Vector3d d = Vector3d::Zero();
      d[param - 3] = h;
      c.q[moved] = c.q[moved] * dq::quatExp(d);
    }
    return c;
  };
  for (const PoseInterpolatorOptions& o : allConfigurations()) {
    SCOPED_TRACE(name(o));
    const PoseInterpolator<double> fd = build(k, o);
    for (int param = 0; param < 6; ++param) {
      std::vector<Eigen::Quaternion<J>> qj;
      std::vector<dq::Vector3<J>> pj;
      for (std::size_t i = 0; i < k.t.size(); ++i) {
        dq::Vector3<J> p = k.p[i].cast<J>();
        Eigen::Quaternion<J> q = dq::quatCast<J>(k.q[i]);
        if (i == moved) {
          dq::Vector3<J> dphi = dq::Vector3<J>::Zero();
          if (param < 3) {
            p[param] = J(k.p[i][param], 0);
          } else {
            dphi[param - 3] = J(0.0, 0);
          }
          q = q * dq::quatExp(dphi);
        }
        qj.push_back(q);
        pj.push_back(p);
      }
      const PoseInterpolator<J> fj(k.t, qj, pj, o);
      for (double t : {k.t[2] + 0.3 * (k.t[3] - k.t[2]), k.t[3] + 0.6 * (k.t[4] - k.t[3]),
                       k.t[5] + 0.5 * (k.t[6] - k.t[5])}) {
        const dq::InterpolatedPose<J> pose = fj.evaluate(t);
        const Pose pd = fd.evaluate(t);
        Eigen::Vector4d q, dqv;
        Vector3d jet_pos;
        for (int c = 0; c < 4; ++c) {
          q[c] = pose.rotation.coeffs()[c].a;
          dqv[c] = pose.rotation.coeffs()[c].v[0];
        }
        for (int a = 0; a < 3; ++a) {
          EXPECT_NEAR(pose.position[a].a, pd.position[a], 1e-14);
          jet_pos[a] = pose.position[a].v[0];
        }
        EXPECT_LE(std::abs(std::abs(q.dot(pd.rotation.coeffs())) - 1.0), 1e-14);
        // The rotation's derivative as a right perturbation: 2 vec(q^* dq).
        const Vector3d qv = q.head<3>(), dv = dqv.head<3>();
        const Vector3d jet_rot = 2 * (q[3] * dv - dqv[3] * qv - qv.cross(dv));
        const double h = 1e-6;
        const Pose hi = build(moveKey(param, h), o).evaluate(t),
                   lo = build(moveKey(param, -h), o).evaluate(t);
        const Vector3d dpos = (hi.position - lo.position) / (2 * h);
        const Vector3d drot =
            dq::quatLog(Quaterniond(lo.rotation.conjugate() * hi.rotation)) / (2 * h);
        EXPECT_LE((jet_pos - dpos).norm(), 1e-7 * (1 + dpos.norm())) << t << " param " << param;
        EXPECT_LE((jet_rot - drot).norm(), 1e-7 * (1 + drot.norm())) << t << " param " << param;
      }
    }
  }
}

}  // namespace
