// Envelope Levenberg-Marquardt (see banded_solver.h).
#include "fusion/fit/solver/banded_solver.h"

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>

#include "dq/linalg/band_profile.h"
#include "dq/linalg/banded_cholesky.h"

namespace dqpose::fusion {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

enum class Role { kBand, kInterleaved, kBorder };

struct Block {
  double* values = nullptr;
  int ambient = 0, tangent = 0;
  const ceres::Manifold* manifold = nullptr;
  bool constant = false;
  Role role = Role::kInterleaved;
  bool used = false;     // some residual touches it
  int column = -1;       // first tangent column (varying blocks)
  int first_column = 0;  // the profile of its rows: the first column any residual touching it has
  int shared = -1;       // index into Impl::shared_blocks when accumulated per thread
  std::uint64_t chunks = 0;  // the chunks (of the current thread plan) whose residuals touch it
};

struct Residual {
  const ceres::CostFunction* cost = nullptr;
  const TangentJacobianCost* tangent_cost = nullptr;  // cost as TangentJacobianCost, if it is one
  const ceres::LossFunction* loss = nullptr;
  std::size_t first = 0;  // into Impl::residual_blocks
  int num_blocks = 0;
  int num_residuals = 0;
  int num_columns = 0;  // tangent columns of its varying blocks
};

/// One thread's scratch and the per-thread rows of the shared blocks.
struct Accumulator {
  double cost = 0.0;
  bool ok = true;
  std::vector<double> shared_rows, shared_gradient;
  // scratch
  std::vector<double> r, ja, j, g;
  Eigen::MatrixXd h;
  std::vector<const double*> params;
  std::vector<double*> jac_ptrs;
};

}  // namespace

struct BandedSolver::Impl {
  std::vector<Block> blocks;
  std::vector<int> band;  // the band blocks in the given order
  std::vector<Residual> residuals;
  std::vector<int> residual_blocks;  // block indices of every residual, flat
  std::vector<int> varying;          // non-constant used blocks, in column order
  int n = 0, nb = 0, ni = 0, nd = 0, w = 0;
  std::vector<double> plus_jacobians;  // per varying block with a manifold: ambient x tangent
  std::vector<int> plus_offset;        // per block, -1: identity

  std::vector<int> profile;  // first stored column of each row
  std::size_t entries = 0;   // of one envelope
  dq::SymmetricBandMatrix<double>
      H;  // the normal matrix (accumulated; allocated by the first solve)
  dq::BandedCholesky<double> F{dq::BandProfile()};  // its damped copy, factored in place
  std::vector<double> gradient, delta, x_saved, damping;

  // Thread plan (set by the first solve with a given thread count).
  int threads = 0;
  std::vector<std::size_t> chunk_begin;  // 2 * threads + 1 residual indices
  std::vector<int> shared_blocks;        // blocks accumulated per thread
  std::vector<std::size_t> shared_row_offset, shared_gradient_offset;  // per shared block
  std::vector<Accumulator> acc;

  void computePlusJacobians() {
    for (int b : varying) {
      const Block& bl = blocks[static_cast<std::size_t>(b)];
      if (plus_offset[static_cast<std::size_t>(b)] >= 0)
        bl.manifold->PlusJacobian(
            bl.values,
            &plus_jacobians[static_cast<std::size_t>(plus_offset[static_cast<std::size_t>(b)])]);
    }
  }

  /// Row i (0 .. tangent-1) of block b as seen by accumulator a: entry (column + i, c) is at
  /// the returned pointer [c]. Shared blocks go to a's own copy of their rows.
  double* rowBase(const Block& bl, int i, Accumulator& a) {
    const int r = bl.column + i;
    const dq::BandProfile& p = H.profile();
    const std::size_t off = p.rowStart(r);
    double* base = bl.shared < 0 ? H.values().data() + off
                                 : a.shared_rows.data() +
                                       shared_row_offset[static_cast<std::size_t>(bl.shared)] +
                                       (off - p.rowStart(bl.column));
    return base - p.first(r);
  }
  double* gradientBase(const Block& bl, Accumulator& a) {
    return bl.shared < 0 ? gradient.data() + bl.column
                         : a.shared_gradient.data() +
                               shared_gradient_offset[static_cast<std::size_t>(bl.shared)];
  }

  /// Cost (and with jacobians, J^T J and J^T r) of one residual block into a.
  bool evaluateBlock(const Residual& res, Accumulator& a, bool jacobians) {
    if (!linearize(res, a, jacobians)) return false;
    if (!jacobians) return true;
    const int nc = res.num_columns, m = res.num_residuals;
    Eigen::Map<RowMatrix> J(a.j.data(), m, nc);
    a.h.setZero(nc, nc);
    a.h.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
    a.g.resize(static_cast<std::size_t>(nc));
    Eigen::Map<Eigen::VectorXd> g(a.g.data(), nc);
    g.noalias() = J.transpose() * Eigen::Map<const Eigen::VectorXd>(a.r.data(), m);
    scatter(res, a);
    return true;
  }

  /// The residuals (a.r) and, with jacobians, the tangent Jacobian of the varying blocks (a.j,
  /// m x num_columns, row-major), both with the loss's corrector applied; adds the cost to a.
  bool linearize(const Residual& res, Accumulator& a, bool jacobians) {
    const int m = res.num_residuals;
    const int nblk = res.num_blocks;
    const int* ids = &residual_blocks[res.first];
    a.r.resize(static_cast<std::size_t>(m));
    a.params.resize(static_cast<std::size_t>(nblk));
    a.jac_ptrs.assign(static_cast<std::size_t>(nblk), nullptr);
    const bool tangent = res.tangent_cost != nullptr;
    std::size_t ja_size = 0;
    for (int k = 0; k < nblk; ++k) {
      const Block& bl = blocks[static_cast<std::size_t>(ids[k])];
      a.params[static_cast<std::size_t>(k)] = bl.values;
      if (jacobians && !bl.constant)
        ja_size += static_cast<std::size_t>(m * (tangent ? bl.tangent : bl.ambient));
    }
    if (jacobians) {
      a.ja.resize(ja_size);
      std::size_t off = 0;
      for (int k = 0; k < nblk; ++k) {
        const Block& bl = blocks[static_cast<std::size_t>(ids[k])];
        if (bl.constant) continue;
        a.jac_ptrs[static_cast<std::size_t>(k)] = a.ja.data() + off;
        off += static_cast<std::size_t>(m * (tangent ? bl.tangent : bl.ambient));
      }
    }
    double** jp = jacobians ? a.jac_ptrs.data() : nullptr;
    const bool ok = tangent ? res.tangent_cost->EvaluateTangent(a.params.data(), a.r.data(), jp)
                            : res.cost->Evaluate(a.params.data(), a.r.data(), jp);
    if (!ok) return false;
    Eigen::Map<Eigen::VectorXd> r(a.r.data(), m);
    const double s = r.squaredNorm();
    double rho[3] = {s, 1.0, 0.0};
    if (res.loss) res.loss->Evaluate(s, rho);
    if (!std::isfinite(rho[0])) return false;
    a.cost += 0.5 * rho[0];
    if (!jacobians) return true;

    const int nc = res.num_columns;
    a.j.resize(static_cast<std::size_t>(m * nc));
    Eigen::Map<RowMatrix> J(a.j.data(), m, nc);
    int col = 0;
    for (int k = 0; k < nblk; ++k) {
      const int b = ids[k];
      const Block& bl = blocks[static_cast<std::size_t>(b)];
      if (bl.constant) continue;
      if (tangent) {
        J.middleCols(col, bl.tangent) =
            Eigen::Map<const RowMatrix>(a.jac_ptrs[static_cast<std::size_t>(k)], m, bl.tangent);
      } else {
        Eigen::Map<const RowMatrix> Ja(a.jac_ptrs[static_cast<std::size_t>(k)], m, bl.ambient);
        if (plus_offset[static_cast<std::size_t>(b)] < 0) {
          J.middleCols(col, bl.tangent) = Ja;
        } else {
          Eigen::Map<const RowMatrix> P(
              &plus_jacobians[static_cast<std::size_t>(plus_offset[static_cast<std::size_t>(b)])],
              bl.ambient, bl.tangent);
          J.middleCols(col, bl.tangent).noalias() = Ja * P;
        }
      }
      col += bl.tangent;
    }
    if (res.loss) {  // Ceres' Corrector (Triggs et al.)
      const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
      double residual_scaling = sqrt_rho1, alpha_sq_norm = 0.0;
      if (s > 0.0 && rho[2] > 0.0) {
        const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
        residual_scaling = sqrt_rho1 / (1.0 - alpha);
        alpha_sq_norm = alpha / s;
      }
      if (alpha_sq_norm == 0.0) {
        J *= sqrt_rho1;
      } else {
        const Eigen::RowVectorXd rtj = r.transpose() * J;
        J = sqrt_rho1 * (J - alpha_sq_norm * r * rtj);
      }
      r *= residual_scaling;
    }
    return true;
  }

  /// Adds a.h (lower triangle of J^T J) and a.g (J^T r) of residual res into H and gradient
  /// (shared blocks: a's own rows).
  void scatter(const Residual& res, Accumulator& a) {
    const int nblk = res.num_blocks;
    const int* ids = &residual_blocks[res.first];
    // Block pairs: local columns [la, la + ta) of block A and [lb, lb + tb) of B <= A.
    int la = 0;
    for (int ka = 0; ka < nblk; ++ka) {
      const Block& A = blocks[static_cast<std::size_t>(ids[ka])];
      if (A.constant) continue;
      double* ga = gradientBase(A, a);
      for (int i = 0; i < A.tangent; ++i) ga[i] += a.g[static_cast<std::size_t>(la + i)];
      int lb = 0;
      for (int kb = 0; kb <= ka; ++kb) {
        const Block& B = blocks[static_cast<std::size_t>(ids[kb])];
        if (B.constant) continue;
        if (kb == ka) {
          for (int i = 0; i < A.tangent; ++i) {
            double* row = rowBase(A, i, a) + A.column;
            for (int j = 0; j <= i; ++j) row[j] += a.h(la + i, la + j);
          }
        } else if (A.column > B.column) {  // rows of A, columns of B
          for (int i = 0; i < A.tangent; ++i) {
            double* row = rowBase(A, i, a) + B.column;
            for (int j = 0; j < B.tangent; ++j) row[j] += a.h(la + i, lb + j);
          }
        } else {  // rows of B, columns of A
          for (int j = 0; j < B.tangent; ++j) {
            double* row = rowBase(B, j, a) + A.column;
            for (int i = 0; i < A.tangent; ++i) row[i] += a.h(la + i, lb + j);
          }
        }
        lb += B.tangent;
      }
      la += A.tangent;
    }
  }

  /// The thread plan for t threads: 2t chunks of about equal work, and the blocks that two
  /// chunks of one colour (parity) touch, which each thread accumulates into its own rows.
  void planThreads(int t) {
    threads = t;
    const int chunks = t == 1 ? 1 : 2 * t;
    std::size_t total = 0;
    for (const Residual& res : residuals)
      total += static_cast<std::size_t>(res.num_residuals) * (res.num_columns + 1);
    chunk_begin.assign(1, 0);
    std::size_t k = 0, done = 0;
    for (int c = 0; c < chunks; ++c) {
      const std::size_t target =
          total * static_cast<std::size_t>(c + 1) / static_cast<std::size_t>(chunks);
      while (k < residuals.size() && (done < target || c == chunks - 1)) {
        done +=
            static_cast<std::size_t>(residuals[k].num_residuals) * (residuals[k].num_columns + 1);
        ++k;
      }
      chunk_begin.push_back(k);
    }
    for (Block& bl : blocks) {
      bl.chunks = 0;
      bl.shared = -1;
    }
    for (int c = 0; c < chunks; ++c)
      for (std::size_t i = chunk_begin[static_cast<std::size_t>(c)];
           i < chunk_begin[static_cast<std::size_t>(c) + 1]; ++i) {
        const Residual& res = residuals[i];
        for (int q = 0; q < res.num_blocks; ++q)
          blocks[static_cast<std::size_t>(residual_blocks[res.first + static_cast<std::size_t>(q)])]
              .chunks |= std::uint64_t{1} << c;
      }
    std::uint64_t even = 0;
    for (int c = 0; c < chunks; c += 2) even |= std::uint64_t{1} << c;
    shared_blocks.clear();
    shared_row_offset.clear();
    shared_gradient_offset.clear();
    std::size_t rows = 0, grads = 0;
    for (int b : varying) {
      Block& bl = blocks[static_cast<std::size_t>(b)];
      const auto count = [](std::uint64_t x) { return __builtin_popcountll(x); };
      if (count(bl.chunks & even) < 2 && count(bl.chunks & ~even) < 2) continue;
      bl.shared = static_cast<int>(shared_blocks.size());
      shared_blocks.push_back(b);
      shared_row_offset.push_back(rows);
      shared_gradient_offset.push_back(grads);
      for (int c = bl.column; c < bl.column + bl.tangent; ++c)
        rows += static_cast<std::size_t>(c - profile[static_cast<std::size_t>(c)] + 1);
      grads += static_cast<std::size_t>(bl.tangent);
    }
    acc.assign(static_cast<std::size_t>(t), Accumulator{});
    for (Accumulator& a : acc) {
      a.shared_rows.assign(rows, 0.0);
      a.shared_gradient.assign(grads, 0.0);
    }
  }

  /// Evaluates every residual block; with jacobians the normal equations end up in H and
  /// gradient. Returns the cost, or NaN when an evaluation failed.
  double evaluate(bool jacobians) {
    if (jacobians) {
      computePlusJacobians();
      H.setZero();
      std::fill(gradient.begin(), gradient.end(), 0.0);
    }
    for (Accumulator& a : acc) {
      a.cost = 0.0;
      a.ok = true;
      if (jacobians) {
        std::fill(a.shared_rows.begin(), a.shared_rows.end(), 0.0);
        std::fill(a.shared_gradient.begin(), a.shared_gradient.end(), 0.0);
      }
    }
    auto run = [this, jacobians](Accumulator& a, std::size_t first, std::size_t last) {
      for (std::size_t k = first; k < last && a.ok; ++k)
        a.ok = evaluateBlock(residuals[k], a, jacobians);
    };
    const int chunks = static_cast<int>(chunk_begin.size()) - 1;
    if (threads == 1) {
      run(acc[0], 0, residuals.size());
    } else if (!jacobians) {  // cost only: no shared writes, any split
      std::vector<std::thread> pool;
      for (int t = 1; t < threads; ++t)
        pool.emplace_back(run, std::ref(acc[static_cast<std::size_t>(t)]),
                          chunk_begin[static_cast<std::size_t>(2 * t)],
                          chunk_begin[static_cast<std::size_t>(2 * t + 2)]);
      run(acc[0], chunk_begin[0], chunk_begin[2]);
      for (std::thread& th : pool) th.join();
    } else {
      for (int phase = 0; phase < 2; ++phase) {
        std::vector<std::thread> pool;
        for (int t = 1; t < threads; ++t) {
          const int c = 2 * t + phase;
          if (c < chunks)
            pool.emplace_back(run, std::ref(acc[static_cast<std::size_t>(t)]),
                              chunk_begin[static_cast<std::size_t>(c)],
                              chunk_begin[static_cast<std::size_t>(c) + 1]);
        }
        run(acc[0], chunk_begin[static_cast<std::size_t>(phase)],
            chunk_begin[static_cast<std::size_t>(phase) + 1]);
        for (std::thread& th : pool) th.join();
      }
    }
    double cost = 0.0;
    for (const Accumulator& a : acc) {
      if (!a.ok) return std::numeric_limits<double>::quiet_NaN();
      cost += a.cost;
    }
    if (jacobians) {
      for (std::size_t s = 0; s < shared_blocks.size(); ++s) {
        const Block& bl = blocks[static_cast<std::size_t>(shared_blocks[s])];
        const dq::BandProfile& p = H.profile();
        const int last = bl.column + bl.tangent - 1;
        double* dst = H.values().data() + p.rowStart(bl.column);
        const std::size_t len =
            p.index(last, last) + 1 - p.rowStart(bl.column);  // the rows are contiguous
        for (const Accumulator& a : acc) {
          const double* src = a.shared_rows.data() + shared_row_offset[s];
          for (std::size_t i = 0; i < len; ++i) dst[i] += src[i];
          const double* gs = a.shared_gradient.data() + shared_gradient_offset[s];
          for (int i = 0; i < bl.tangent; ++i)
            gradient[static_cast<std::size_t>(bl.column + i)] += gs[i];
        }
      }
    }
    return std::isfinite(cost) ? cost : std::numeric_limits<double>::quiet_NaN();
  }

  /// Solves (H + mu diag) delta = -g; false if the damped matrix is not positive definite.
  bool solveStep(double mu) {
    std::copy(H.values().begin(), H.values().end(), F.matrix().values().begin());
    damping.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      double& d = F.matrix()(i, i);
      damping[static_cast<std::size_t>(i)] = mu * std::clamp(d, 1e-6, 1e32);
      d += damping[static_cast<std::size_t>(i)];
    }
    if (!F.factor()) return false;
    delta.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
      delta[static_cast<std::size_t>(i)] = -gradient[static_cast<std::size_t>(i)];
    F.solve(delta.data());
    for (double v : delta)
      if (!std::isfinite(v)) return false;
    return true;
  }

  void saveState() {
    std::size_t off = 0;
    for (int b : varying) {
      const Block& bl = blocks[static_cast<std::size_t>(b)];
      std::copy(bl.values, bl.values + bl.ambient,
                x_saved.begin() + static_cast<std::ptrdiff_t>(off));
      off += static_cast<std::size_t>(bl.ambient);
    }
  }
  void restoreState() {
    std::size_t off = 0;
    for (int b : varying) {
      const Block& bl = blocks[static_cast<std::size_t>(b)];
      std::copy(
          x_saved.begin() + static_cast<std::ptrdiff_t>(off),
          x_saved.begin() + static_cast<std::ptrdiff_t>(off + static_cast<std::size_t>(bl.ambient)),
          bl.values);
      off += static_cast<std::size_t>(bl.ambient);
    }
  }
  /// x <- x (+) delta (from the saved state); false if a manifold's Plus failed.
  bool applyStep() {
    std::size_t off = 0;
    for (int b : varying) {
      const Block& bl = blocks[static_cast<std::size_t>(b)];
      const double* x0 = &x_saved[off];
      const double* d = &delta[static_cast<std::size_t>(bl.column)];
      if (bl.manifold) {
        if (!bl.manifold->Plus(x0, d, bl.values)) return false;
      } else {
        for (int i = 0; i < bl.ambient; ++i) bl.values[i] = x0[i] + d[i];
      }
      off += static_cast<std::size_t>(bl.ambient);
    }
    return true;
  }
  double stateNorm() const {
    double s = 0.0;
    for (double v : x_saved) s += v * v;
    return std::sqrt(s);
  }
};

BandedSolver::BandedSolver(const ceres::Problem& problem, const std::vector<double*>& band_blocks,
                           const std::vector<double*>& border_blocks)
    : impl_(new Impl) {
  try {
    Impl& m = *impl_;
    std::unordered_map<const double*, int> index;
    auto blockOf = [&](double* values) {
      auto it = index.find(values);
      if (it != index.end()) return it->second;
      Block bl;
      bl.values = values;
      bl.ambient = problem.ParameterBlockSize(values);
      bl.tangent = problem.ParameterBlockTangentSize(values);
      bl.manifold = problem.GetManifold(values);
      bl.constant = problem.IsParameterBlockConstant(values);
      m.blocks.push_back(bl);
      return index[values] = static_cast<int>(m.blocks.size()) - 1;
    };
    std::vector<int> band, border;
    for (const auto& [list, role] :
         {std::pair<const std::vector<double*>&, Role>{band_blocks, Role::kBand},
          std::pair<const std::vector<double*>&, Role>{border_blocks, Role::kBorder}}) {
      for (double* v : list) {
        if (!problem.HasParameterBlock(v))
          throw std::invalid_argument("BandedSolver: a listed block is not in the problem");
        if (index.count(v)) throw std::invalid_argument("BandedSolver: a block is listed twice");
        const int b = blockOf(v);
        m.blocks[static_cast<std::size_t>(b)].role = role;
        (role == Role::kBand ? band : border).push_back(b);
      }
    }
    std::vector<int> band_position(m.blocks.size(), -1);
    for (std::size_t i = 0; i < band.size(); ++i)
      band_position[static_cast<std::size_t>(band[i])] = static_cast<int>(i);
    m.band = band;

    std::vector<ceres::ResidualBlockId> ids;
    problem.GetResidualBlocks(&ids);
    m.residuals.reserve(ids.size());
    std::vector<double*> pb;
    for (ceres::ResidualBlockId id : ids) {
      Residual res;
      res.cost = problem.GetCostFunctionForResidualBlock(id);
      res.tangent_cost = dynamic_cast<const TangentJacobianCost*>(res.cost);
      res.loss = problem.GetLossFunctionForResidualBlock(id);
      res.num_residuals = res.cost->num_residuals();
      problem.GetParameterBlocksForResidualBlock(id, &pb);
      res.first = m.residual_blocks.size();
      res.num_blocks = static_cast<int>(pb.size());
      for (double* v : pb) m.residual_blocks.push_back(blockOf(v));
      m.residuals.push_back(res);
    }
    band_position.resize(m.blocks.size(), -1);

    // Interleaved blocks: after the last band block they share a residual with.
    std::vector<int> last_band(m.blocks.size(), -1), first_use(m.blocks.size(), -1);
    int use = 0;
    for (Residual& res : m.residuals) {
      int hi = -1;
      for (int q = 0; q < res.num_blocks; ++q) {
        const int b = m.residual_blocks[res.first + static_cast<std::size_t>(q)];
        Block& bl = m.blocks[static_cast<std::size_t>(b)];
        if (bl.constant) continue;
        bl.used = true;
        res.num_columns += bl.tangent;
        hi = std::max(hi, band_position[static_cast<std::size_t>(b)]);
        if (first_use[static_cast<std::size_t>(b)] < 0)
          first_use[static_cast<std::size_t>(b)] = use++;
      }
      for (int q = 0; q < res.num_blocks; ++q) {
        const int b = m.residual_blocks[res.first + static_cast<std::size_t>(q)];
        if (m.blocks[static_cast<std::size_t>(b)].role == Role::kInterleaved)
          last_band[static_cast<std::size_t>(b)] =
              std::max(last_band[static_cast<std::size_t>(b)], hi);
      }
    }
    std::vector<int> interleaved;
    for (std::size_t b = 0; b < m.blocks.size(); ++b)
      if (m.blocks[b].role == Role::kInterleaved && m.blocks[b].used)
        interleaved.push_back(static_cast<int>(b));
    auto after = [&](int b) {
      const int lb = last_band[static_cast<std::size_t>(b)];
      return lb < 0 ? static_cast<int>(band.size()) : lb;  // no band block: after the band
    };
    std::stable_sort(interleaved.begin(), interleaved.end(), [&](int a, int b) {
      if (after(a) != after(b)) return after(a) < after(b);
      return first_use[static_cast<std::size_t>(a)] < first_use[static_cast<std::size_t>(b)];
    });
    // Columns.
    auto place = [&](int b) {
      Block& bl = m.blocks[static_cast<std::size_t>(b)];
      if (bl.constant || !bl.used) return;
      bl.column = m.n;
      m.n += bl.tangent;
      m.varying.push_back(b);
    };
    std::size_t next = 0;
    for (std::size_t i = 0; i <= band.size(); ++i) {
      if (i < band.size()) {
        place(band[i]);
        if (!m.blocks[static_cast<std::size_t>(band[i])].constant &&
            m.blocks[static_cast<std::size_t>(band[i])].used)
          m.nb += m.blocks[static_cast<std::size_t>(band[i])].tangent;
      }
      while (next < interleaved.size() && after(interleaved[next]) <= static_cast<int>(i)) {
        place(interleaved[next]);
        m.ni += m.blocks[static_cast<std::size_t>(interleaved[next])].tangent;
        ++next;
      }
    }
    for (int b : border) {
      place(b);
      if (!m.blocks[static_cast<std::size_t>(b)].constant &&
          m.blocks[static_cast<std::size_t>(b)].used)
        m.nd += m.blocks[static_cast<std::size_t>(b)].tangent;
    }
    // Profiles: a block's rows start at the first column of any residual touching it.
    for (int b : m.varying)
      m.blocks[static_cast<std::size_t>(b)].first_column =
          m.blocks[static_cast<std::size_t>(b)].column;
    for (const Residual& res : m.residuals) {
      int lo = std::numeric_limits<int>::max();
      for (int q = 0; q < res.num_blocks; ++q) {
        const Block& bl = m.blocks[static_cast<std::size_t>(
            m.residual_blocks[res.first + static_cast<std::size_t>(q)])];
        if (!bl.constant) lo = std::min(lo, bl.column);
      }
      for (int q = 0; q < res.num_blocks; ++q) {
        Block& bl = m.blocks[static_cast<std::size_t>(
            m.residual_blocks[res.first + static_cast<std::size_t>(q)])];
        if (!bl.constant) bl.first_column = std::min(bl.first_column, lo);
      }
    }
    std::vector<int> first(static_cast<std::size_t>(m.n));
    for (int b : m.varying) {
      const Block& bl = m.blocks[static_cast<std::size_t>(b)];
      for (int c = 0; c < bl.tangent; ++c)
        first[static_cast<std::size_t>(bl.column + c)] = bl.first_column;
      if (bl.role == Role::kBand) m.w = std::max(m.w, bl.column + bl.tangent - 1 - bl.first_column);
    }
    m.plus_offset.assign(m.blocks.size(), -1);
    std::size_t plus_size = 0, ambient_total = 0;
    for (int b : m.varying) {
      const Block& bl = m.blocks[static_cast<std::size_t>(b)];
      ambient_total += static_cast<std::size_t>(bl.ambient);
      if (bl.manifold) {
        m.plus_offset[static_cast<std::size_t>(b)] = static_cast<int>(plus_size);
        plus_size += static_cast<std::size_t>(bl.ambient * bl.tangent);
      }
    }
    m.plus_jacobians.assign(plus_size, 0.0);
    m.x_saved.assign(ambient_total, 0.0);
    m.gradient.assign(static_cast<std::size_t>(m.n), 0.0);
    m.profile = std::move(first);
    for (int r = 0; r < m.n; ++r)
      m.entries += static_cast<std::size_t>(r - m.profile[static_cast<std::size_t>(r)] + 1);
  } catch (...) {
    delete impl_;
    throw;
  }
}

BandedSolver::~BandedSolver() { delete impl_; }

BandedSolver::BorderCovariance BandedSolver::borderCovariance() {
  Impl& m = *impl_;
  BorderCovariance out;
  if (m.H.size() != m.n || m.nd == 0) return out;
  out.cost = m.evaluate(true);
  for (const Residual& r : m.residuals) out.rows += r.num_residuals;
  if (!std::isfinite(out.cost)) return out;
  m.F.matrix().values() = m.H.values();
  if (!m.F.factor()) return out;
  const int d = m.nd, first = m.n - d;
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(d, d);
  for (int i = 0; i < d; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = m.F.lower(first + i, first + j);
  // S^-1 = L^-T L^-1.
  const Eigen::MatrixXd Linv =
      L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d));
  const Eigen::MatrixXd cov = Linv.transpose() * Linv;
  out.covariance.resize(static_cast<std::size_t>(d) * static_cast<std::size_t>(d));
  Eigen::Map<RowMatrix>(out.covariance.data(), d, d) = cov;
  out.ok = cov.allFinite();
  return out;
}

int BandedSolver::borderColumn(const double* values) const {
  const Impl& m = *impl_;
  for (const Block& bl : m.blocks)
    if (bl.values == values)
      return bl.role == Role::kBorder && !bl.constant && bl.used && bl.column >= 0
                 ? bl.column - (m.n - m.nd)
                 : -1;
  return -1;
}

int BandedSolver::columns() const { return impl_->n; }
int BandedSolver::bandColumns() const { return impl_->nb; }
int BandedSolver::interleavedColumns() const { return impl_->ni; }
int BandedSolver::borderColumns() const { return impl_->nd; }
int BandedSolver::bandwidth() const { return impl_->w; }
std::size_t BandedSolver::envelopeEntries() const { return impl_->entries; }

struct BandedSolverWindow::Data {
  std::vector<int> blocks;  // window blocks (varying band blocks of the range), column order
  std::vector<int> column;  // per solver block: its first window column, -1 outside
  std::vector<std::size_t> residuals;  // touching the window
  int n = 0;
  std::vector<dq::SymmetricBandMatrix<double>> N;   // per row group
  std::vector<std::vector<double>> g;               // per row group: J_g^T r_g
  dq::BandedCholesky<double> A{dq::BandProfile()};  // the weighted system, factored in place
  std::vector<double> sum, sum_g;  // sum_g w_g N_g and sum_g w_g g_g for the weights `weights`
  std::vector<double> weights;     // of sum (empty: not formed yet)
  int updates = 0;                 // incremental updates of sum since it was formed
  std::vector<double> delta, x0;   // x0: the blocks' ambient values at linearization
};

BandedSolverWindow::BandedSolverWindow() : d_(std::make_unique<Data>()) {}
BandedSolverWindow::~BandedSolverWindow() = default;
BandedSolverWindow::BandedSolverWindow(BandedSolverWindow&&) noexcept = default;
BandedSolverWindow& BandedSolverWindow::operator=(BandedSolverWindow&&) noexcept = default;
int BandedSolverWindow::columns() const { return d_->n; }
int BandedSolverWindow::residualBlocks() const { return static_cast<int>(d_->residuals.size()); }

BandedSolverWindow BandedSolver::linearizeWindow(int first_band, int last_band, int num_groups) {
  Impl& m = *impl_;
  if (m.threads == 0) m.planThreads(1);
  BandedSolverWindow out;
  BandedSolverWindow::Data& w = *out.d_;
  first_band = std::max(first_band, 0);
  last_band = std::min(last_band, static_cast<int>(m.band.size()));
  w.column.assign(m.blocks.size(), -1);
  for (int i = first_band; i < last_band; ++i) {
    const int b = m.band[static_cast<std::size_t>(i)];
    const Block& bl = m.blocks[static_cast<std::size_t>(b)];
    if (bl.constant || !bl.used) continue;
    w.blocks.push_back(b);
    w.column[static_cast<std::size_t>(b)] = w.n;
    w.n += bl.tangent;
  }
  std::vector<int> first(static_cast<std::size_t>(w.n));
  for (int b : w.blocks) {
    const int c = w.column[static_cast<std::size_t>(b)];
    for (int k = 0; k < m.blocks[static_cast<std::size_t>(b)].tangent; ++k)
      first[static_cast<std::size_t>(c + k)] = c;
  }
  for (std::size_t r = 0; r < m.residuals.size(); ++r) {
    const Residual& res = m.residuals[r];
    int lo = std::numeric_limits<int>::max();
    for (int q = 0; q < res.num_blocks; ++q) {
      const int c = w.column[static_cast<std::size_t>(
          m.residual_blocks[res.first + static_cast<std::size_t>(q)])];
      if (c >= 0) lo = std::min(lo, c);
    }
    if (lo == std::numeric_limits<int>::max()) continue;
    w.residuals.push_back(r);
    for (int q = 0; q < res.num_blocks; ++q) {
      const int b = m.residual_blocks[res.first + static_cast<std::size_t>(q)];
      const int c = w.column[static_cast<std::size_t>(b)];
      if (c < 0) continue;
      for (int k = 0; k < m.blocks[static_cast<std::size_t>(b)].tangent; ++k)
        first[static_cast<std::size_t>(c + k)] =
            std::min(first[static_cast<std::size_t>(c + k)], lo);
    }
  }
  const dq::BandProfile profile = dq::BandProfile::envelope(std::move(first));
  w.N.assign(static_cast<std::size_t>(std::max(num_groups, 1)),
             dq::SymmetricBandMatrix<double>(profile));
  w.g.assign(w.N.size(), std::vector<double>(static_cast<std::size_t>(w.n), 0.0));
  w.A = dq::BandedCholesky<double>(profile);
  for (int b : w.blocks) {
    const Block& bl = m.blocks[static_cast<std::size_t>(b)];
    w.x0.insert(w.x0.end(), bl.values, bl.values + bl.ambient);
  }
  // Linearize: per residual its Jacobian over the window's columns, split by row group.
  m.computePlusJacobians();
  Accumulator& a = m.acc[0];
  std::vector<int> groups, wcols,
      wlocal;  // window column / local column of each window column of the residual
  Eigen::MatrixXd Jw, h;
  Eigen::VectorXd rw, gw;
  for (std::size_t r : w.residuals) {
    const Residual& res = m.residuals[r];
    a.cost = 0.0;
    if (!m.linearize(res, a, true)) continue;  // (a failed evaluation contributes nothing)
    const int mr = res.num_residuals;
    groups.assign(static_cast<std::size_t>(mr), 0);
    if (const auto* rg = dynamic_cast<const RowGroupedCost*>(res.cost))
      rg->rowGroups(groups.data());
    wcols.clear();
    wlocal.clear();
    int local = 0;
    for (int q = 0; q < res.num_blocks; ++q) {
      const int b = m.residual_blocks[res.first + static_cast<std::size_t>(q)];
      const Block& bl = m.blocks[static_cast<std::size_t>(b)];
      if (bl.constant) continue;
      const int c = w.column[static_cast<std::size_t>(b)];
      for (int k = 0; k < bl.tangent; ++k) {
        if (c >= 0) {
          wcols.push_back(c + k);
          wlocal.push_back(local + k);
        }
      }
      local += bl.tangent;
    }
    const int nw = static_cast<int>(wcols.size());
    Eigen::Map<const RowMatrix> J(a.j.data(), mr, res.num_columns);
    for (int grp = 0; grp < static_cast<int>(w.N.size()); ++grp) {
      int rows = 0;
      for (int i = 0; i < mr; ++i) rows += groups[static_cast<std::size_t>(i)] == grp;
      if (rows == 0) continue;
      Jw.resize(rows, nw);
      rw.resize(rows);
      for (int i = 0, k = 0; i < mr; ++i) {
        if (groups[static_cast<std::size_t>(i)] != grp) continue;
        for (int c = 0; c < nw; ++c) Jw(k, c) = J(i, wlocal[static_cast<std::size_t>(c)]);
        rw[k++] = a.r[static_cast<std::size_t>(i)];
      }
      h.setZero(nw, nw);
      h.selfadjointView<Eigen::Lower>().rankUpdate(Jw.transpose());
      gw.noalias() = Jw.transpose() * rw;
      dq::SymmetricBandMatrix<double>& N = w.N[static_cast<std::size_t>(grp)];
      std::vector<double>& g = w.g[static_cast<std::size_t>(grp)];
      for (int p = 0; p < nw; ++p) {
        const int gp = wcols[static_cast<std::size_t>(p)];
        g[static_cast<std::size_t>(gp)] += gw[p];
        for (int q = 0; q <= p; ++q) {
          const int gq = wcols[static_cast<std::size_t>(q)];
          N.add(gp, gq, h(p, q));
        }
      }
    }
  }
  return out;
}

bool BandedSolver::stepWindow(BandedSolverWindow& window, const std::vector<double>& weights) {
  Impl& m = *impl_;
  BandedSolverWindow::Data& w = *window.d_;
  restoreWindow(window);
  // sum_g w_g N_g, updated by the groups whose weight changed since the last step (a fold loop
  // changes two; a new candidate one or two more), formed afresh every 64 updates.
  const std::size_t entries = w.A.profile().storage(), groups = w.N.size();
  auto weightOf = [&](std::size_t grp) { return grp < weights.size() ? weights[grp] : 1.0; };
  if (w.weights.empty() || w.updates >= 64) {
    w.sum.assign(entries, 0.0);
    w.sum_g.assign(static_cast<std::size_t>(w.n), 0.0);
    w.weights.assign(groups, 0.0);
    w.updates = 0;
  }
  for (std::size_t grp = 0; grp < groups; ++grp) {
    const double dc = weightOf(grp) - w.weights[grp];
    if (dc == 0.0) continue;
    const double* N = w.N[grp].values().data();
    for (std::size_t i = 0; i < entries; ++i) w.sum[i] += dc * N[i];
    for (int i = 0; i < w.n; ++i)
      w.sum_g[static_cast<std::size_t>(i)] += dc * w.g[grp][static_cast<std::size_t>(i)];
    w.weights[grp] = weightOf(grp);
    ++w.updates;
  }
  std::copy(w.sum.begin(), w.sum.end(), w.A.matrix().values().begin());
  w.delta.resize(static_cast<std::size_t>(w.n));
  for (int i = 0; i < w.n; ++i)
    w.delta[static_cast<std::size_t>(i)] = -w.sum_g[static_cast<std::size_t>(i)];
  for (int i = 0; i < w.n; ++i) w.A.matrix()(i, i) *= 1.0 + 1e-12;  // a whisper of damping
  if (!w.A.factor()) return false;
  w.A.solve(w.delta.data());
  for (double v : w.delta)
    if (!std::isfinite(v)) return false;
  std::size_t off = 0;
  std::vector<double> tmp;
  for (int b : w.blocks) {
    const Block& bl = m.blocks[static_cast<std::size_t>(b)];
    const double* x0 = &w.x0[off];
    const double* d = &w.delta[static_cast<std::size_t>(w.column[static_cast<std::size_t>(b)])];
    if (bl.manifold) {
      if (!bl.manifold->Plus(x0, d, bl.values)) {
        restoreWindow(window);
        return false;
      }
    } else {
      for (int i = 0; i < bl.ambient; ++i) bl.values[i] = x0[i] + d[i];
    }
    off += static_cast<std::size_t>(bl.ambient);
  }
  return true;
}

void BandedSolver::restoreWindow(const BandedSolverWindow& window) {
  const Impl& m = *impl_;
  const BandedSolverWindow::Data& w = *window.d_;
  std::size_t off = 0;
  for (int b : w.blocks) {
    const Block& bl = m.blocks[static_cast<std::size_t>(b)];
    std::copy(
        w.x0.begin() + static_cast<std::ptrdiff_t>(off),
        w.x0.begin() + static_cast<std::ptrdiff_t>(off + static_cast<std::size_t>(bl.ambient)),
        bl.values);
    off += static_cast<std::size_t>(bl.ambient);
  }
}

BandedSolverSummary BandedSolver::solve(const BandedSolverOptions& options) {
  Impl& m = *impl_;
  BandedSolverSummary sum;
  if (m.H.size() != m.n) {
    try {
      const dq::BandProfile profile = dq::BandProfile::envelope(m.profile);
      m.H = dq::SymmetricBandMatrix<double>(profile);
      m.F = dq::BandedCholesky<double>(profile);
    } catch (const std::bad_alloc&) {
      m.H = dq::SymmetricBandMatrix<double>();
      m.F = dq::BandedCholesky<double>(dq::BandProfile());
      throw NormalMatrixTooLarge(2 * m.entries * sizeof(double));
    }
    m.threads = 0;  // the thread plan sizes the shared rows from H
  }
  const int threads = std::max(1, std::min(options.num_threads, 16));
  if (m.threads != threads) m.planThreads(threads);

  auto t0 = Clock::now();
  double cost = m.evaluate(true);
  sum.evaluate_seconds += secondsSince(t0);
  sum.initial_cost = sum.final_cost = cost;
  if (!std::isfinite(cost)) {
    sum.failed = true;
    sum.message = "the residuals could not be evaluated at the initial point";
    return sum;
  }
  double radius = options.initial_trust_region_radius, decrease = 2.0;
  while (sum.iterations < options.max_iterations) {
    const std::vector<double>& g = m.gradient;
    double gmax = 0.0;
    for (double v : g) gmax = std::max(gmax, std::fabs(v));
    if (gmax <= options.gradient_tolerance) {
      sum.converged = true;
      sum.message = "gradient tolerance reached";
      break;
    }
    ++sum.iterations;
    t0 = Clock::now();
    const double mu = 1.0 / radius;
    const bool solved = m.solveStep(mu);
    sum.linear_seconds += secondsSince(t0);
    if (!solved) {
      radius /= decrease;
      decrease *= 2.0;
      if (radius < 1e-32) {
        sum.failed = true;
        sum.message = "the damped normal equations stayed singular";
        break;
      }
      continue;
    }
    m.saveState();
    double dnorm = 0.0, gd = 0.0, dd = 0.0;
    for (std::size_t i = 0; i < m.delta.size(); ++i) {
      dnorm += m.delta[i] * m.delta[i];
      gd += g[i] * m.delta[i];
      dd += m.damping[i] * m.delta[i] * m.delta[i];
    }
    dnorm = std::sqrt(dnorm);
    const double xnorm = m.stateNorm();
    if (dnorm <= options.parameter_tolerance * (xnorm + options.parameter_tolerance)) {
      sum.converged = true;
      sum.message = "parameter tolerance reached";
      break;
    }
    // Model decrease of the undamped quadratic: -g.d - 1/2 d^T H d, with H d = -g - mu D d.
    const double model = -0.5 * gd + 0.5 * dd;
    if (model >= 0.0 && model <= options.function_tolerance * cost) {
      // Even the quadratic model promises less than the tolerance: the point is the minimum to
      // within it (saves evaluating a candidate that could only confirm this).
      sum.converged = true;
      sum.message = "function tolerance reached (model decrease)";
      break;
    }
    t0 = Clock::now();
    double new_cost = std::numeric_limits<double>::quiet_NaN();
    if (m.applyStep()) new_cost = m.evaluate(false);
    sum.evaluate_seconds += secondsSince(t0);
    const double ratio = (cost - new_cost) / model;
    if (std::isfinite(new_cost) && model > 0.0 && ratio > 1e-3) {
      ++sum.successful_steps;
      const bool small = std::fabs(cost - new_cost) <= options.function_tolerance * cost;
      cost = new_cost;
      radius = std::min(1e16, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3)));
      decrease = 2.0;
      if (small) {
        sum.converged = true;
        sum.message = "function tolerance reached";
        break;
      }
      if (sum.iterations >= options.max_iterations) break;  // no Jacobian needed at the last point
      t0 = Clock::now();
      const double c = m.evaluate(true);
      sum.evaluate_seconds += secondsSince(t0);
      if (!std::isfinite(c)) {
        sum.failed = true;
        sum.message = "the residuals could not be evaluated";
        break;
      }
    } else {
      m.restoreState();
      if (std::isfinite(new_cost) &&
          std::fabs(cost - new_cost) <= options.function_tolerance * cost && model >= 0.0) {
        sum.converged = true;
        sum.message = "function tolerance reached";
        break;
      }
      radius /= decrease;
      decrease *= 2.0;
    }
  }
  if (!sum.converged && !sum.failed && sum.message.empty())
    sum.message = "maximum number of iterations reached";
  sum.final_cost = cost;
  return sum;
}

}  // namespace dqpose::fusion
