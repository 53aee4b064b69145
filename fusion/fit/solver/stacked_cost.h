// One Ceres residual block made of several member cost functions (e.g. all IMU samples of one
// spline segment).
//
// Why: the fitter has ~10^5 small measurements that each touch the K control points of one
// segment. As separate residual blocks, Ceres pays per block (evaluation bookkeeping, one
// manifold product per rotation block, and one small dense product per pair of Jacobian cells
// when it forms J^T J), which dominated the solve. Stacking the members of one segment gives
// ~10^4 taller blocks with the same parameters: the same cost function, the same Jacobian rows,
// far fewer and larger cells.
//
// Layout: the stacked parameter blocks are the union of the members' blocks in first-seen
// order; member m's residuals are rows [row_m, row_m + n_m) of the stack. Ceres' Jacobians are
// row-major (rows x block size), so member m writes its rows of union block u directly at
// jacobians[u] + row_m * size_u; rows of blocks that a member does not touch are zeroed.
//
// No robust loss here: the fitters carry it as IRLS weights on the members' own scale (FitCore's
// pose gates, fusion/fit/core/fit_rows.h), so a stack is plain least squares.
#pragma once

#include <ceres/cost_function.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fusion/fit/solver/banded_solver.h"

namespace dqpose::fusion {

/// The row groups of a StackedCost member (RowGroupedCost): every row the group of pose row
/// pose_row in the owner's table (StackedCost's pose_groups) when pose_row >= 0; else rows
/// [0, split) group first, the rest group second.
struct StackedRowGroups {
  int pose_row = -1;
  int split = 0;
  int first = 0, second = 0;
};

class StackedCost final : public ceres::CostFunction, public RowGroupedCost {
 public:
  static constexpr int kMaxMemberBlocks = 32;
  static constexpr int kMaxMemberResiduals = 64;
  using Groups = StackedRowGroups;

  /// pose_groups: the owner's group per pose row (may be empty or shorter: group 0); may be null.
  explicit StackedCost(const std::vector<int>* pose_groups = nullptr) : pose_groups_(pose_groups) {}

  /// Adds a member (cost not owned, may be shared) on the given parameter blocks (in the
  /// member's order, sizes as in its parameter_block_sizes()).
  void add(ceres::CostFunction* cost, const std::vector<double*>& blocks,
           const Groups& groups = {}) {
    const std::vector<int>& sizes = cost->parameter_block_sizes();
    if (sizes.size() != blocks.size() ||
        blocks.size() > static_cast<std::size_t>(kMaxMemberBlocks) ||
        cost->num_residuals() > kMaxMemberResiduals)
      throw std::logic_error("StackedCost::add: bad member");
    Member m;
    m.cost = cost;
    m.row = num_residuals();
    m.groups = groups;
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      int u = 0;
      while (u < static_cast<int>(blocks_.size()) && blocks_[u] != blocks[k]) ++u;
      if (u == static_cast<int>(blocks_.size())) {
        blocks_.push_back(blocks[k]);
        mutable_parameter_block_sizes()->push_back(sizes[k]);
        for (Member& old : members_) old.unused.push_back(u);
      }
      m.map.push_back(u);
    }
    for (int u = 0; u < static_cast<int>(blocks_.size()); ++u)
      if (std::find(m.map.begin(), m.map.end(), u) == m.map.end()) m.unused.push_back(u);
    members_.push_back(std::move(m));
    set_num_residuals(num_residuals() + cost->num_residuals());
  }

  void rowGroups(int* group) const override {
    for (const Member& m : members_) {
      const int n = m.cost->num_residuals();
      for (int r = 0; r < n; ++r) {
        int g = r < m.groups.split ? m.groups.first : m.groups.second;
        if (m.groups.pose_row >= 0)
          g = pose_groups_ && static_cast<std::size_t>(m.groups.pose_row) < pose_groups_->size()
                  ? (*pose_groups_)[static_cast<std::size_t>(m.groups.pose_row)]
                  : 0;
        group[m.row + r] = g;
      }
    }
  }

  /// The stacked parameter blocks (pass to Problem::AddResidualBlock).
  const std::vector<double*>& parameterBlocks() const { return blocks_; }
  std::size_t numMembers() const { return members_.size(); }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const std::vector<int>& usizes = parameter_block_sizes();
    std::array<const double*, kMaxMemberBlocks> mp{};
    std::array<double*, kMaxMemberBlocks> mj{};
    for (const Member& m : members_) {
      const int nb = static_cast<int>(m.map.size());
      const int nr = m.cost->num_residuals();
      for (int k = 0; k < nb; ++k) {
        mp[k] = params[m.map[k]];
        if (jacobians)
          mj[k] = jacobians[m.map[k]] ? jacobians[m.map[k]] + m.row * usizes[m.map[k]] : nullptr;
      }
      double* r = residuals + m.row;
      if (!m.cost->Evaluate(mp.data(), r, jacobians ? mj.data() : nullptr)) return false;
      if (jacobians) {  // zero this member's rows of the blocks it does not touch
        for (int u : m.unused)
          if (jacobians[u] != nullptr)
            std::memset(jacobians[u] + m.row * usizes[u], 0, sizeof(double) * nr * usizes[u]);
      }
    }
    return true;
  }

 private:
  struct Member {
    ceres::CostFunction* cost = nullptr;
    int row = 0;
    std::vector<int> map;     // member block k -> union block
    std::vector<int> unused;  // union blocks this member does not touch (its rows are zero there)
    Groups groups;
  };

  const std::vector<int>* pose_groups_;
  std::vector<Member> members_;
  std::vector<double*> blocks_;
};

}  // namespace dqpose::fusion
