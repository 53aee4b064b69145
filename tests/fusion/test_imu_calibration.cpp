// The calibration blocks refined inside the fit (fusion/fit/model/imu_calibration.h): extrinsic
// rotation phi, lever arm l, offset change d, drift change c, through both models' residuals.
//  - split kernels (imu_residual.h) composed as the split fitter does (calibration from the
//    blocks, basis at t(u) = (u - d) / (1 + c) in the fixed segment, time columns from
//    residualTimeRate): Jacobians of EVERY block against central differences and against the
//    reference functors (GyroFunctor / AccelFunctor) evaluated with R_MI = R_ref exp(phi), l and
//    the basis at the shifted time (an independent route);
//  - the coupled DqImuCost with its calibration blocks: the calibration columns against central
//    differences, its residual against the fixed-extrinsic DqImuCost at the shifted basis;
//  - at phi = d = c = 0 both residuals equal the fixed-calibration ones exactly, and the coupled
//    cost of the constant-calibration fast path (no calibration blocks) equals the one with
//    constant blocks bit for bit, Jacobians included;
//  - identity, tiny (1e-8), near-pi and random phi / R_ref, antipodal R_ref signs.
#include <gtest/gtest.h>

#include <random>

#include "dq/exp_log.h"
#include "dq/spline/basis.h"
#include "fusion/fit/model/fit_dq_residual.h"
#include "fusion/fit/model/imu_calibration.h"
#include "fusion/fit/model/imu_residual.h"
#include "fusion/residual_testing.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

constexpr int K = 4;
using test::Params;

const dq::KnotVector& knots() {
  static const dq::KnotVector kv = dq::KnotVector::uniform(K, 0.0, 0.05, 12);
  return kv;
}
constexpr int kSegment = 3;
double segmentTime(double frac) { return knots().segmentStart(kSegment) + frac * 0.05; }

struct CalCase {
  std::string name;
  Eigen::Quaterniond R_ref;
  Eigen::Vector3d phi;
  double d, c;
};

std::vector<CalCase> cases(std::mt19937_64& rng) {
  const Eigen::Quaterniond r = test::randomQuat(rng);
  const Eigen::Quaterniond near_pi =
      dq::quatExp(Eigen::Vector3d(0.0, 0.0, M_PI - 1e-6).normalized() * (M_PI - 1e-6));
  return {{"identity", Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0, 0.0},
          {"tiny", r, Eigen::Vector3d(1e-8, -2e-8, 1e-8), 1e-8, 1e-9},
          {"near pi", near_pi, Eigen::Vector3d(0.01, -0.02, 0.03), 2e-3, 3e-5},
          {"random", r, Eigen::Vector3d(0.05, 0.1, -0.07), -4e-3, -2e-5},
          {"antipodal", Eigen::Quaterniond(-r.coeffs()), Eigen::Vector3d(0.05, 0.1, -0.07), -4e-3,
           -2e-5}};
}

fusion::BiasKnots::Weights oneKnot() {
  fusion::BiasKnots::Weights w;
  w.count = 1;
  return w;
}

std::vector<double> calBlock(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// K coupled control points [8]: a random SE3 walk from a random rotation at position start.
Params randomSe3Walk(std::mt19937_64& rng, const Eigen::Vector3d& start) {
  Params p;
  dq::DualQuaterniond x =
      dq::DualQuaterniond::fromRotationTranslation(test::randomQuat(rng), start);
  std::normal_distribution<double> n(0.0, 0.2);
  for (int i = 0; i < K; ++i) {
    p.emplace_back(x.coeffs().data(), x.coeffs().data() + 8);
    dq::Vector6<double> xi;
    for (int a = 0; a < 6; ++a) xi[a] = n(rng);
    x = (x * dq::DualQuaterniond::exp(xi)).normalized();
  }
  return p;
}

/// The split accelerometer rows of one sample as the split fitter composes them: blocks K
/// rotations, K positions, 1 bias knot, gravity, E_a, phi, l, d, c.
class SplitAccel final : public ceres::CostFunction {
 public:
  SplitAccel(const fusion::ImuCalibrationModel* model, const fusion::GravityModel* g, double u)
      : model_(model), g_(g), u_(u) {
    set_num_residuals(3);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(4);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(3);
    for (int size : {3, 2, 9, 3, 3, 1, 1}) mutable_parameter_block_sizes()->push_back(size);
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const int c0 = 2 * K + 3;
    const fusion::ImuCalibration cal =
        fusion::ImuCalibration::at(*model_, p[c0], p[c0 + 1], p[c0 + 2], p[c0 + 3]);
    const fusion::ImuCalibrationBlocks idx{c0, c0 + 1, c0 + 2, c0 + 3};
    const double t = cal.time(u_);
    const fusion::JacobianWriter w(J, parameter_block_sizes().data(), 0, false);
    fusion::AccelKernel<K>::evaluate(knots().basis<K>(kSegment, t, 2), meas_, oneKnot(), cal, *g_,
                                     kInv, p, r, J ? &w : nullptr, idx);
    if (J && fusion::wantsTime(w, idx)) {
      const Eigen::Vector3d rate = fusion::residualTimeRate<K>(
          knots(), kSegment, t, 2, [&](const dq::CumulativeBasis<K>& b) {
            Eigen::Vector3d x;
            fusion::AccelKernel<K>::evaluate(b, meas_, oneKnot(), cal, *g_, kInv, p, x.data(),
                                             nullptr);
            return x;
          });
      fusion::writeTimeJacobians<3>(w, idx, cal, t, rate);
    }
    return true;
  }
  static constexpr double kInv = 1.0 / 0.02;
  Eigen::Vector3d meas_{0.5, -9.6, 0.8};

 private:
  const fusion::ImuCalibrationModel* model_;
  const fusion::GravityModel* g_;
  double u_;
};

/// The split gyro rows of one sample: blocks K rotations, 1 bias knot, E_g, phi, d, c.
class SplitGyro final : public ceres::CostFunction {
 public:
  SplitGyro(const fusion::ImuCalibrationModel* model, double u) : model_(model), u_(u) {
    set_num_residuals(3);
    for (int i = 0; i < K; ++i) mutable_parameter_block_sizes()->push_back(4);
    for (int size : {3, 9, 3, 1, 1}) mutable_parameter_block_sizes()->push_back(size);
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const int c0 = K + 2;
    const double no_lever[3] = {0.0, 0.0, 0.0};
    const fusion::ImuCalibration cal =
        fusion::ImuCalibration::at(*model_, p[c0], no_lever, p[c0 + 1], p[c0 + 2]);
    const fusion::ImuCalibrationBlocks idx{c0, -1, c0 + 1, c0 + 2};
    const double t = cal.time(u_);
    const fusion::JacobianWriter w(J, parameter_block_sizes().data(), 0, false);
    fusion::GyroKernel<K>::evaluate(knots().basis<K>(kSegment, t, 1), meas_, oneKnot(), cal, kInv,
                                    p, r, J ? &w : nullptr, idx);
    if (J && fusion::wantsTime(w, idx)) {
      const Eigen::Vector3d rate = fusion::residualTimeRate<K>(
          knots(), kSegment, t, 1, [&](const dq::CumulativeBasis<K>& b) {
            Eigen::Vector3d x;
            fusion::GyroKernel<K>::evaluate(b, meas_, oneKnot(), cal, kInv, p, x.data(), nullptr);
            return x;
          });
      fusion::writeTimeJacobians<3>(w, idx, cal, t, rate);
    }
    return true;
  }
  static constexpr double kInv = 1.0 / 4e-3;
  Eigen::Vector3d meas_{0.3, -0.1, 0.2};

 private:
  const fusion::ImuCalibrationModel* model_;
  double u_;
};

/// R_MI = R_ref exp(phi) and the basis at (u - d) / (1 + c): the reference functors' inputs.
fusion::ImuExtrinsic extrinsicOf(const fusion::ImuCalibrationModel& m,
                                 const std::vector<double>& phi, const std::vector<double>& l) {
  fusion::ImuExtrinsic x;
  x.R_MI =
      (m.marker_R_ref * dq::quatExp(Eigen::Vector3d(phi[0], phi[1], phi[2]))).toRotationMatrix();
  x.p_MI = Eigen::Vector3d(l[0], l[1], l[2]);
  return x;
}
double shifted(double u, double d, double c) { return (u - d) / (1.0 + c); }

TEST(ImuCalibration, SplitKernelsJacobiansMatchCentralDifferencesAndTheReferenceFunctors) {
  std::mt19937_64 rng(101);
  const fusion::GravityModel gm =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0.1, 0.2, -1.0), 9.81);
  for (const CalCase& cc : cases(rng)) {
    for (double frac : {0.0, 0.4, 1.0}) {
      const std::string what = cc.name + ", u " + std::to_string(frac);
      fusion::ImuCalibrationModel model;
      model.marker_R_ref = cc.R_ref;
      model.lever_free = true;
      const double u = segmentTime(frac);
      const Params rot = test::rotationBlocks<K>(test::scenarios()[0], rng);
      const Params pos = test::positionBlocks<K>(rng, 0.01);
      const std::vector<double> l{0.08, -0.05, 0.12}, E(9, 0.0), phi = calBlock(cc.phi);
      std::vector<bool> quat;
      // Accelerometer.
      Params pa = test::concat(rot, pos);
      pa.push_back({0.05, -0.03, 0.02});
      pa.push_back({0.03, -0.05});
      pa.push_back(E);
      pa.push_back(phi);
      pa.push_back(l);
      pa.push_back({cc.d});
      pa.push_back({cc.c});
      const SplitAccel accel(&model, &gm, u);
      quat.assign(pa.size(), false);
      for (int i = 0; i < K; ++i) quat[static_cast<std::size_t>(i)] = true;
      test::checkJacobians(
          accel, pa, quat,
          [&](const Params& y) {
            const int c0 = 2 * K + 3;
            const double t = shifted(u, y[c0 + 2][0], y[c0 + 3][0]);
            const fusion::AccelFunctor<K> f{
                knots().basis<K>(kSegment, t, 2),     accel.meas_, oneKnot(),
                extrinsicOf(model, y[c0], y[c0 + 1]), gm,          SplitAccel::kInv};
            return test::callFunctor(f, Params(y.begin(), y.begin() + c0), 3);
          },
          // The time columns are a central difference over t (step kTimeStep knots = 5e-5 s here):
          // measured 9.5e-6 relative at the segment end; the analytic columns pass 2e-6.
          2e-5, "accel, " + what);
      // Gyro.
      Params pg = rot;
      pg.push_back({0.01, -0.02, 0.005});
      pg.push_back(E);
      pg.push_back(phi);
      pg.push_back({cc.d});
      pg.push_back({cc.c});
      const SplitGyro gyro(&model, u);
      quat.assign(pg.size(), false);
      for (int i = 0; i < K; ++i) quat[static_cast<std::size_t>(i)] = true;
      test::checkJacobians(
          gyro, pg, quat,
          [&](const Params& y) {
            const int c0 = K + 2;
            const double t = shifted(u, y[c0 + 1][0], y[c0 + 2][0]);
            const fusion::GyroFunctor<K> f{knots().basis<K>(kSegment, t, 1), gyro.meas_, oneKnot(),
                                           extrinsicOf(model, y[c0], {0.0, 0.0, 0.0}),
                                           SplitGyro::kInv};
            return test::callFunctor(f, Params(y.begin(), y.begin() + c0), 3);
          },
          2e-6, "gyro, " + what);
    }
  }
}

TEST(ImuCalibration, AtTheStartValuesTheResidualsAreTheFixedCalibrationOnes) {
  std::mt19937_64 rng(7);
  const fusion::GravityModel gm =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0.1, 0.2, -1.0), 9.81);
  fusion::ImuCalibrationModel model;
  model.marker_R_ref = test::randomQuat(rng);
  const std::vector<double> l{0.08, -0.05, 0.12};
  const double u = segmentTime(0.3);
  const Params rot = test::rotationBlocks<K>(test::scenarios()[0], rng);
  Params pa = test::concat(rot, test::positionBlocks<K>(rng, 0.01));
  pa.push_back({0.05, -0.03, 0.02});
  pa.push_back({0.03, -0.05});
  pa.push_back(std::vector<double>(9, 0.0));
  const fusion::ImuExtrinsic x = extrinsicOf(model, {0.0, 0.0, 0.0}, l);
  const double inv = SplitAccel::kInv;
  const fusion::AccelCost<K> fixed(knots().basis<K>(kSegment, u, 2),
                                   Eigen::Vector3d(0.5, -9.6, 0.8), oneKnot(), x, &gm, &inv);
  Params pc = pa;
  for (const std::vector<double>& b : Params{{0.0, 0.0, 0.0}, l, {0.0}, {0.0}}) pc.push_back(b);
  const SplitAccel accel(&model, &gm, u);
  EXPECT_EQ(test::evaluate(accel, pc, false).r, test::evaluate(fixed, pa, false).r);
}

TEST(ImuCalibration, DqImuCostCalibrationColumnsMatchCentralDifferences) {
  std::mt19937_64 rng(23);
  const double inv_g = 3.0, inv_a = 0.7;
  fusion::BiasKnots::Weights bias;
  bias.count = 2;
  bias.w[0] = 0.3;
  bias.w[1] = 0.7;
  const fusion::GravityModel g =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(0.1, -0.2, -1.0), 9.81);
  const Eigen::Vector3d gyro(0.3, -0.1, 0.2), accel(0.3, 9.7, 0.2);
  for (const CalCase& cc : cases(rng)) {
    for (double frac : {0.0, 0.6, 1.0}) {
      SCOPED_TRACE(cc.name + ", u " + std::to_string(frac));
      fusion::ImuCalibrationModel model;
      model.marker_R_ref = cc.R_ref;
      model.lever_free = true;
      const double u = segmentTime(frac);
      Params p = randomSe3Walk(rng, Eigen::Vector3d(0.2, -0.1, 1.0));
      const std::vector<double> b0{0.01, -0.02, 0.03}, b1{-0.01, 0.02, 0.04}, E(9, 0.0),
          l{0.05, -0.03, 0.08};
      for (const std::vector<double>& b : Params{b0, b1, E, b1, b0, {0.02, -0.03}, E})
        p.push_back(b);
      const std::size_t c0 = p.size();
      for (const std::vector<double>& b : Params{calBlock(cc.phi), l, {cc.d}, {cc.c}})
        p.push_back(b);
      const fusion::DqImuTiming timing{&model, &knots(), kSegment, u};
      const fusion::DqImuCost<K> cost(knots().basis<K>(kSegment, u, 2), gyro, accel, bias, &g,
                                      &inv_g, &inv_a, timing);
      const test::Evaluation e = test::evaluate(cost, p);
      const double r_scale = e.r.cwiseAbs().maxCoeff();
      for (std::size_t b = c0; b < p.size(); ++b) {
        auto f = [&](const Eigen::VectorXd& v) {
          Params y = p;
          y[b].assign(v.data(), v.data() + v.size());
          return test::evaluate(cost, y, false).r;
        };
        const Eigen::VectorXd x0 =
            Eigen::Map<const Eigen::VectorXd>(p[b].data(), static_cast<Eigen::Index>(p[b].size()));
        const Eigen::MatrixXd num = test::centralDiff(f, x0);
        EXPECT_LT(test::jacobianError(e.J[b], num, r_scale), 2e-6) << "block " << b << "\n"
                                                                   << e.J[b] << "\nvs\n"
                                                                   << num;
      }
      // The residual: the fixed-extrinsic cost at R_ref exp(phi), l and the shifted basis.
      const fusion::DqImuCost<K> fixed(knots().basis<K>(kSegment, shifted(u, cc.d, cc.c), 2), gyro,
                                       accel, bias, extrinsicOf(model, p[c0], l), &g, &inv_g,
                                       &inv_a);
      const Eigen::VectorXd rf =
          test::evaluate(fixed, Params(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(c0)),
                         false)
              .r;
      EXPECT_LT((rf - e.r).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, r_scale));
      if (cc.phi.isZero() && cc.d == 0.0 && cc.c == 0.0) EXPECT_EQ(rf, e.r);
    }
  }
}

/// Residual and the Jacobians of blocks [0, wanted) of cost at p (the other blocks' Jacobians not
/// requested, as Ceres and the banded solver do for constant blocks).
test::Evaluation evaluateFirstBlocks(const ceres::CostFunction& cost, const Params& p,
                                     std::size_t wanted) {
  test::Evaluation e;
  e.r.resize(cost.num_residuals());
  std::vector<std::vector<double>> storage(p.size());
  std::vector<double*> jp(p.size(), nullptr);
  for (std::size_t b = 0; b < wanted; ++b) {
    storage[b].assign(static_cast<std::size_t>(cost.num_residuals()) * p[b].size(),
                      0.0);  // unwritten entries: 0 in both
    jp[b] = storage[b].data();
  }
  const std::vector<const double*> ptr = test::pointers(p);
  EXPECT_TRUE(cost.Evaluate(ptr.data(), e.r.data(), jp.data()));
  for (std::size_t b = 0; b < wanted; ++b)
    e.J.push_back(
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            storage[b].data(), cost.num_residuals(), static_cast<Eigen::Index>(p[b].size())));
  return e;
}

TEST(ImuCalibration, DqImuCostFixedCalibrationEqualsTheConstantBlocksBitForBit) {
  // The fitter's constant-calibration fast path (FitCore::calibration_fixed_): the coupled IMU
  // cost without calibration blocks, at the calibration built once from the blocks' start values
  // (ImuCalibration::at), against the cost with the blocks appended and held constant: the same
  // residual and Jacobians exactly, for identity, tiny, near-pi, random and antipodal R_ref, with
  // and without a free lever arm, at the segment's start, inside and end.
  std::mt19937_64 rng(31);
  const double inv_g = 2.0, inv_a = 0.9;
  fusion::BiasKnots::Weights bias;
  bias.count = 2;
  bias.w[0] = 0.4;
  bias.w[1] = 0.6;
  const fusion::GravityModel g =
      fusion::GravityModel::fromDirection(Eigen::Vector3d(-0.1, 0.2, -1.0), 9.81);
  const Eigen::Vector3d gyro(-0.2, 0.1, 0.4), accel(0.1, 9.9, -0.3);
  for (const CalCase& cc : cases(rng)) {
    for (bool lever_free : {false, true}) {
      for (double frac : {0.0, 0.6, 1.0}) {
        SCOPED_TRACE(cc.name + (lever_free ? ", lever free" : "") + ", u " + std::to_string(frac));
        fusion::ImuCalibrationModel model;
        model.marker_R_ref = cc.R_ref;
        model.lever_free = lever_free;
        const double u = segmentTime(frac);
        Params p = randomSe3Walk(rng, Eigen::Vector3d(-0.3, 0.1, 1.2));
        std::vector<double> E(9, 0.0);
        E[1] = 2e-3;
        E[5] = -1e-3;
        for (const std::vector<double>& b : Params{{0.01, 0.02, -0.03},
                                                   {0.02, -0.01, 0.01},
                                                   E,
                                                   {0.1, 0.0, -0.1},
                                                   {0.05, 0.02, 0.0},
                                                   {0.01, -0.02},
                                                   E})
          p.push_back(b);
        const std::size_t c0 = p.size();
        const std::vector<double> zero3(3, 0.0),
            l = lever_free ? std::vector<double>(3, 0.0) : std::vector<double>{0.05, -0.03, 0.08};
        Params pc = p;
        for (const std::vector<double>& b : Params{zero3, l, {0.0}, {0.0}}) pc.push_back(b);
        const fusion::DqImuTiming timing{&model, &knots(), kSegment, u};
        const fusion::DqImuCost<K> blocks(knots().basis<K>(kSegment, u, 2), gyro, accel, bias, &g,
                                          &inv_g, &inv_a, timing);
        const fusion::ImuCalibration cal = fusion::ImuCalibration::at(
            model, zero3.data(), l.data(), pc[c0 + 2].data(), pc[c0 + 3].data());
        const fusion::DqImuCost<K> fixed(knots().basis<K>(kSegment, u, 2), gyro, accel, bias, cal,
                                         &g, &inv_g, &inv_a);
        ASSERT_EQ(fixed.parameter_block_sizes().size(), c0);
        const test::Evaluation a = evaluateFirstBlocks(blocks, pc, c0),
                               b = evaluateFirstBlocks(fixed, p, c0);
        EXPECT_EQ(a.r, b.r);
        for (std::size_t k = 0; k < c0; ++k) EXPECT_EQ(a.J[k], b.J[k]) << "block " << k;
      }
    }
  }
}

TEST(ImuCalibration, RecenterKeepsTheRotationAndTimeMapsBackExactly) {
  fusion::ImuCalibrationModel m;
  m.marker_R_ref = dq::quatExp(Eigen::Vector3d(0.3, -2.0, 1.0));
  double phi[3] = {0.2, -0.1, 0.05};
  const Eigen::Quaterniond before = m.rotation(phi);
  m.recenter(phi);
  EXPECT_EQ(phi[0], 0.0);
  EXPECT_LT(before.angularDistance(m.rotation(phi)), 1e-15);
  const double l[3] = {0, 0, 0}, d = 2e-3, c = 5e-6;
  const fusion::ImuCalibration cal = fusion::ImuCalibration::at(m, phi, l, &d, &c);
  EXPECT_NEAR(cal.time(10.0) * (1.0 + c) + d, 10.0, 1e-14);
  EXPECT_FALSE(cal.lever);
  const double zero = 0.0;
  EXPECT_EQ(fusion::ImuCalibration::at(m, phi, l, &zero, &zero).time(10.0), 10.0);
}

}  // namespace
