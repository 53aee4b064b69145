// The coupled (dual-quaternion, `--coupling dq`) fitter: its manifold, the analytic Jacobians
// of its residuals against central differences, the measurement models against finite
// differences of the spline, exact recovery of a synthetic screw-motion trajectory (poses
// only, orders 3..6; poses + IMU with biases, gravity and a lever arm), agreement with the
// split fitter on real mocap data, and `dqpose fuse --coupling dq` + `dqpose eval` on a slice
// of the real recording (tests/data/mocap2gt/real).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dq/dual_quaternion.h"
#include "dq/exp_log.h"
#include "dq/spline/pose_spline.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/model/fit_dq_residual.h"
#include "fusion/io/pose_log.h"
#include "support/numdiff.h"
#include "support/quat_testing.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using dq::DualQuaterniond;
using Vec6 = dq::Vector6<double>;
using Vec8 = dq::Vector8<double>;

DualQuaterniond randomPose(std::mt19937_64& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  return DualQuaterniond::fromRotationTranslation(test::randomQuat(rng),
                                                  scale * Eigen::Vector3d(n(rng), n(rng), n(rng)));
}

Vec6 randomTwist(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec6 x;
  for (int k = 0; k < 6; ++k) x[k] = scale * n(rng);
  return x;
}

Vec8 plus(const Vec8& x, const Vec6& d) {
  Vec8 y;
  fusion::RightDualQuaternionManifold().Plus(x.data(), d.data(), y.data());
  return y;
}

// ------------------------------------------------------------------------- manifold

TEST(DqManifold, PlusMinusRoundTripAndUnitResult) {
  std::mt19937_64 rng(11);
  const fusion::RightDualQuaternionManifold m;
  for (double scale : {0.0, 1e-12, 1e-8, 1.5e-8, 1e-4, 0.3, 1.0}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vec8 x = randomPose(rng).coeffs();
      const Vec6 d = randomTwist(rng, scale);
      const Vec8 y = plus(x, d);
      const DualQuaterniond Y = DualQuaterniond::fromCoeffs(y);
      EXPECT_NEAR(Y.real().coeffs().norm(), 1.0, 1e-15);
      EXPECT_NEAR(Y.real().coeffs().dot(Y.dual().coeffs()), 0.0, 1e-15);
      Vec6 back;
      ASSERT_TRUE(m.Minus(y.data(), x.data(), back.data()));
      EXPECT_LT((back - d).norm(), 1e-13 * std::max(1.0, d.norm())) << "scale " << scale;
      // Minus is sign-invariant: -Y is the same pose.
      const Vec8 y_neg = -y;
      Vec6 back_neg;
      m.Minus(y_neg.data(), x.data(), back_neg.data());
      EXPECT_LT((back_neg - d).norm(), 1e-13 * std::max(1.0, d.norm()));
      // Plus(x, Minus(y, x)) == y.
      EXPECT_TRUE(
          DualQuaterniond::fromCoeffs(plus(x, back)).isApprox(Y, 1e-13, dq::DqSign::kEither));
    }
  }
}

TEST(DqManifold, PlusJacobianMatchesCentralDifferencesAndMinusJacobianInvertsIt) {
  std::mt19937_64 rng(12);
  const fusion::RightDualQuaternionManifold m;
  for (int trial = 0; trial < 30; ++trial) {
    const Vec8 x = randomPose(rng, trial < 10 ? 1e-3 : 2.0).coeffs();
    Eigen::Matrix<double, 8, 6, Eigen::RowMajor> P;
    ASSERT_TRUE(m.PlusJacobian(x.data(), P.data()));
    const Eigen::MatrixXd num = test::centralDiff(
        [&](const Eigen::VectorXd& d) { return Eigen::VectorXd(plus(x, Vec6(d))); },
        Eigen::VectorXd::Zero(6), 1e-6);
    EXPECT_LT(test::relativeError(P, num), 1e-9);
    Eigen::Matrix<double, 6, 8, Eigen::RowMajor> L;
    ASSERT_TRUE(m.MinusJacobian(x.data(), L.data()));
    EXPECT_LT((L * P - Eigen::Matrix<double, 6, 6>::Identity()).cwiseAbs().maxCoeff(), 1e-14);
    // L is the derivative of Minus(y, x) along the manifold: Minus(Plus(x, d), x) = d.
    const Eigen::MatrixXd num_minus = test::centralDiff(
        [&](const Eigen::VectorXd& d) {
          const Vec8 y = plus(x, Vec6(d));
          Vec6 out;
          m.Minus(y.data(), x.data(), out.data());
          return Eigen::VectorXd(out);
        },
        Eigen::VectorXd::Zero(6), 1e-6);
    EXPECT_LT(test::relativeError(L * P, num_minus), 1e-9);
  }
}

// ------------------------------------------------------------------------- residuals

constexpr int kK = 4;

/// A smooth random spline segment: K control points with steps of ~0.3 rad / 0.3 m per 0.1 s knot.
struct Segment {
  std::vector<Vec8> ctrl;
  dq::CumulativeBasis<kK> basis;
  dq::KnotVector knots;
  dq::DualQuaternionSpline<double> spline;
  double t = 0;
};

Segment makeSegment(std::mt19937_64& rng, double u) {
  Segment s;
  std::vector<DualQuaterniond> x{randomPose(rng)};
  for (int i = 1; i < kK; ++i) x.push_back(x.back() * DualQuaterniond::exp(randomTwist(rng, 0.3)));
  s.knots = dq::KnotVector::uniform(kK, 0.0, 0.1, kK);
  s.spline = dq::DualQuaternionSpline<double>(s.knots, x);
  for (const auto& c : s.spline.controlPoints()) s.ctrl.push_back(c.coeffs());
  s.t = 0.1 * u;
  s.basis = s.knots.basis<kK>(0, s.t, 2);
  return s;
}

/// Analytic Jacobian of cost (tangent for the first n_dq blocks, ambient for the rest) against
/// central differences through Plus / plain addition; returns the largest relative error.
double jacobianError(const ceres::CostFunction& cost, std::vector<std::vector<double>> params,
                     int n_dq) {
  const int m = cost.num_residuals();
  const auto& sizes = cost.parameter_block_sizes();
  std::vector<const double*> ptr;
  for (const auto& p : params) ptr.push_back(p.data());
  std::vector<std::vector<double>> jac(params.size());
  std::vector<double*> jptr;
  for (std::size_t b = 0; b < params.size(); ++b) {
    jac[b].assign(static_cast<std::size_t>(m * sizes[b]), 0.0);
    jptr.push_back(jac[b].data());
  }
  std::vector<double> r0(static_cast<std::size_t>(m));
  EXPECT_TRUE(cost.Evaluate(ptr.data(), r0.data(), jptr.data()));
  double worst = 0.0;
  for (std::size_t b = 0; b < params.size(); ++b) {
    const bool is_dq = static_cast<int>(b) < n_dq;
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
        Ja(jac[b].data(), m, sizes[b]);
    Eigen::MatrixXd analytic = Ja;
    if (is_dq) analytic = Ja * fusion::RightDualQuaternionManifold::plusJacobian(params[b].data());
    const int dim = is_dq ? 6 : sizes[b];
    const std::vector<double> base = params[b];
    auto f = [&](const Eigen::VectorXd& d) {
      if (is_dq) {
        const Vec8 y = plus(Eigen::Map<const Vec8>(base.data()), Vec6(d));
        params[b].assign(y.data(), y.data() + 8);
      } else {
        for (int k = 0; k < dim; ++k)
          params[b][static_cast<std::size_t>(k)] = base[static_cast<std::size_t>(k)] + d[k];
      }
      std::vector<const double*> p2;
      for (const auto& p : params) p2.push_back(p.data());
      Eigen::VectorXd r(m);
      cost.Evaluate(p2.data(), r.data(), nullptr);
      params[b] = base;
      return r;
    };
    const Eigen::MatrixXd num = test::centralDiff(f, Eigen::VectorXd::Zero(dim), 1e-6);
    worst = std::max(worst, test::relativeError(analytic, num));
  }
  return worst;
}

std::vector<std::vector<double>> ctrlParams(const Segment& s) {
  std::vector<std::vector<double>> p;
  for (const Vec8& c : s.ctrl) p.emplace_back(c.data(), c.data() + 8);
  return p;
}

TEST(DqResiduals, PoseJacobiansMatchCentralDifferences) {
  std::mt19937_64 rng(21);
  const double inv_sigma = 7.0;
  for (double u : {0.0, 0.37, 1.0}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Segment s = makeSegment(rng, u);
      const Eigen::Quaterniond q_meas = test::randomQuat(rng);
      const Eigen::Vector3d p_meas(0.1, -0.2, 0.3);
      for (auto channel : {fusion::DqPoseChannel::kRotation, fusion::DqPoseChannel::kTranslation}) {
        // Measurement near the curve (small residual) and far from it.
        const Eigen::Quaterniond q_near = s.spline.evaluate(s.t, 0).pose.rotation() *
                                          dq::quatExp(Eigen::Vector3d(0.01, -0.02, 0.03));
        for (const Eigen::Quaterniond& q : {q_meas, q_near}) {
          fusion::DqPoseCost<kK> cost(channel, s.basis, q, p_meas, &inv_sigma);
          EXPECT_LT(jacobianError(cost, ctrlParams(s), kK), 1e-7) << "u " << u;
        }
      }
    }
  }
}

TEST(DqResiduals, ImuAndSmoothnessJacobiansMatchCentralDifferences) {
  std::mt19937_64 rng(22);
  const double inv_sigma = 3.0, inv_sigma_a = 0.7, sl_p = 2.0, sl_r = 5.0;
  fusion::BiasKnots::Weights bias;
  bias.first = 0;
  bias.count = 2;
  bias.w[0] = 0.3;
  bias.w[1] = 0.7;
  fusion::ImuExtrinsic ext;
  ext.R_MI = test::randomQuat(rng).toRotationMatrix();
  ext.p_MI = Eigen::Vector3d(0.05, -0.03, 0.08);
  const fusion::GravityModel g =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0.1, -0.2, -1.0), 9.81);
  const fusion::GaussLegendre gl =
      fusion::GaussLegendre::onUnitInterval(fusion::kDqSmoothnessNodes<kK>);
  std::vector<dq::CumulativeBasis<kK>> bases;
  std::vector<double> scales;
  for (std::size_t q = 0; q < gl.nodes.size(); ++q) {
    bases.push_back(dq::uniformCumulativeBasis<kK>(gl.nodes[q], 10.0, 2));
    scales.push_back(std::sqrt(gl.weights[q] * 0.1));
  }
  for (double u : {0.0, 0.61, 1.0}) {
    for (int trial = 0; trial < 4; ++trial) {
      const Segment s = makeSegment(rng, u);
      std::vector<std::vector<double>> p = ctrlParams(s);
      const std::vector<double> b0{0.01, -0.02, 0.03}, b1{-0.01, 0.02, 0.04};
      std::vector<double> E(9);
      for (double& e : E) e = 0.01 * std::normal_distribution<double>(0.0, 1.0)(rng);
      fusion::DqImuCost<kK> imu(s.basis, Eigen::Vector3d(0.3, -0.1, 0.2),
                                Eigen::Vector3d(0.3, 9.7, 0.2), bias, ext, &g, &inv_sigma,
                                &inv_sigma_a);
      auto pi = p;
      pi.push_back(b0);
      pi.push_back(b1);
      pi.push_back(E);
      pi.push_back(b1);
      pi.push_back(b0);
      pi.push_back({0.02, -0.03});
      pi.push_back(E);
      EXPECT_LT(jacobianError(imu, pi, kK), 1e-7);
      fusion::ImuExtrinsic no_lever = ext;
      no_lever.p_MI.setZero();
      fusion::DqImuCost<kK> imu0(s.basis, Eigen::Vector3d(0.3, -0.1, 0.2),
                                 Eigen::Vector3d(0.3, 9.7, 0.2), bias, no_lever, &g, &inv_sigma,
                                 &inv_sigma_a);
      EXPECT_LT(jacobianError(imu0, pi, kK), 1e-7);
      fusion::DqSmoothnessCost<kK> smooth(&bases, &scales, &sl_p, &sl_r);
      EXPECT_LT(jacobianError(smooth, p, kK), 1e-7);
    }
  }
}

/// The IMU models against finite differences of the spline itself (not of the residual):
/// omega_I = R_MI^T log(R(t-h)^T R(t+h)) / 2h, f_I = R_WI^T (p_I'' - g) with p_I = p + R l by
/// second differences; the smoothness integrand against |p''| and |d omega / dt|.
TEST(DqResiduals, ImuModelsMatchFiniteDifferencesOfTheSpline) {
  std::mt19937_64 rng(23);
  fusion::BiasKnots::Weights bias;  // one knot, weight 1
  fusion::ImuExtrinsic ext;
  ext.R_MI = test::randomQuat(rng).toRotationMatrix();
  ext.p_MI = Eigen::Vector3d(0.05, -0.03, 0.08);
  const fusion::GravityModel gm =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0.1, -0.2, -1.0), 9.81);
  const std::vector<double> zero3{0, 0, 0}, zero2{0, 0}, zero9(9, 0.0);
  const double one = 1.0;
  for (int trial = 0; trial < 5; ++trial) {
    const Segment s = makeSegment(rng, 0.45);
    const double h = 1e-4;
    auto pose = [&](double t) { return s.spline.evaluate(t, 0).pose; };
    const Eigen::Quaterniond r0 = pose(s.t - h).rotation(), r1 = pose(s.t + h).rotation();
    const Eigen::Vector3d w_fd = dq::quatLog(Eigen::Quaterniond(r0.conjugate() * r1)) / (2 * h);
    auto pI = [&](double t) {
      const DualQuaterniond X = pose(t);
      return Eigen::Vector3d(X.transformPoint(ext.p_MI));
    };
    const Eigen::Vector3d a_fd = (pI(s.t + h) - 2.0 * pI(s.t) + pI(s.t - h)) / (h * h);
    const Eigen::Matrix3d R = pose(s.t).rotationMatrix();
    const Eigen::Vector3d g = gm.gravity(zero2.data(), nullptr);
    const Eigen::Vector3d f_fd = ext.R_MI.transpose() * R.transpose() * (a_fd - g);
    std::vector<const double*> p;
    for (const Vec8& c : s.ctrl) p.push_back(c.data());
    p.push_back(zero3.data());  // gyro bias
    p.push_back(zero9.data());  // E_g
    p.push_back(zero3.data());  // accel bias
    p.push_back(zero2.data());  // gravity
    p.push_back(zero9.data());  // E_a
    const fusion::DqImuCost<kK> imu(s.basis, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), bias,
                                    ext, &gm, &one, &one);
    const dq::Vector6<double> raw = imu.rawResidual(p.data());
    const Eigen::Vector3d w_I = raw.head<3>(), f_I = raw.tail<3>();
    EXPECT_LT((w_I - ext.R_MI.transpose() * w_fd).norm(), 1e-6 * std::max(1.0, w_fd.norm()));
    EXPECT_LT((f_I - f_fd).norm(),
              1e-4 * std::max(1.0, f_fd.norm()));  // second difference: O(h^2) + eps/h^2
  }
}

// ------------------------------------------------------------------------- synthetic fits

struct Synthetic {
  dq::DualQuaternionSpline<double> truth;
  fusion::FitInputs inputs;
  Eigen::Vector3d gravity, bg, ba;
};

constexpr std::int64_t kOriginNs = 1'000'000'000;

/// A screw motion (constant twist) with a wiggle, as control points on the fitter's own knots:
/// span 2 s, knot spacing 0.05 s; poses at 100 Hz; optionally IMU at 400 Hz with biases,
/// tilted gravity and the given extrinsic.
Synthetic makeSynthetic(int order, bool imu, const fusion::ImuExtrinsic& ext) {
  Synthetic s;
  const int segments = 40;
  const dq::KnotVector kv =
      dq::KnotVector::uniform(order, 0.0, 2.0 / segments, segments + order - 1);
  Vec6 screw;
  screw << 0.4, -0.2, 0.3, 0.5, 0.8, -0.6;  // [v; w] per second: a helix
  std::vector<DualQuaterniond> x;
  const DualQuaterniond start = DualQuaterniond::fromRotationTranslation(
      dq::quatExp(Eigen::Vector3d(0.3, -0.2, 0.1)), Eigen::Vector3d(1.0, 0.5, 0.2));
  for (int i = 0; i < kv.numControlPoints(); ++i) {
    const double ti = 0.05 * (i - 1);
    Vec6 wiggle;
    wiggle << 0.02 * std::sin(3.0 * ti), 0.03 * std::cos(2.0 * ti), 0.01 * std::sin(5.0 * ti),
        0.05 * std::sin(4.0 * ti), 0.04 * std::cos(3.0 * ti), 0.03 * std::sin(2.0 * ti);
    x.push_back(start * DualQuaterniond::exp(Vec6(screw * ti)) * DualQuaterniond::exp(wiggle));
  }
  s.truth = dq::DualQuaternionSpline<double>(kv, x);
  fusion::PoseStream st;
  st.log.path = "synthetic";
  st.rotation_noise_rad = 1e-3;
  st.translation_noise_m = 1e-3;
  for (int i = 0; i <= 200; ++i) {
    const DualQuaterniond X = s.truth.pose(0.01 * i);
    st.log.t_ns.push_back(kOriginNs + 10'000'000LL * i);
    st.log.rotation.push_back(X.rotation());
    st.log.position.push_back(X.translation());
    st.log.line.push_back(i + 1);
  }
  s.inputs.streams.push_back(st);
  s.gravity = 9.81 * Eigen::Vector3d(0.05, -0.08, -1.0).normalized();
  s.bg = Eigen::Vector3d(0.003, -0.002, 0.001);
  s.ba = Eigen::Vector3d(-0.05, 0.03, 0.08);
  if (imu) {
    fusion::ImuLog log;
    log.path = "synthetic-imu";
    for (int i = 0; i <= 800; ++i) {
      const double t = 0.0025 * i;
      const dq::Se3Sample<double> smp = s.truth.evaluate(t, 2);
      const Eigen::Vector3d w = smp.twist.tail<3>(), alpha = smp.twist_rate.tail<3>();
      const Eigen::Vector3d f_M = smp.linearAccelerationBody() -
                                  smp.pose.rotation().conjugate() * s.gravity +
                                  alpha.cross(ext.p_MI) + w.cross(w.cross(ext.p_MI));
      log.t_ns.push_back(kOriginNs + 2'500'000LL * i);
      log.gyro.push_back(ext.R_MI.transpose() * w + s.bg);
      log.accel.push_back(ext.R_MI.transpose() * f_M + s.ba);
      log.line.push_back(i + 1);
    }
    s.inputs.imu = log;
  }
  return s;
}

fusion::FitOptions exactOptions(int order) {
  fusion::FitOptions o;
  o.coupling = fusion::Coupling::kDualQuaternion;
  o.order = order;
  o.knot_dt_s = 0.05;
  o.robust = fusion::RobustLoss::kNone;
  o.smoothness = 0.0;
  o.rounds = 1;
  o.max_iterations = 50;
  o.function_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  return o;
}

/// Largest position [m] and rotation [rad] error of the fit against the truth on a 1 ms grid.
std::pair<double, double> maxError(const fusion::FitResult& r,
                                   const dq::DualQuaternionSpline<double>& truth) {
  double pos = 0.0, rot = 0.0;
  for (int i = 0; i <= 2000; ++i) {
    const double t = 0.001 * i;
    const dq::PoseSample<double> s = r.trajectory->evaluate(t, 0);
    const DualQuaterniond X = truth.pose(t);
    pos = std::max(pos, (s.position - X.translation()).norm());
    rot = std::max(rot, static_cast<double>(test::angleBetween(s.rotation, X.rotation())));
  }
  return {pos, rot};
}

TEST(DqFit, RecoversSyntheticScrewMotionFromExactPosesAllOrders) {
  for (int order = 3; order <= 6; ++order) {
    const Synthetic s = makeSynthetic(order, false, {});
    const fusion::FitResult r = fusion::fitTrajectory(s.inputs, exactOptions(order));
    EXPECT_EQ(r.coupling, fusion::Coupling::kDualQuaternion);
    EXPECT_EQ(r.order, order);
    EXPECT_EQ(r.num_control_points, s.truth.numControlPoints());
    const auto [pos, rot] = maxError(r, s.truth);
    EXPECT_LT(pos, 1e-10) << "order " << order;
    EXPECT_LT(rot, 1e-10) << "order " << order;
  }
}

TEST(DqFit, RecoversSyntheticScrewMotionBiasesAndGravityFromExactPosesAndImu) {
  fusion::ImuExtrinsic ext;
  ext.R_MI = dq::quatExp(Eigen::Vector3d(0.4, -0.3, 1.2)).toRotationMatrix();
  ext.p_MI = Eigen::Vector3d(0.03, -0.05, 0.07);
  const Synthetic s = makeSynthetic(4, true, ext);
  fusion::FitOptions o = exactOptions(4);
  o.marker_R_imu = Eigen::Quaterniond(ext.R_MI);
  o.marker_p_imu = ext.p_MI;
  o.imu_noise.gyro = 1e-4;
  o.imu_noise.accel = 1e-3;
  o.imu_noise.gyro_walk = 1e-5;
  o.imu_noise.accel_walk = 1e-4;
  const fusion::FitResult r = fusion::fitTrajectory(s.inputs, o);
  const auto [pos, rot] = maxError(r, s.truth);
  EXPECT_LT(pos, 1e-10);
  EXPECT_LT(rot, 1e-10);
  ASSERT_EQ(r.gyro_bias.size(), 1u);
  EXPECT_LT((r.gyro_bias[0] - s.bg).norm(), 1e-9);
  EXPECT_LT((r.accel_bias[0] - s.ba).norm(), 1e-8);
  EXPECT_LT((r.gravity - s.gravity).norm(), 1e-8);
  // The fitted trajectory's derivatives are the truth's.
  const dq::PoseSample<double> a = r.trajectory->evaluate(1.234, 2);
  const dq::Se3Sample<double> b = s.truth.evaluate(1.234, 2);
  EXPECT_LT((a.angular_velocity - b.twist.tail<3>()).norm(), 1e-8);
  EXPECT_LT((a.acceleration - b.linearAccelerationWorld()).norm(), 1e-7);
}

// ------------------------------------------------------------------------- real data

const std::string kReal = test::testDataDir() + "/mocap2gt/real/";

/// Rows of the 300 Hz mocap in [t0, t1] s: every 10th (30 Hz) as input, the rest held out.
struct RealSlice {
  fusion::PoseLog input, heldout;
};

RealSlice realSlice(double t0, double t1) {
  static const fusion::PoseLog all = fusion::readPoseLog(kReal + "mocap_data.txt");
  RealSlice s;
  s.input.path = "input30";
  s.heldout.path = "heldout";
  std::size_t n = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const double t = static_cast<double>(all.t_ns[k]) * 1e-9;
    if (t < t0 || t > t1) continue;
    fusion::PoseLog& dst = (n++ % 10 == 0) ? s.input : s.heldout;
    dst.t_ns.push_back(all.t_ns[k]);
    dst.rotation.push_back(all.rotation[k]);
    dst.position.push_back(all.position[k]);
    dst.line.push_back(0);
  }
  return s;
}

struct Rms {
  double pos = 0, rot = 0;  // [m], [rad]
};

Rms rmsDifference(const fusion::PoseLog& a, const fusion::PoseLog& b) {
  Rms r;
  for (std::size_t k = 0; k < a.size(); ++k) {
    r.pos += (a.position[k] - b.position[k]).squaredNorm();
    const double ang = static_cast<double>(test::angleBetween(a.rotation[k], b.rotation[k]));
    r.rot += ang * ang;
  }
  r.pos = std::sqrt(r.pos / static_cast<double>(a.size()));
  r.rot = std::sqrt(r.rot / static_cast<double>(a.size()));
  return r;
}

TEST(DqFit, AgreesWithTheSplitFitOnRealMocapPoses) {
  const RealSlice s = realSlice(10.0, 20.0);
  fusion::FitInputs in;
  fusion::PoseStream st;
  st.log = s.input;
  in.streams.push_back(st);
  fusion::FitOptions o;
  const fusion::FitResult split = fusion::fitTrajectory(in, o);
  o.coupling = fusion::Coupling::kDualQuaternion;
  const fusion::FitResult dqf = fusion::fitTrajectory(in, o);
  const fusion::PoseLog ps = fusion::sampleTrajectory(split, s.heldout.t_ns);
  const fusion::PoseLog pd = fusion::sampleTrajectory(dqf, s.heldout.t_ns);
  const Rms diff = rmsDifference(ps, pd), err_split = rmsDifference(ps, s.heldout),
            err_dq = rmsDifference(pd, s.heldout);
  std::printf(
      "[ dq vs split ] 10 s real slice, 30 Hz poses only: RMS difference %.4f mm / %.5f deg; vs "
      "held-out "
      "300 Hz: split %.4f mm / %.5f deg, dq %.4f mm / %.5f deg\n",
      diff.pos * 1e3, diff.rot * 180 / M_PI, err_split.pos * 1e3, err_split.rot * 180 / M_PI,
      err_dq.pos * 1e3, err_dq.rot * 180 / M_PI);
  // The representation is a second-order effect: the two fits differ by less than half the
  // split fit's own error against the held-out reference, and the dq fit is as accurate.
  EXPECT_LT(diff.pos, 0.5 * err_split.pos);
  EXPECT_LT(diff.rot, 0.5 * err_split.rot);
  EXPECT_LT(err_dq.pos, 1.1 * err_split.pos);
  EXPECT_LT(err_dq.rot, 1.1 * err_split.rot);
}

/// `dqpose eval --json` of est against ref: APE translation [m] and rotation [deg] RMSE.
std::pair<double, double> cliEval(const std::string& ref, const std::string& est) {
  const test::RunResult e = test::runDqpose({"eval", "--ref", ref, "--est", est, "--json"});
  EXPECT_EQ(e.exit_code, 0) << e.err;
  const nlohmann::json j = nlohmann::json::parse(e.out);
  return {j["ape"]["translation_m"]["rmse"].get<double>(),
          j["ape"]["rotation_deg"]["rmse"].get<double>()};
}

/// Runs `dqpose fuse ARGS --coupling C --at held -o out` for C = split and dq, evaluates both
/// against held with `dqpose eval` and checks that dq is as accurate as split (within 10 %).
void fuseBothAndCompare(const test::ScratchDir& dir, std::vector<std::string> args,
                        const std::string& held, const char* what) {
  std::pair<double, double> e[2];
  const char* names[2] = {"split", "dq"};
  for (int c = 0; c < 2; ++c) {
    const std::string out = dir.file(std::string("out_") + names[c] + ".tum");
    std::vector<std::string> a = args;
    for (const std::string& x :
         {std::string("--coupling"), std::string(names[c]), std::string("--at"), held,
          std::string("--report"), dir.file("r.json"), std::string("-o"), out})
      a.push_back(x);
    const test::RunResult r = test::runDqpose(a);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::ifstream rep(dir.file("r.json"));
    const nlohmann::json j = nlohmann::json::parse(rep);
    EXPECT_EQ(j["trajectory"]["coupling"], names[c]);
    e[c] = cliEval(held, out);
  }
  std::printf(
      "[ dqpose fuse ] %s: APE vs held-out 300 Hz: dq %.4f mm / %.4f deg, split %.4f mm / %.4f "
      "deg\n",
      what, e[1].first * 1e3, e[1].second, e[0].first * 1e3, e[0].second);
  EXPECT_LT(e[1].first, 1.1 * e[0].first);
  EXPECT_LT(e[1].second, 1.1 * e[0].second);
}

TEST(DqFitCli, FuseCouplingDqOnRealSliceWithAndWithoutImu) {
  test::ScratchDir dir;
  // Poses only: a 10 s slice.
  const RealSlice s = realSlice(10.0, 20.0);
  fusion::writeTum(dir.file("in.tum"), s.input);
  fusion::writeTum(dir.file("held.tum"), s.heldout);
  fuseBothAndCompare(dir, {"fuse", "--poses", dir.file("in.tum")}, dir.file("held.tum"),
                     "10 s, 30 Hz poses only");
  // With the real IMU and the authors' calibration (mocap2gt_calib.yaml): a 2 s slice (the
  // 10 s one takes several seconds per fit; its numbers are in the report).
  const RealSlice s2 = realSlice(30.0, 32.0);
  fusion::writeTum(dir.file("in2.tum"), s2.input);
  fusion::writeTum(dir.file("held2.tum"), s2.heldout);
  std::ifstream src(kReal + "imu_data.txt");
  std::ofstream dst(dir.file("imu.txt"));
  const double toff = 1034771.506637179;
  std::string line;
  while (std::getline(src, line)) {
    const double t = static_cast<double>(std::stoll(line.substr(0, line.find(',')))) * 1e-9 - toff;
    if (t >= 29.9 && t <= 32.1) dst << line << '\n';
  }
  dst.close();
  fuseBothAndCompare(
      dir,
      {"fuse", "--poses", dir.file("in2.tum"), "--imu", dir.file("imu.txt"), "--extrinsic",
       "-0.007117477,0.044528666,-0.048920956,0.579779597,-0.415983546,0.445214733,-0.540922499",
       "--time-offset", "1034771.506637179"},
      dir.file("held2.tum"), "2 s, 30 Hz poses + IMU");
}

}  // namespace
