// FitCore (fit_core.h): the Ceres problem (rows, parameter blocks, priors, the model's costs,
// the stacks) and the first round's outlier gates.
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "dq/spline/basis.h"
#include "fusion/fit/core/fit_core.h"
#include "fusion/fit/fit_internal.h"

namespace dqpose::fusion::detail::fitcore {
namespace {

template <int K>
void rowBasisOfOrder(const dq::KnotVector& kv, int segment, double t, int derivatives,
                     double* value, double* d1, double* d2) {
  const dq::CumulativeBasis<K> b = kv.template basis<K>(segment, t, derivatives);
  auto put = [](const std::array<double, K>& lambda, double* out) {
    if (out == nullptr) return;
    const std::array<double, K> w = dq::basisFromCumulative<K>(lambda);
    std::copy(w.begin(), w.end(), out);
  };
  put(b.value, value);
  put(b.d1, d1);
  put(b.d2, d2);
}

/// The basis weights B_i(t), B_i'(t), B_i''(t) of segment `segment` (order kv.order(); a null
/// output is not written): the rows' surrogate weights.
void rowBasis(const dq::KnotVector& kv, int segment, double t, int derivatives, double* value,
              double* d1, double* d2) {
  switch (kv.order()) {
    case 3:
      return rowBasisOfOrder<3>(kv, segment, t, derivatives, value, d1, d2);
    case 4:
      return rowBasisOfOrder<4>(kv, segment, t, derivatives, value, d1, d2);
    case 5:
      return rowBasisOfOrder<5>(kv, segment, t, derivatives, value, d1, d2);
    case 6:
      return rowBasisOfOrder<6>(kv, segment, t, derivatives, value, d1, d2);
    default:
      throw std::logic_error("spline order must be 3 .. 6");
  }
}

}  // namespace

void FitCore::addStacked(int segment, Group group, ceres::CostFunction* cost,
                         const std::vector<double*>& blocks, const StackedCost::Groups& rows) {
  const std::size_t key = static_cast<std::size_t>(segment) * kNumGroups + group;
  if (key >= stacks_.size()) stacks_.resize(key + 1);
  if (!stacks_[key]) stacks_[key] = std::make_unique<StackedCost>(&cv_group_);
  stacks_[key]->add(cost, blocks, rows);
}

void FitCore::buildProblem() {
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.disable_all_safety_checks = true;
  problem_ = std::make_unique<ceres::Problem>(po);
  const dq::KnotVector& kv = setup_.knots;
  initControlPoints(q0_, p0_);

  std::size_t total_poses = 0;
  for (const PreparedStream& st : setup_.streams) total_poses += st.t.size();
  pose_rows_.reserve(total_poses);
  const std::size_t k_order = static_cast<std::size_t>(order());
  pose_basis_.resize(k_order * total_poses);
  for (std::size_t k = 0; k < setup_.streams.size(); ++k) {
    const PreparedStream& st = setup_.streams[k];
    for (std::size_t j = 0; j < st.t.size(); ++j) {
      PoseRow row;
      row.stream = static_cast<int>(k);
      row.index = static_cast<int>(j);
      row.t = st.t[j];
      row.segment = kv.segment(st.t[j]);
      row.has_pos = !st.rotation_only;
      rowBasis(kv, row.segment, st.t[j], 0, &pose_basis_[k_order * pose_rows_.size()], nullptr,
               nullptr);
      pose_rows_.push_back(row);
    }
  }

  if (setup_.imu) {
    const PreparedImu& imu = *setup_.imu;
    for (int k = 0; k < bias_knots_.count(); ++k) {
      problem_->AddParameterBlock(&bg_[3 * k], 3);
      problem_->AddParameterBlock(&ba_[3 * k], 3);
      if (!options_.estimate_biases) {
        problem_->SetParameterBlockConstant(&bg_[3 * k]);
        problem_->SetParameterBlockConstant(&ba_[3 * k]);
      }
    }
    problem_->AddParameterBlock(grav_, 2);
    if (!options_.estimate_gravity) problem_->SetParameterBlockConstant(grav_);
    problem_->AddParameterBlock(eg_, 9);
    problem_->AddParameterBlock(ea_, 9);
    if (options_.estimate_intrinsics) {
      intrinsic_priors_.push_back(std::make_unique<IntrinsicPriorCost>(options_.intrinsics_prior));
      problem_->AddResidualBlock(intrinsic_priors_.back().get(), nullptr, eg_);
      intrinsic_priors_.push_back(std::make_unique<IntrinsicPriorCost>(options_.intrinsics_prior));
      problem_->AddResidualBlock(intrinsic_priors_.back().get(), nullptr, ea_);
    } else {
      problem_->SetParameterBlockConstant(eg_);
      problem_->SetParameterBlockConstant(ea_);
    }
    // The calibration blocks (imu_calibration.h): constant unless estimated.
    const std::pair<double*, std::pair<int, bool>> cal[] = {
        {cal_rot_, {3, options_.estimate_extrinsic_rotation}},
        {cal_lever_, {3, options_.estimate_lever_arm}},
        {cal_offset_, {1, options_.estimate_time_offset}},
        {cal_drift_, {1, options_.estimate_time_drift}}};
    for (const auto& [block, spec] : cal) {
      problem_->AddParameterBlock(block, spec.first);
      if (!spec.second) problem_->SetParameterBlockConstant(block);
    }
    fixed_calibration_ = calibration();
    calibration_fixed_ = !options_.estimate_extrinsic_rotation && !options_.estimate_lever_arm &&
                         !options_.estimate_time_offset && !options_.estimate_time_drift;
    imu_rows_.reserve(imu.t.size());
    imu_b1_.resize(k_order * imu.t.size());
    imu_b2_.resize(k_order * imu.t.size());
    for (std::size_t j = 0; j < imu.t.size(); ++j) {
      ImuRow row;
      row.segment = kv.segment(imu.t[j]);
      rowBasis(kv, row.segment, imu.t[j], 2, nullptr, &imu_b1_[k_order * j], &imu_b2_[k_order * j]);
      row.bias = bias_knots_.weights(imu.t[j]);
      imu_rows_.push_back(row);
    }
    if (options_.estimate_biases) {
      for (int k = 0; k + 1 < bias_knots_.count(); ++k) {
        walk_costs_.push_back(std::make_unique<BiasWalkCost>(&inv_walk_gyro_));
        problem_->AddResidualBlock(walk_costs_.back().get(), nullptr, &bg_[3 * k],
                                   &bg_[3 * (k + 1)]);
        walk_costs_.push_back(std::make_unique<BiasWalkCost>(&inv_walk_accel_));
        problem_->AddResidualBlock(walk_costs_.back().get(), nullptr, &ba_[3 * k],
                                   &ba_[3 * (k + 1)]);
      }
    }
  }

  has_smoothness_ = lambda_p_ > 0.0 || lambda_r_ > 0.0 || !lambda_given_;
  addCosts();
  for (const auto& st : stacks_)
    if (st) problem_->AddResidualBlock(st.get(), nullptr, st->parameterBlocks());
  if (options_.robust != RobustLoss::kNone) {
    setFirstRoundGates();
    if (setup_.imu) setFirstRoundImuGates();
  }
}

void FitCore::setFirstRoundImuGates() {
  applyImuGates("first round", firstRoundImuGates(setup_.imu->gyro, sigma_gyro_),
                firstRoundImuGates(setup_.imu->accel, sigma_accel_));
}

double FitCore::applyImuGates(const char* when, const SensorGates& g, const SensorGates& a) {
  double change = 0.0;
  for (std::size_t j = 0; j < imu_rows_.size(); ++j) {
    ImuRow& it = imu_rows_[j];
    if (g.gate[j] != it.gyro_gate || a.gate[j] != it.accel_gate) change = 1.0;
    it.gyro_gate = g.gate[j];
    it.accel_gate = a.gate[j];
    setImuGates(j, it.gyro_gate, it.accel_gate);
  }
  if (options_.progress || std::getenv("DQPOSE_FIT_DEBUG") != nullptr) {
    char buf[256];
    std::snprintf(
        buf, sizeof buf,
        "imu gates (%s): gyro %zu, accel %zu of %zu out (largest / limit %.3g / %.3g, %.3g / %.3g)",
        when, g.out, a.out, imu_rows_.size(), g.largest, g.limit, a.largest, a.limit);
    report(buf);
  }
  return change;
}

void FitCore::setFirstRoundGates() {
  for (std::size_t k = 0; k < setup_.streams.size(); ++k) {
    const PreparedStream& st = setup_.streams[k];
    const std::vector<double> gr = firstRoundGates(st, true, noise_[k].sigma_rot, kGateNorm);
    const std::vector<double> gp =
        st.rotation_only ? std::vector<double>(st.t.size(), 1.0)
                         : firstRoundGates(st, false, noise_[k].sigma_trans, kGateNorm);
    std::size_t j0 = 0;
    while (pose_rows_[j0].stream != static_cast<int>(k)) ++j0;
    for (std::size_t i = 0; i < st.t.size(); ++i) {
      PoseRow& row = pose_rows_[j0 + i];
      row.rot_gate = gr[i];
      if (row.has_pos) row.pos_gate = gp[i];
      setPoseGates(j0 + i, row.rot_gate, row.pos_gate);
    }
  }
}

}  // namespace dqpose::fusion::detail::fitcore
