// The split (R3 x SO3) fitter of order K: its trajectory representation, costs and FitCore
// hooks (internal; instantiated once per order in fit_problem_k<K>.cpp, dispatched by
// fit_problem.cpp). Everything representation-independent (noise / IMU / bias / gravity
// initialization, the IMU, bias-walk and intrinsic blocks, per-segment stacking, the solve,
// the rounds loop with noise and smoothness re-estimation and gating, the report) is
// fitcore::FitCore (fusion/fit/core/fit_core.h, compiled once).
//
// Parameter blocks: n rotation control points [x y z w] (RightQuaternionManifold), n position
// control points [3], plus FitCore's gyro / accel bias knots, gravity direction and IMU
// intrinsics. Residual blocks: three per spline segment, each holding every measurement of its
// kind in that segment (the robust loss as FitCore's gates): rotation rows (pose rotations of
// every stream, gyro samples, rotation smoothness), position rows (pose translations,
// translation smoothness) and accel rows. A segment's residual block holds no per-measurement
// data: it refers to the fitter's row tables (FitCore's pose / IMU rows and the prepared
// streams) by index range and evaluates the analytic kernels of pose_residual.h,
// imu_residual.h and smoothness_residual.h, in ambient coordinates for Ceres or in tangent
// coordinates for the banded solver (TangentJacobianCost). So memory per sample is the input
// data and one row, and every block touches only K consecutive control points (+ the bias knots
// of its time and the global blocks): the normal matrix has the envelope structure the banded
// solver factors in time linear in the duration.
// Numeric differentiation (FitOptions::differentiation, a benchmark mode): each segment block
// wrapped in Ceres' central differences of its own residual evaluation.
// Noise / smoothness re-estimation (FitCore): scalar banded surrogates with B_i, B_i', B_i''
// as per-control-point weights; the translation prior enters them by its exact Gram block
// F^T F, the rotation prior by the quadrature of its residual.
#pragma once

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "dq/spline/basis.h"
#include "dq/spline/pose_spline.h"
#include "fusion/fit/core/fit_core.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_internal.h"
#include "fusion/fit/model/imu_residual.h"
#include "fusion/fit/model/pose_residual.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "fusion/fit/model/smoothness_residual.h"
#include "fusion/fit/solver/banded_solver.h"
#include "fusion/fit/solver/jacobian_writer.h"
#include "fusion/fit/solver/noise_estimation.h"

namespace dqpose::fusion::detail {
namespace split {

constexpr int kRotationQuadrature = 3;

/// Central numeric differences of an analytic cost's residuals (Ceres DynamicNumericDiff).
struct NumericResiduals {
  const ceres::CostFunction* cost;
  bool operator()(double const* const* p, double* r) const { return cost->Evaluate(p, r, nullptr); }
};

/// An analytic cost's residuals with Ceres' central-difference Jacobians, keeping its row groups.
class NumericDiffCost final : public ceres::CostFunction, public RowGroupedCost {
 public:
  explicit NumericDiffCost(const ceres::CostFunction* analytic)
      : analytic_(analytic), diff_(new NumericResiduals{analytic}) {
    for (int size : analytic->parameter_block_sizes()) {
      diff_.AddParameterBlock(size);
      mutable_parameter_block_sizes()->push_back(size);
    }
    diff_.SetNumResiduals(analytic->num_residuals());
    set_num_residuals(analytic->num_residuals());
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    return diff_.Evaluate(p, r, J);
  }
  void rowGroups(int* group) const override {
    dynamic_cast<const RowGroupedCost&>(*analytic_).rowGroups(group);
  }

 private:
  const ceres::CostFunction* analytic_;
  ceres::DynamicNumericDiffCostFunction<NumericResiduals, ceres::CENTRAL> diff_;
};

template <int K>
class SplitFitter final : public fitcore::FitCore {
  using Base = fitcore::FitCore;

 public:
  SplitFitter(FitSetup setup, const FitOptions& options) : Base(std::move(setup), options) {}
  ~SplitFitter() { this->problem_.reset(); }  // before the costs it refers to

 private:
  // ---------------------------------------------------------------- FitCore hooks
  void initControlPoints(const std::vector<Eigen::Quaterniond>& q0,
                         const std::vector<Eigen::Vector3d>& p0) override {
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

  /// The three residual blocks of every segment (see the header comment).
  void addCosts() override {
    const dq::KnotVector& kv = this->setup_.knots;
    const int segments = kv.numSegments();
    if (this->has_smoothness_) {
      const double dt = kv.uniformSpacing();
      smooth_factor_ = positionSmoothnessFactor<K>(dt);
      smooth_gram_ = smooth_factor_.transpose() * smooth_factor_;
      const GaussLegendre gl = GaussLegendre::onUnitInterval(kRotationQuadrature);
      for (std::size_t q = 0; q < gl.nodes.size(); ++q) {
        quad_bases_.push_back(dq::uniformCumulativeBasis<K>(gl.nodes[q], 1.0 / dt, 2));
        quad_b2_.push_back(dq::basisFromCumulative<K>(quad_bases_.back().d2));
        quad_scales_.push_back(std::sqrt(gl.weights[q] * dt));
      }
    }
    // Pose rows of one stream are in time order (FitCore::buildProblem), so a segment's rows of
    // a stream are one index range; IMU rows likewise.
    std::vector<std::vector<Range>> pose_ranges(static_cast<std::size_t>(segments));
    const auto& rows = this->pose_rows_;
    for (std::size_t j = 0; j < rows.size();) {
      std::size_t e = j + 1;
      while (e < rows.size() && rows[e].stream == rows[j].stream &&
             rows[e].segment == rows[j].segment)
        ++e;
      pose_ranges[static_cast<std::size_t>(rows[j].segment)].push_back(
          {static_cast<int>(j), static_cast<int>(e)});
      j = e;
    }
    std::vector<Range> imu_ranges(static_cast<std::size_t>(segments), Range{0, 0});
    const auto& imu = this->imu_rows_;
    for (std::size_t j = 0; j < imu.size();) {
      std::size_t e = j + 1;
      while (e < imu.size() && imu[e].segment == imu[j].segment) ++e;
      imu_ranges[static_cast<std::size_t>(imu[j].segment)] = {static_cast<int>(j),
                                                              static_cast<int>(e)};
      j = e;
    }
    std::vector<double*> blocks;
    for (int s = 0; s < segments; ++s) {
      const std::vector<Range>& pr = pose_ranges[static_cast<std::size_t>(s)];
      const Range ir = imu_ranges[static_cast<std::size_t>(s)];
      Segment seg;
      seg.s = s;
      seg.pose_first = static_cast<int>(pose_range_pool_.size());
      pose_range_pool_.insert(pose_range_pool_.end(), pr.begin(), pr.end());
      seg.pose_count = static_cast<int>(pr.size());
      seg.imu = ir;
      if (ir.end > ir.begin) {
        seg.bias_first = imu[static_cast<std::size_t>(ir.begin)].bias.first;
        const auto& last = imu[static_cast<std::size_t>(ir.end - 1)].bias;
        seg.bias_count = last.first + last.count - seg.bias_first;
        if (seg.bias_count > 3) throw std::logic_error("bias knots closer than the spline knots");
      }
      bool any_rot = this->has_smoothness_ || ir.end > ir.begin, any_pos = this->has_smoothness_;
      for (const Range& r : pr) {
        any_rot = true;
        any_pos = any_pos || rows[static_cast<std::size_t>(r.begin)].has_pos;
      }
      if (any_rot) {
        blocks.clear();
        for (int i = 0; i < K; ++i) blocks.push_back(rotBlock(s + i));
        if (ir.end > ir.begin) {
          for (int c = 0; c < seg.bias_count; ++c)
            blocks.push_back(&this->bg_[3 * static_cast<std::size_t>(seg.bias_first + c)]);
          blocks.push_back(this->eg_);
          this->gyroCalibrationBlocks(&blocks);
        }
        addCost(std::make_unique<RotationRows>(this, seg), blocks);
      }
      if (any_pos) {
        blocks.clear();
        for (int i = 0; i < K; ++i) blocks.push_back(posBlock(s + i));
        addCost(std::make_unique<PositionRows>(this, seg), blocks);
      }
      if (ir.end > ir.begin) {
        blocks.clear();
        for (int i = 0; i < K; ++i) blocks.push_back(rotBlock(s + i));
        for (int i = 0; i < K; ++i) blocks.push_back(posBlock(s + i));
        for (int c = 0; c < seg.bias_count; ++c)
          blocks.push_back(&this->ba_[3 * static_cast<std::size_t>(seg.bias_first + c)]);
        blocks.push_back(this->grav_);
        blocks.push_back(this->ea_);
        this->accelCalibrationBlocks(&blocks);
        addCost(std::make_unique<AccelRows>(this, seg), blocks);
      }
    }
  }

  void poseRaw(std::size_t j, Eigen::Vector3d* rot, Eigen::Vector3d* trans) const override {
    const fitcore::PoseRow& row = this->pose_rows_[j];
    std::array<const double*, K> p;
    rotParams(row.segment, p.data());
    const PreparedStream& st = this->setup_.streams[static_cast<std::size_t>(row.stream)];
    const dq::CumulativeBasis<K> b = this->setup_.knots.template basis<K>(row.segment, row.t, 0);
    RotationMeasurementKernel<K>::evaluate(b, st.q[static_cast<std::size_t>(row.index)].conjugate(),
                                           1.0, p.data(), rot->data(), nullptr);
    if (row.has_pos) {
      posParams(row.segment, p.data());
      PositionMeasurementKernel<K>::evaluate(dq::basisFromCumulative<K>(b.value),
                                             st.p[static_cast<std::size_t>(row.index)], 1.0,
                                             p.data(), trans->data(), nullptr);
    }
  }
  Eigen::Vector3d gyroRaw(std::size_t j) const override {
    const fitcore::ImuRow& row = this->imu_rows_[j];
    std::array<const double*, K + 3> p{};
    rotParams(row.segment, p.data());
    this->gyroParams(row, p.data() + K);
    const ImuCalibration cal = this->calibration();
    Eigen::Vector3d r;
    GyroKernel<K>::evaluate(
        this->setup_.knots.template basis<K>(row.segment, cal.time(this->setup_.imu->t[j]), 1),
        this->setup_.imu->gyro[j], row.bias, cal, 1.0, p.data(), r.data(), nullptr);
    return r;
  }
  Eigen::Vector3d accelRaw(std::size_t j) const override {
    const fitcore::ImuRow& row = this->imu_rows_[j];
    std::array<const double*, 2 * K + 4> p{};
    rotParams(row.segment, p.data());
    posParams(row.segment, p.data() + K);
    this->accelParams(row, p.data() + 2 * K);
    const ImuCalibration cal = this->calibration();
    Eigen::Vector3d r;
    AccelKernel<K>::evaluate(
        this->setup_.knots.template basis<K>(row.segment, cal.time(this->setup_.imu->t[j]), 2),
        this->setup_.imu->accel[j], row.bias, cal, this->gravity_, 1.0, p.data(), r.data(),
        nullptr);
    return r;
  }
  void setPoseGates(std::size_t, double, double) override {
  }  // the segment blocks read FitCore's rows
  void setImuGates(std::size_t, double, double) override {}

  /// Translation prior: its exact Gram block F^T F; rotation prior: the quadrature (B_i'').
  void addSmoothnessSurrogate(BandedSpd* Nt, BandedSpd* Nr) const override {
    for (int s = 0; s < this->setup_.knots.numSegments(); ++s) {
      Nt->addBlock(s, smooth_gram_.data(), K, this->lambda_p_);
      for (std::size_t q = 0; q < quad_b2_.size(); ++q)
        Nr->addOuter(s, quad_b2_[q].data(), K, this->lambda_r_ * quad_scales_[q] * quad_scales_[q]);
    }
  }
  fitcore::SmoothnessTerms smoothnessTerms(const BandedSpd& Nt,
                                           const BandedSpd& Nr) const override {
    fitcore::SmoothnessTerms t;
    std::array<const double*, K> p;
    for (int s = 0; s < this->setup_.knots.numSegments(); ++s) {
      t.trace_p += Nt.inverseTrace(s, smooth_gram_.data(), K);
      for (std::size_t q = 0; q < quad_b2_.size(); ++q)
        t.trace_r +=
            quad_scales_[q] * quad_scales_[q] * Nr.inverseQuadratic(s, quad_b2_[q].data(), K);
      posParams(s, p.data());
      t.integral_p += PositionSmoothnessKernel<K>::integral(smooth_factor_, p.data());
      rotParams(s, p.data());
      t.integral_r += RotationSmoothnessKernel<K>::integral(quad_bases_, quad_scales_, p.data());
    }
    return t;
  }

  std::shared_ptr<const Trajectory> makeTrajectory() const override {
    const int n = this->n_;
    std::vector<Eigen::Quaterniond> q(static_cast<std::size_t>(n));
    std::vector<Eigen::Vector3d> p(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      q[i] = dq::quatFromCoeffs(Eigen::Vector4d(Eigen::Map<const Eigen::Vector4d>(rotBlock(i))))
                 .normalized();
      p[i] = Eigen::Map<const Eigen::Vector3d>(posBlock(i));
    }
    return std::make_shared<SplitTrajectory>(dq::PoseSpline<double>(this->setup_.knots, q, p));
  }
  Coupling coupling() const override { return Coupling::kSplit; }

  // ---------------------------------------------------------------- segment residual blocks
  struct Range {
    int begin = 0, end = 0;
  };
  /// What one segment's residual blocks evaluate: its index, its pose row ranges (one per
  /// stream, in pose_range_pool_), its IMU rows and the bias knots they use.
  struct Segment {
    int s = 0;
    int pose_first = 0, pose_count = 0;
    Range imu;
    int bias_first = 0, bias_count = 0;
  };

  /// Base of the three segment blocks: zeroes the Jacobians, evaluates in ambient (Ceres) or
  /// tangent (banded solver) coordinates.
  class SegmentCost : public TangentJacobianCost, public RowGroupedCost {
   public:
    SegmentCost(const SplitFitter* fitter, const Segment& seg) : f_(fitter), seg_(seg) {}
    bool Evaluate(double const* const* p, double* r, double** J) const override {
      return run(p, r, J, false);
    }
    bool EvaluateTangent(double const* const* p, double* r, double** J) const override {
      return run(p, r, J, true);
    }

   protected:
    /// Block k's row length: 4 for a rotation in ambient mode, 3 in tangent mode, else its size.
    void strides(bool tangent, int* out) const {
      const std::vector<int>& sizes = parameter_block_sizes();
      for (std::size_t k = 0; k < sizes.size(); ++k)
        out[k] = sizes[k] == 4 && tangent ? 3 : sizes[k];
    }
    void zero(double** J, const int* stride) const {
      if (J == nullptr) return;
      const std::size_t rows = static_cast<std::size_t>(num_residuals());
      for (std::size_t k = 0; k < parameter_block_sizes().size(); ++k)
        if (J[k] != nullptr)
          std::fill(J[k], J[k] + rows * static_cast<std::size_t>(stride[k]), 0.0);
    }
    /// The pose rows of this segment, in order.
    template <typename F>
    void forPoseRows(F&& f) const {
      for (int k = 0; k < seg_.pose_count; ++k) {
        const Range& r = f_->pose_range_pool_[static_cast<std::size_t>(seg_.pose_first + k)];
        for (int j = r.begin; j < r.end; ++j)
          f(static_cast<std::size_t>(j), f_->pose_rows_[static_cast<std::size_t>(j)]);
      }
    }
    virtual bool run(double const* const* p, double* r, double** J, bool tangent) const = 0;

    const SplitFitter* f_;
    Segment seg_;
  };

  /// Blocks: K rotations, then (with IMU rows) the gyro-bias knots and E_g. Rows: 3 per pose
  /// rotation, 3 per gyro sample, 3 per rotation-smoothness node.
  class RotationRows final : public SegmentCost {
   public:
    void rowGroups(int* group) const override {
      int row = 0;
      this->forPoseRows([&](std::size_t j, const fitcore::PoseRow&) {
        std::fill(group + row, group + row + 3, this->f_->cvGroup(j));
        row += 3;
      });
      const int gyro = 3 * (this->seg_.imu.end - this->seg_.imu.begin);
      std::fill(group + row, group + row + gyro, static_cast<int>(fitcore::kGyroRows));
      std::fill(group + row + gyro, group + this->num_residuals(),
                static_cast<int>(fitcore::kRotationPriorRows));
    }
    RotationRows(const SplitFitter* f, const Segment& seg) : SegmentCost(f, seg) {
      int rows = 0;
      this->forPoseRows([&](std::size_t, const fitcore::PoseRow&) { rows += 3; });
      rows += 3 * (seg.imu.end - seg.imu.begin);
      if (f->has_smoothness_) rows += 3 * static_cast<int>(f->quad_bases_.size());
      this->set_num_residuals(rows);
      for (int i = 0; i < K; ++i) this->mutable_parameter_block_sizes()->push_back(4);
      if (seg.imu.end > seg.imu.begin) {
        for (int c = 0; c < seg.bias_count; ++c)
          this->mutable_parameter_block_sizes()->push_back(3);
        this->mutable_parameter_block_sizes()->push_back(9);
        if (!f->calibration_fixed_)
          for (int size : {3, 1, 1})
            this->mutable_parameter_block_sizes()->push_back(size);  // gyroCalibrationBlocks
      }
    }

   private:
    bool run(double const* const* p, double* r, double** J, bool tangent) const override {
      const SplitFitter& f = *this->f_;
      const Segment& seg = this->seg_;
      std::array<int, K + 7> stride{};
      this->strides(tangent, stride.data());
      this->zero(J, stride.data());
      const dq::KnotVector& kv = f.setup_.knots;
      int row = 0;
      this->forPoseRows([&](std::size_t, const fitcore::PoseRow& pr) {
        const double scale = f.noise_[static_cast<std::size_t>(pr.stream)].inv_rot * pr.rot_gate;
        if (scale == 0.0) {  // gated out: zero rows
          std::fill(r + row, r + row + 3, 0.0);
        } else {
          const JacobianWriter w(J, stride.data(), row, tangent);
          const Eigen::Quaterniond& q = f.setup_.streams[static_cast<std::size_t>(pr.stream)]
                                            .q[static_cast<std::size_t>(pr.index)];
          RotationMeasurementKernel<K>::evaluate(kv.template basis<K>(seg.s, pr.t, 0),
                                                 q.conjugate(), scale, p, r + row,
                                                 J ? &w : nullptr);
        }
        row += 3;
      });
      const PreparedImu* imu = f.setup_.imu ? &*f.setup_.imu : nullptr;
      std::array<const double*, K + 6> mp{};
      std::array<double*, K + 6> mj{};
      std::array<int, K + 6> ms{};
      const int e = K + seg.bias_count;  // E_g, then the calibration blocks (none if fixed)
      const int trailing = f.calibration_fixed_ ? 1 : 4;
      const ImuCalibration cal =
          seg.imu.end > seg.imu.begin ? f.calibrationAt(p + e + 1, true) : ImuCalibration{};
      for (int j = seg.imu.begin; j < seg.imu.end; ++j) {
        const fitcore::ImuRow& ir = f.imu_rows_[static_cast<std::size_t>(j)];
        const int nb = ir.bias.count, b0 = K + ir.bias.first - seg.bias_first;
        for (int i = 0; i < K; ++i) mp[i] = p[i], mj[i] = J ? J[i] : nullptr, ms[i] = stride[i];
        for (int c = 0; c < nb; ++c)
          mp[K + c] = p[b0 + c], mj[K + c] = J ? J[b0 + c] : nullptr, ms[K + c] = 3;
        for (int c = 0; c < trailing; ++c) {  // E_g, rotation, offset, drift
          mp[K + nb + c] = p[e + c];
          mj[K + nb + c] = J ? J[e + c] : nullptr;
          ms[K + nb + c] = stride[e + c];
        }
        const ImuCalibrationBlocks idx =
            f.calibration_fixed_ ? ImuCalibrationBlocks{}
                                 : ImuCalibrationBlocks{K + nb + 1, -1, K + nb + 2, K + nb + 3};
        const JacobianWriter w(mj.data(), ms.data(), row, tangent);
        const std::size_t jj = static_cast<std::size_t>(j);
        const double t = cal.time(imu->t[jj]);
        GyroKernel<K>::evaluate(kv.template basis<K>(seg.s, t, 1), imu->gyro[jj], ir.bias, cal,
                                f.inv_gyro_ * ir.gyro_gate, mp.data(), r + row, J ? &w : nullptr,
                                idx);
        if (J && wantsTime(w, idx)) {
          const Eigen::Vector3d rate =
              residualTimeRate<K>(kv, seg.s, t, 1, [&](const dq::CumulativeBasis<K>& b) {
                Eigen::Vector3d x;
                GyroKernel<K>::evaluate(b, imu->gyro[jj], ir.bias, cal, f.inv_gyro_ * ir.gyro_gate,
                                        mp.data(), x.data(), nullptr);
                return x;
              });
          writeTimeJacobians<3>(w, idx, cal, t, rate);
        }
        row += 3;
      }
      if (f.has_smoothness_) {
        const JacobianWriter w(J, stride.data(), row, tangent);
        RotationSmoothnessKernel<K>::evaluate(f.quad_bases_, f.quad_scales_, f.sqrt_lambda_r_, p,
                                              r + row, J ? &w : nullptr);
      }
      return true;
    }
  };

  /// Blocks: K positions. Rows: 3 per pose translation, 3 (K - 2) of the translation smoothness.
  class PositionRows final : public SegmentCost {
   public:
    void rowGroups(int* group) const override {
      int row = 0;
      this->forPoseRows([&](std::size_t j, const fitcore::PoseRow& pr) {
        if (!pr.has_pos) return;
        std::fill(group + row, group + row + 3, this->f_->cvGroup(j));
        row += 3;
      });
      std::fill(group + row, group + this->num_residuals(),
                static_cast<int>(fitcore::kPositionPriorRows));
    }
    PositionRows(const SplitFitter* f, const Segment& seg) : SegmentCost(f, seg) {
      int rows = 0;
      this->forPoseRows(
          [&](std::size_t, const fitcore::PoseRow& pr) { rows += pr.has_pos ? 3 : 0; });
      if (f->has_smoothness_) rows += 3 * (K - 2);
      this->set_num_residuals(rows);
      for (int i = 0; i < K; ++i) this->mutable_parameter_block_sizes()->push_back(3);
    }

   private:
    bool run(double const* const* p, double* r, double** J, bool tangent) const override {
      const SplitFitter& f = *this->f_;
      const Segment& seg = this->seg_;
      const std::array<int, K> stride = filled<K>(3);
      this->zero(J, stride.data());
      const dq::KnotVector& kv = f.setup_.knots;
      int row = 0;
      this->forPoseRows([&](std::size_t, const fitcore::PoseRow& pr) {
        if (!pr.has_pos) return;
        const JacobianWriter w(J, stride.data(), row, tangent);
        const Eigen::Vector3d& m = f.setup_.streams[static_cast<std::size_t>(pr.stream)]
                                       .p[static_cast<std::size_t>(pr.index)];
        const double scale = f.noise_[static_cast<std::size_t>(pr.stream)].inv_trans * pr.pos_gate;
        PositionMeasurementKernel<K>::evaluate(
            dq::basisFromCumulative<K>(kv.template basis<K>(seg.s, pr.t, 0).value), m, scale, p,
            r + row, J ? &w : nullptr);
        row += 3;
      });
      if (f.has_smoothness_) {
        const JacobianWriter w(J, stride.data(), row, tangent);
        PositionSmoothnessKernel<K>::evaluate(f.smooth_factor_, f.sqrt_lambda_p_, p, r + row,
                                              J ? &w : nullptr);
      }
      return true;
    }
  };

  /// Blocks: K rotations, K positions, the accel-bias knots, gravity d, E_a. Rows: 3 per sample.
  class AccelRows final : public SegmentCost {
   public:
    void rowGroups(int* group) const override {
      std::fill(group, group + this->num_residuals(), static_cast<int>(fitcore::kAccelRows));
    }
    AccelRows(const SplitFitter* f, const Segment& seg) : SegmentCost(f, seg) {
      this->set_num_residuals(3 * (seg.imu.end - seg.imu.begin));
      for (int i = 0; i < K; ++i) this->mutable_parameter_block_sizes()->push_back(4);
      for (int i = 0; i < K; ++i) this->mutable_parameter_block_sizes()->push_back(3);
      for (int c = 0; c < seg.bias_count; ++c) this->mutable_parameter_block_sizes()->push_back(3);
      this->mutable_parameter_block_sizes()->push_back(2);
      this->mutable_parameter_block_sizes()->push_back(9);
      if (!f->calibration_fixed_)
        for (int size : {3, 3, 1, 1})
          this->mutable_parameter_block_sizes()->push_back(size);  // accelCalibrationBlocks
    }

   private:
    bool run(double const* const* p, double* r, double** J, bool tangent) const override {
      const SplitFitter& f = *this->f_;
      const Segment& seg = this->seg_;
      std::array<int, 2 * K + 9> stride{};
      this->strides(tangent, stride.data());
      this->zero(J, stride.data());
      const dq::KnotVector& kv = f.setup_.knots;
      const PreparedImu& imu = *f.setup_.imu;
      std::array<const double*, 2 * K + 8> mp{};
      std::array<double*, 2 * K + 8> mj{};
      std::array<int, 2 * K + 8> ms{};
      const int g =
          2 * K + seg.bias_count;  // gravity, E_a, then the calibration blocks (none if fixed)
      const int trailing = f.calibration_fixed_ ? 2 : 6;
      const ImuCalibration cal = f.calibrationAt(p + g + 2, false);
      int row = 0;
      for (int j = seg.imu.begin; j < seg.imu.end; ++j) {
        const fitcore::ImuRow& ir = f.imu_rows_[static_cast<std::size_t>(j)];
        const int nb = ir.bias.count, b0 = 2 * K + ir.bias.first - seg.bias_first;
        for (int i = 0; i < 2 * K; ++i) mp[i] = p[i], mj[i] = J ? J[i] : nullptr, ms[i] = stride[i];
        for (int c = 0; c < nb; ++c)
          mp[2 * K + c] = p[b0 + c], mj[2 * K + c] = J ? J[b0 + c] : nullptr, ms[2 * K + c] = 3;
        for (int c = 0; c < trailing; ++c) {  // gravity, E_a, rotation, lever arm, offset, drift
          mp[2 * K + nb + c] = p[g + c];
          mj[2 * K + nb + c] = J ? J[g + c] : nullptr;
          ms[2 * K + nb + c] = stride[g + c];
        }
        const int c0 = 2 * K + nb + 2;
        const ImuCalibrationBlocks idx = f.calibration_fixed_
                                             ? ImuCalibrationBlocks{}
                                             : ImuCalibrationBlocks{c0, c0 + 1, c0 + 2, c0 + 3};
        const JacobianWriter w(mj.data(), ms.data(), row, tangent);
        const std::size_t jj = static_cast<std::size_t>(j);
        const double t = cal.time(imu.t[jj]);
        AccelKernel<K>::evaluate(kv.template basis<K>(seg.s, t, 2), imu.accel[jj], ir.bias, cal,
                                 f.gravity_, f.inv_accel_ * ir.accel_gate, mp.data(), r + row,
                                 J ? &w : nullptr, idx);
        if (J && wantsTime(w, idx)) {
          const Eigen::Vector3d rate =
              residualTimeRate<K>(kv, seg.s, t, 2, [&](const dq::CumulativeBasis<K>& b) {
                Eigen::Vector3d x;
                AccelKernel<K>::evaluate(b, imu.accel[jj], ir.bias, cal, f.gravity_,
                                         f.inv_accel_ * ir.accel_gate, mp.data(), x.data(),
                                         nullptr);
                return x;
              });
          writeTimeJacobians<3>(w, idx, cal, t, rate);
        }
        row += 3;
      }
      return true;
    }
  };

  /// Adds a segment block on blocks (wrapped in central differences for Differentiation::kNumeric).
  void addCost(std::unique_ptr<SegmentCost> cost, const std::vector<double*>& blocks) {
    ceres::CostFunction* c = cost.get();
    if (this->options_.differentiation != Differentiation::kAnalytic) {
      owned_wrappers_.push_back(std::make_unique<NumericDiffCost>(c));
      c = owned_wrappers_.back().get();
    }
    this->problem_->AddResidualBlock(c, nullptr, blocks);
    costs_.push_back(std::move(cost));
  }

  // ---------------------------------------------------------------- control points
  void bandBlocks(std::vector<double*>* out) override {
    for (int i = 0; i < this->n_; ++i) {
      out->push_back(rotBlock(i));
      out->push_back(posBlock(i));
    }
  }
  int bandBlocksPerControlPoint() const override { return 2; }
  double* rotBlock(int i) { return &rot_[4 * static_cast<std::size_t>(i)]; }
  double* posBlock(int i) { return &pos_[3 * static_cast<std::size_t>(i)]; }
  const double* rotBlock(int i) const { return &rot_[4 * static_cast<std::size_t>(i)]; }
  const double* posBlock(int i) const { return &pos_[3 * static_cast<std::size_t>(i)]; }
  void rotParams(int s, const double** out) const {
    for (int i = 0; i < K; ++i) out[i] = rotBlock(s + i);
  }
  void posParams(int s, const double** out) const {
    for (int i = 0; i < K; ++i) out[i] = posBlock(s + i);
  }

  std::vector<double> rot_, pos_;  // n x [x y z w], n x [x y z]
  Eigen::Matrix<double, K - 2, K> smooth_factor_;
  Eigen::Matrix<double, K, K> smooth_gram_;  // F^T F
  std::vector<dq::CumulativeBasis<K>> quad_bases_;
  std::vector<std::array<double, K>> quad_b2_;
  std::vector<double> quad_scales_;
  RightQuaternionManifold manifold_;
  std::vector<Range> pose_range_pool_;
  std::vector<std::unique_ptr<SegmentCost>> costs_;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned_wrappers_;
};

}  // namespace split

/// Runs the split fitter of order K (defined in fit_problem_k<K>.cpp).
template <int K>
FitResult fitSplit(FitSetup setup, const FitOptions& options) {
  return split::SplitFitter<K>(std::move(setup), options).run();
}

}  // namespace dqpose::fusion::detail
