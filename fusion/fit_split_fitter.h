// The split (R3 x SO3) fitter of order K: its trajectory representation, costs and FitCore
// hooks (internal; instantiated once per order in fit_problem_k<K>.cpp, dispatched by
// fit_problem.cpp). Everything representation-independent (noise / IMU / bias / gravity
// initialization, the IMU, bias-walk and intrinsic blocks, per-segment stacking, the solve,
// the rounds loop with noise and smoothness re-estimation and gating, the report) is
// fitcore::FitCore (fit_common.h).
//
// Parameter blocks: n rotation control points [x y z w] (RightQuaternionManifold), n position
// control points [3], plus FitCore's gyro / accel bias knots, gravity direction and IMU
// intrinsics. Costs: per pose sample one rotation and (full poses) one translation cost (the
// robust loss as FitCore's gates); per IMU sample one gyro and one accel cost; per segment one
// translation-smoothness and one rotation-smoothness cost. FitCore stacks the costs of one
// segment into three Ceres residual blocks (stacked_cost.h): rotation rows (pose rotation,
// gyro, rotation smoothness), position rows (pose translation, translation smoothness) and
// accel rows. Every block touches only K consecutive control points (+ a few global blocks),
// so the normal matrix is banded (plus a thin border) and the banded solver factors it in
// O(n); cost and memory are linear in duration.
// Noise / smoothness re-estimation (FitCore): scalar banded surrogates with B_i, B_i', B_i''
// as per-control-point weights; the translation prior enters them by its exact Gram block
// F^T F, the rotation prior by the quadrature of its residual.
#pragma once

#include <ceres/ceres.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "dq/spline/pose_spline.h"
#include "dq/spline/basis.h"
#include "fusion/fit.h"
#include "fusion/fit_common.h"
#include "fusion/fit_internal.h"
#include "fusion/imu_residual.h"
#include "fusion/noise_estimation.h"
#include "fusion/pose_residual.h"
#include "fusion/quaternion_manifold.h"
#include "fusion/smoothness_residual.h"

namespace fusion::detail {
namespace split {

constexpr int kRotationQuadrature = 3;

/// Wraps a templated functor whose residual is multiplied at call time by *scale * gate.
template <typename F>
struct ScaledFunctor {
  F f;
  int num_residuals;
  const double* scale;
  const double* gate;  // may be null
  template <typename T>
  bool operator()(T const* const* p, T* r) const {
    if (!f(p, r)) return false;
    const double s = *scale * (gate ? *gate : 1.0);
    for (int k = 0; k < num_residuals; ++k) r[k] *= T(s);
    return true;
  }
};

template <int K>
class SplitFitter final : public fitcore::FitCore<K, SplitFitter<K>> {
  using Base = fitcore::FitCore<K, SplitFitter<K>>;
  friend Base;

 public:
  SplitFitter(FitSetup setup, const FitOptions& options) : Base(std::move(setup), options) {}
  ~SplitFitter() { this->problem_.reset(); }  // before the costs it refers to

 private:
  using Group = typename Base::Group;

  // ---------------------------------------------------------------- FitCore hooks
  void initControlPoints(const std::vector<Eigen::Quaterniond>& q0, const std::vector<Eigen::Vector3d>& p0) {
    const int n = this->n_;
    rot_.resize(4 * static_cast<std::size_t>(n));
    pos_.resize(3 * static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      Eigen::Map<Eigen::Vector4d>{rotBlock(i)} = q0[i].coeffs();
      Eigen::Map<Eigen::Vector3d>{posBlock(i)} = p0[i];
      this->problem_->AddParameterBlock(rotBlock(i), 4, &manifold_);
      this->problem_->AddParameterBlock(posBlock(i), 3);
    }
  }

  void addPoseResiduals(const fitcore::PoseRow<K>& row, const dq::CumulativeBasis<K>& b, const Eigen::Quaterniond& q,
                        const Eigen::Vector3d& p) {
    fitcore::StreamNoise& nz = this->noise_[static_cast<std::size_t>(row.stream)];
    auto c = std::make_unique<PoseCosts>();
    c->rot = std::make_unique<RotationMeasurementCost<K>>(b, q, &nz.inv_rot);
    segmentBlocks(row.segment, true, false);
    addResidual(row.segment, Base::kRotGroup, c->rot.get(), [&] { return RotationMeasurementFunctor<K>{b, q, 1.0}; }, 3,
                &nz.inv_rot, &c->rot_gate);
    if (row.has_pos) {
      c->pos = std::make_unique<PositionMeasurementCost<K>>(b, p, &nz.inv_trans);
      segmentBlocks(row.segment, false, true);
      addResidual(row.segment, Base::kPosGroup, c->pos.get(), [&] { return PositionMeasurementFunctor<K>{b, p, 1.0}; }, 3,
                  &nz.inv_trans, &c->pos_gate);
    }
    pose_costs_.push_back(std::move(c));
  }

  void addImuResiduals(const fitcore::ImuRow<K>& row, const dq::CumulativeBasis<K>& b, const Eigen::Vector3d& gyro,
                       const Eigen::Vector3d& accel) {
    ImuCosts c;
    c.gyro = std::make_unique<GyroCost<K>>(b, gyro, row.bias, this->extrinsic_.R_MI, &this->inv_gyro_);
    segmentBlocks(row.segment, true, false);
    this->gyroBlocks(row, &blocks_);
    addResidual(row.segment, Base::kRotGroup, c.gyro.get(), [&] { return GyroFunctor<K>{b, gyro, row.bias, this->extrinsic_, 1.0}; },
                3, &this->inv_gyro_, nullptr);
    c.accel = std::make_unique<AccelCost<K>>(b, accel, row.bias, this->extrinsic_, &this->gravity_, &this->inv_accel_);
    segmentBlocks(row.segment, true, true);
    this->accelBlocks(row, &blocks_);
    addResidual(row.segment, Base::kAccelGroup, c.accel.get(), [&] { return AccelFunctorRef{this, b, accel, row.bias}; }, 3,
                &this->inv_accel_, nullptr);
    imu_costs_.push_back(std::move(c));
  }

  /// One translation and one rotation smoothness cost per segment.
  void addSmoothness() {
    const dq::KnotVector& kv = this->setup_.knots;
    const double dt = kv.uniformSpacing();
    smooth_factor_ = positionSmoothnessFactor<K>(dt);
    smooth_gram_ = smooth_factor_.transpose() * smooth_factor_;
    const GaussLegendre gl = GaussLegendre::onUnitInterval(kRotationQuadrature);
    for (std::size_t q = 0; q < gl.nodes.size(); ++q) {
      quad_bases_.push_back(dq::uniformCumulativeBasis<K>(gl.nodes[q], 1.0 / dt, 2));
      quad_b2_.push_back(dq::basisFromCumulative<K>(quad_bases_.back().d2));
      quad_scales_.push_back(std::sqrt(gl.weights[q] * dt));
    }
    for (int s = 0; s < kv.numSegments(); ++s) {
      auto pc = std::make_unique<PositionSmoothnessCost<K>>(smooth_factor_, &this->sqrt_lambda_p_);
      segmentBlocks(s, false, true);
      addResidual(s, Base::kPosGroup, pc.get(), [&] { return PositionSmoothnessRef{&smooth_factor_}; }, 3 * (K - 2),
                  &this->sqrt_lambda_p_, nullptr);
      pos_smooth_.push_back(std::move(pc));
      auto rc = std::make_unique<RotationSmoothnessCost<K>>(&quad_bases_, &quad_scales_, &this->sqrt_lambda_r_);
      segmentBlocks(s, true, false);
      addResidual(s, Base::kRotGroup, rc.get(), [&] { return RotationSmoothnessFunctor<K>{quad_bases_, quad_scales_, 1.0}; },
                  3 * kRotationQuadrature, &this->sqrt_lambda_r_, nullptr);
      rot_smooth_.push_back(std::move(rc));
    }
  }

  void poseRaw(std::size_t j, Eigen::Vector3d* rot, Eigen::Vector3d* trans) const {
    const int s = this->pose_rows_[j].segment;
    const PoseCosts& c = *pose_costs_[j];
    std::array<const double*, K> p;
    rotParams(s, p.data());
    *rot = c.rot->rawResidual(p.data());
    if (c.pos) {
      posParams(s, p.data());
      *trans = c.pos->rawResidual(p.data());
    }
  }
  Eigen::Vector3d gyroRaw(std::size_t j) const {
    const fitcore::ImuRow<K>& row = this->imu_rows_[j];
    std::array<const double*, K + 3> p{};
    rotParams(row.segment, p.data());
    this->gyroParams(row, p.data() + K);
    return imu_costs_[j].gyro->rawResidual(p.data());
  }
  Eigen::Vector3d accelRaw(std::size_t j) const {
    const fitcore::ImuRow<K>& row = this->imu_rows_[j];
    std::array<const double*, 2 * K + 4> p{};
    rotParams(row.segment, p.data());
    posParams(row.segment, p.data() + K);
    this->accelParams(row, p.data() + 2 * K);
    return imu_costs_[j].accel->rawResidual(p.data());
  }
  void setPoseGates(std::size_t j, double rot_gate, double pos_gate) {
    PoseCosts& c = *pose_costs_[j];
    c.rot_gate = rot_gate;
    c.rot->setGate(rot_gate);
    if (c.pos) {
      c.pos_gate = pos_gate;
      c.pos->setGate(pos_gate);
    }
  }

  /// Translation prior: its exact Gram block F^T F; rotation prior: the quadrature (B_i'').
  void addSmoothnessSurrogate(BandedSpd* Nt, BandedSpd* Nr) const {
    for (int s = 0; s < this->setup_.knots.numSegments(); ++s) {
      Nt->addBlock(s, smooth_gram_.data(), K, this->lambda_p_);
      for (std::size_t q = 0; q < quad_b2_.size(); ++q)
        Nr->addOuter(s, quad_b2_[q].data(), K, this->lambda_r_ * quad_scales_[q] * quad_scales_[q]);
    }
  }
  fitcore::SmoothnessTerms smoothnessTerms(const BandedSpd& Nt, const BandedSpd& Nr) const {
    fitcore::SmoothnessTerms t;
    std::array<const double*, K> p;
    for (int s = 0; s < this->setup_.knots.numSegments(); ++s) {
      t.trace_p += Nt.inverseTrace(s, smooth_gram_.data(), K);
      for (std::size_t q = 0; q < quad_b2_.size(); ++q)
        t.trace_r += quad_scales_[q] * quad_scales_[q] * Nr.inverseQuadratic(s, quad_b2_[q].data(), K);
      posParams(s, p.data());
      t.integral_p += pos_smooth_[static_cast<std::size_t>(s)]->integral(p.data());
      rotParams(s, p.data());
      t.integral_r += rot_smooth_[static_cast<std::size_t>(s)]->integral(p.data());
    }
    return t;
  }

  std::shared_ptr<const Trajectory> makeTrajectory() const {
    const int n = this->n_;
    std::vector<Eigen::Quaterniond> q(static_cast<std::size_t>(n));
    std::vector<Eigen::Vector3d> p(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      q[i] = dq::quatFromCoeffs(Eigen::Vector4d(Eigen::Map<const Eigen::Vector4d>(rotBlock(i)))).normalized();
      p[i] = Eigen::Map<const Eigen::Vector3d>(posBlock(i));
    }
    return std::make_shared<SplitTrajectory>(dq::PoseSpline<double>(this->setup_.knots, q, p));
  }
  Coupling coupling() const { return Coupling::kSplit; }

  // ---------------------------------------------------------------- costs
  /// Adds the analytic cost, or (Differentiation::kNumeric) the functor that make_functor()
  /// returns under central differences, wrapped so it reads the same noise scale and gate, on
  /// blocks_ to the (segment, group) stack.
  template <typename MakeFunctor>
  void addResidual(int segment, Group group, ceres::CostFunction* analytic, MakeFunctor make_functor, int num_residuals,
                   const double* scale, const double* gate) {
    ceres::CostFunction* cost = analytic;
    if constexpr (K != 4) {
      if (this->options_.differentiation != Differentiation::kAnalytic)
        throw InputError("numeric differentiation (a benchmark mode) is built for order 4 only");
    } else if (this->options_.differentiation != Differentiation::kAnalytic) {
      using Functor = decltype(make_functor());
      using Wrapped = ScaledFunctor<Functor>;
      auto* c = new ceres::DynamicNumericDiffCostFunction<Wrapped, ceres::CENTRAL>(
          new Wrapped{make_functor(), num_residuals, scale, gate});
      for (int size : analytic->parameter_block_sizes()) c->AddParameterBlock(size);
      c->SetNumResiduals(num_residuals);
      cost = c;
      owned_wrappers_.emplace_back(cost);
    }
    this->addStacked(segment, group, cost, blocks_);
  }

  /// Accel functor reading the (recentred) gravity model at call time.
  struct AccelFunctorRef {
    const SplitFitter* self;
    dq::CumulativeBasis<K> basis;
    Eigen::Vector3d measured;
    BiasKnots::Weights bias;
    template <typename T>
    bool operator()(T const* const* p, T* r) const {
      return AccelFunctor<K>{basis, measured, bias, self->extrinsic_, self->gravity_, 1.0}(p, r);
    }
  };
  /// Position smoothness functor (linear).
  struct PositionSmoothnessRef {
    const Eigen::Matrix<double, K - 2, K>* F;
    template <typename T>
    bool operator()(T const* const* p, T* r) const {
      for (int m = 0; m < K - 2; ++m)
        for (int a = 0; a < 3; ++a) {
          T v(0);
          for (int i = 0; i < K; ++i) v += T((*F)(m, i)) * p[i][a];
          r[m * 3 + a] = v;
        }
      return true;
    }
  };

  // ---------------------------------------------------------------- control points
  void bandBlocks(std::vector<double*>* out) {
    for (int i = 0; i < this->n_; ++i) {
      out->push_back(rotBlock(i));
      out->push_back(posBlock(i));
    }
  }
  double* rotBlock(int i) { return &rot_[4 * static_cast<std::size_t>(i)]; }
  double* posBlock(int i) { return &pos_[3 * static_cast<std::size_t>(i)]; }
  const double* rotBlock(int i) const { return &rot_[4 * static_cast<std::size_t>(i)]; }
  const double* posBlock(int i) const { return &pos_[3 * static_cast<std::size_t>(i)]; }
  /// blocks_ = the rotation and / or position control points of segment s.
  void segmentBlocks(int s, bool rot, bool pos) {
    blocks_.clear();
    if (rot)
      for (int i = 0; i < K; ++i) blocks_.push_back(rotBlock(s + i));
    if (pos)
      for (int i = 0; i < K; ++i) blocks_.push_back(posBlock(s + i));
  }
  void rotParams(int s, const double** out) const {
    for (int i = 0; i < K; ++i) out[i] = rotBlock(s + i);
  }
  void posParams(int s, const double** out) const {
    for (int i = 0; i < K; ++i) out[i] = posBlock(s + i);
  }

  struct PoseCosts {
    std::unique_ptr<RotationMeasurementCost<K>> rot;
    std::unique_ptr<PositionMeasurementCost<K>> pos;  // null for rotation-only streams
    double rot_gate = 1.0, pos_gate = 1.0;            // read by the numeric-diff wrappers
  };
  struct ImuCosts {
    std::unique_ptr<GyroCost<K>> gyro;
    std::unique_ptr<AccelCost<K>> accel;
  };

  std::vector<double> rot_, pos_;  // n x [x y z w], n x [x y z]
  std::vector<double*> blocks_;
  Eigen::Matrix<double, K - 2, K> smooth_factor_;
  Eigen::Matrix<double, K, K> smooth_gram_;  // F^T F
  std::vector<dq::CumulativeBasis<K>> quad_bases_;
  std::vector<std::array<double, K>> quad_b2_;
  std::vector<double> quad_scales_;
  RightQuaternionManifold manifold_;
  std::vector<std::unique_ptr<PoseCosts>> pose_costs_;  // stable addresses (gates)
  std::vector<ImuCosts> imu_costs_;
  std::vector<std::unique_ptr<PositionSmoothnessCost<K>>> pos_smooth_;
  std::vector<std::unique_ptr<RotationSmoothnessCost<K>>> rot_smooth_;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned_wrappers_;
};

}  // namespace split

/// Runs the split fitter of order K (defined in fit_problem_k<K>.cpp).
template <int K>
FitResult fitSplit(FitSetup setup, const FitOptions& options) {
  return split::SplitFitter<K>(std::move(setup), options).run();
}

}  // namespace fusion::detail
