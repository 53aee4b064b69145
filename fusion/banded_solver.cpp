// Banded Levenberg-Marquardt (see banded_solver.h).
#include "fusion/banded_solver.h"

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>

namespace fusion {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Block {
  double* values = nullptr;
  int ambient = 0, tangent = 0;
  const ceres::Manifold* manifold = nullptr;
  bool constant = false;
  int column = -1;  // first global column: band 0 .. nb-1, border nb .. nb+nd-1
};

struct Residual {
  const ceres::CostFunction* cost = nullptr;
  const ceres::LossFunction* loss = nullptr;
  std::vector<int> blocks;   // into Impl::blocks
  std::vector<int> columns;  // global column of each local (tangent) column, non-constant blocks only
  int num_residuals = 0;
};

/// One thread's share: a contiguous run of residual blocks and its own normal equations.
struct Accumulator {
  std::size_t first = 0, last = 0;  // residual blocks [first, last)
  int row_lo = 0, row_hi = -1;      // band rows this run touches
  std::vector<double> band, coupling, border, gradient;
  double cost = 0.0;
  bool ok = true;
  // scratch
  std::vector<double> r, ja, j, h, g;
  std::vector<const double*> params;
  std::vector<double*> jac_ptrs;
};

}  // namespace

struct BandedSolver::Impl {
  std::vector<Block> blocks;
  std::vector<Residual> residuals;
  int nb = 0, nd = 0, w = 0;              // band columns, border columns, bandwidth
  std::vector<int> varying;               // non-constant blocks
  std::vector<double> plus_jacobians;     // per varying block with a manifold: ambient x tangent
  std::vector<int> plus_offset;           // per block, -1: identity
  std::vector<Accumulator> acc;  // one per thread, set up by the first solve
  std::vector<int> border_first_row;  // per border column (ascending): first band row it couples to

  // normal equations (in acc[0] after the reduction) and the factor copies
  std::vector<double> L, Y, delta, x_saved;
  std::vector<int> active;

  int stride() const { return w + 1; }

  void computePlusJacobians() {
    for (int b : varying) {
      const Block& bl = blocks[b];
      if (plus_offset[b] >= 0) bl.manifold->PlusJacobian(bl.values, &plus_jacobians[plus_offset[b]]);
    }
  }

  /// Cost (and with jacobians, J^T J and J^T r) of residual block k into a.
  bool evaluateBlock(const Residual& res, Accumulator& a, bool jacobians) const {
    const int m = res.num_residuals;
    const std::size_t nblk = res.blocks.size();
    a.r.resize(m);
    a.params.resize(nblk);
    a.jac_ptrs.assign(nblk, nullptr);
    std::size_t ja_size = 0;
    for (std::size_t k = 0; k < nblk; ++k) {
      const Block& bl = blocks[res.blocks[k]];
      a.params[k] = bl.values;
      if (jacobians && !bl.constant) ja_size += static_cast<std::size_t>(m * bl.ambient);
    }
    if (jacobians) {
      a.ja.resize(ja_size);
      std::size_t off = 0;
      for (std::size_t k = 0; k < nblk; ++k) {
        const Block& bl = blocks[res.blocks[k]];
        if (bl.constant) continue;
        a.jac_ptrs[k] = a.ja.data() + off;
        off += static_cast<std::size_t>(m * bl.ambient);
      }
    }
    if (!res.cost->Evaluate(a.params.data(), a.r.data(), jacobians ? a.jac_ptrs.data() : nullptr)) return false;
    Eigen::Map<Eigen::VectorXd> r(a.r.data(), m);
    const double s = r.squaredNorm();
    double rho[3] = {s, 1.0, 0.0};
    if (res.loss) res.loss->Evaluate(s, rho);
    if (!std::isfinite(rho[0])) return false;
    a.cost += 0.5 * rho[0];
    if (!jacobians) return true;

    const int nc = static_cast<int>(res.columns.size());
    a.j.resize(static_cast<std::size_t>(m * nc));
    Eigen::Map<RowMatrix> J(a.j.data(), m, nc);
    int col = 0;
    for (std::size_t k = 0; k < nblk; ++k) {
      const int b = res.blocks[k];
      const Block& bl = blocks[b];
      if (bl.constant) continue;
      Eigen::Map<const RowMatrix> Ja(a.jac_ptrs[k], m, bl.ambient);
      if (plus_offset[b] < 0) {
        J.middleCols(col, bl.tangent) = Ja;
      } else {
        Eigen::Map<const RowMatrix> P(&plus_jacobians[plus_offset[b]], bl.ambient, bl.tangent);
        J.middleCols(col, bl.tangent).noalias() = Ja * P;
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
    a.h.resize(static_cast<std::size_t>(nc * nc));
    a.g.resize(static_cast<std::size_t>(nc));
    Eigen::Map<RowMatrix> H(a.h.data(), nc, nc);
    Eigen::Map<Eigen::VectorXd> g(a.g.data(), nc);
    H.noalias() = J.transpose() * J;
    g.noalias() = J.transpose() * r;

    const int W = stride();
    for (int p = 0; p < nc; ++p) {
      const int gp = res.columns[p];
      a.gradient[gp] += g[p];
      for (int q = 0; q <= p; ++q) {
        const int gq = res.columns[q];
        const double v = H(p, q);
        const int hi = std::max(gp, gq), lo = std::min(gp, gq);
        if (hi < nb) {
          a.band[static_cast<std::size_t>(hi) * W + (lo - hi + w)] += v;
        } else if (lo >= nb) {
          a.border[static_cast<std::size_t>(hi - nb) * nd + (lo - nb)] += v;
        } else {
          a.coupling[static_cast<std::size_t>(lo) * nd + (hi - nb)] += v;
        }
      }
    }
    return true;
  }

  void clear(Accumulator& a, bool jacobians) const {
    a.cost = 0.0;
    a.ok = true;
    if (!jacobians) return;
    std::fill(a.gradient.begin(), a.gradient.end(), 0.0);
    std::fill(a.border.begin(), a.border.end(), 0.0);
    if (a.row_hi >= a.row_lo) {
      const int W = stride();
      std::fill(a.band.begin() + static_cast<std::ptrdiff_t>(a.row_lo) * W,
                a.band.begin() + static_cast<std::ptrdiff_t>(a.row_hi + 1) * W, 0.0);
      std::fill(a.coupling.begin() + static_cast<std::ptrdiff_t>(a.row_lo) * nd,
                a.coupling.begin() + static_cast<std::ptrdiff_t>(a.row_hi + 1) * nd, 0.0);
    }
  }

  /// Evaluates every residual block (threads over acc); with jacobians the normal equations end
  /// up in acc[0]. Returns the cost, or NaN when an evaluation failed.
  double evaluate(bool jacobians) {
    if (jacobians) computePlusJacobians();
    auto run = [&](Accumulator& a) {
      clear(a, jacobians);
      for (std::size_t k = a.first; k < a.last && a.ok; ++k) a.ok = evaluateBlock(residuals[k], a, jacobians);
    };
    std::vector<std::thread> threads;
    for (std::size_t t = 1; t < acc.size(); ++t) threads.emplace_back(run, std::ref(acc[t]));
    run(acc[0]);
    for (std::thread& th : threads) th.join();
    double cost = 0.0;
    for (const Accumulator& a : acc) {
      if (!a.ok) return std::numeric_limits<double>::quiet_NaN();
      cost += a.cost;
    }
    if (jacobians) {
      Accumulator& a0 = acc[0];
      const int W = stride();
      for (std::size_t t = 1; t < acc.size(); ++t) {
        const Accumulator& a = acc[t];
        for (std::size_t i = 0; i < a.gradient.size(); ++i) a0.gradient[i] += a.gradient[i];
        for (std::size_t i = 0; i < a.border.size(); ++i) a0.border[i] += a.border[i];
        for (std::size_t i = static_cast<std::size_t>(a.row_lo) * W; i < static_cast<std::size_t>(a.row_hi + 1) * W; ++i)
          a0.band[i] += a.band[i];
        for (std::size_t i = static_cast<std::size_t>(a.row_lo) * nd; i < static_cast<std::size_t>(a.row_hi + 1) * nd; ++i)
          a0.coupling[i] += a.coupling[i];
      }
    }
    return std::isfinite(cost) ? cost : std::numeric_limits<double>::quiet_NaN();
  }

  /// In-place banded Cholesky of the row-wise lower band L (stride w + 1). False if not SPD.
  bool factorBand() {
    const int W = stride();
    for (int i = 0; i < nb; ++i) {
      double* ri = &L[static_cast<std::size_t>(i) * W];
      const int j0 = std::max(0, i - w);
      for (int j = j0; j <= i; ++j) {
        const double* rj = &L[static_cast<std::size_t>(j) * W];
        double s = ri[j - i + w];
        const int k0 = std::max(j0, j - w);
        const double* a = ri + (k0 - i + w);
        const double* b = rj + (k0 - j + w);
        for (int k = 0; k < j - k0; ++k) s -= a[k] * b[k];
        if (j < i) {
          ri[j - i + w] = s / rj[w];
        } else {
          if (!(s > 0.0) || !std::isfinite(s)) return false;
          ri[w] = std::sqrt(s);
        }
      }
    }
    return true;
  }

  /// x <- L^-1 x for a band vector.
  void forward(double* x) const {
    const int W = stride();
    for (int i = 0; i < nb; ++i) {
      const double* ri = &L[static_cast<std::size_t>(i) * W];
      double s = x[i];
      for (int k = std::max(0, i - w); k < i; ++k) s -= ri[k - i + w] * x[k];
      x[i] = s / ri[w];
    }
  }
  /// x <- L^-T x.
  void backward(double* x) const {
    const int W = stride();
    for (int i = nb - 1; i >= 0; --i) {
      double s = x[i];
      for (int k = i + 1; k <= std::min(nb - 1, i + w); ++k) s -= L[static_cast<std::size_t>(k) * W + (i - k + w)] * x[k];
      x[i] = s / L[static_cast<std::size_t>(i) * W + w];
    }
  }

  /// Solves (H + mu diag) delta = -g; false if the damped matrix is not positive definite.
  bool solveStep(double mu, std::vector<double>* damping) {
    const Accumulator& a = acc[0];
    const int W = stride();
    damping->resize(static_cast<std::size_t>(nb + nd));
    L = a.band;
    for (int i = 0; i < nb; ++i) {
      double& d = L[static_cast<std::size_t>(i) * W + w];
      (*damping)[i] = mu * std::clamp(d, 1e-6, 1e32);
      d += (*damping)[i];
    }
    if (!factorBand()) return false;
    delta.assign(static_cast<std::size_t>(nb + nd), 0.0);
    for (int i = 0; i < nb + nd; ++i) delta[i] = -a.gradient[i];
    forward(delta.data());  // z = L^-1 f
    if (nd > 0) {
      Y = a.coupling;
      Eigen::Map<RowMatrix> Ym(Y.data(), nb, nd);
      // Row i of Y is zero beyond its first active[i] columns (the staircase, see the constructor).
      active.resize(static_cast<std::size_t>(nb));
      for (int i = 0, c = 0; i < nb; ++i) {
        while (c < nd && border_first_row[static_cast<std::size_t>(c)] <= i) ++c;
        active[static_cast<std::size_t>(i)] = c;
      }
      for (int i = 0; i < nb; ++i) {  // Y = L^-1 B, row by row
        const double* ri = &L[static_cast<std::size_t>(i) * W];
        for (int k = std::max(0, i - w); k < i; ++k) {
          const int ak = active[static_cast<std::size_t>(k)];
          if (ak > 0) Ym.row(i).head(ak) -= ri[k - i + w] * Ym.row(k).head(ak);
        }
        const int ai = active[static_cast<std::size_t>(i)];
        if (ai > 0) Ym.row(i).head(ai) /= ri[w];
      }
      Eigen::MatrixXd Sm(nd, nd);
      for (int r = 0; r < nd; ++r)
        for (int c = 0; c <= r; ++c) Sm(r, c) = Sm(c, r) = a.border[static_cast<std::size_t>(r) * nd + c];
      for (int r = 0; r < nd; ++r) {
        (*damping)[nb + r] = mu * std::clamp(Sm(r, r), 1e-6, 1e32);
        Sm(r, r) += (*damping)[nb + r];
      }
      for (int r0 = 0; r0 < nb;) {  // S -= Y^T Y over runs of rows with the same active width
        const int ac = active[static_cast<std::size_t>(r0)];
        int r1 = r0 + 1;
        while (r1 < nb && active[static_cast<std::size_t>(r1)] == ac) ++r1;
        if (ac > 0)
          Sm.topLeftCorner(ac, ac).selfadjointView<Eigen::Lower>().rankUpdate(Ym.block(r0, 0, r1 - r0, ac).transpose(), -1.0);
        r0 = r1;
      }
      const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt(Sm);
      if (llt.info() != Eigen::Success) return false;
      Eigen::Map<Eigen::VectorXd> z(delta.data(), nb);
      Eigen::Map<Eigen::VectorXd> db(delta.data() + nb, nd);
      db -= Ym.transpose() * z;
      db = llt.solve(Eigen::VectorXd(db));
      if (!db.allFinite()) return false;
      z -= Ym * db;
    }
    backward(delta.data());
    for (double v : delta)
      if (!std::isfinite(v)) return false;
    return true;
  }

  void saveState() {
    std::size_t off = 0;
    for (int b : varying) {
      const Block& bl = blocks[b];
      std::copy(bl.values, bl.values + bl.ambient, x_saved.begin() + static_cast<std::ptrdiff_t>(off));
      off += static_cast<std::size_t>(bl.ambient);
    }
  }
  void restoreState() {
    std::size_t off = 0;
    for (int b : varying) {
      const Block& bl = blocks[b];
      std::copy(x_saved.begin() + static_cast<std::ptrdiff_t>(off),
                x_saved.begin() + static_cast<std::ptrdiff_t>(off + bl.ambient), bl.values);
      off += static_cast<std::size_t>(bl.ambient);
    }
  }
  /// x <- x (+) delta (from the saved state); false if a manifold's Plus failed.
  bool applyStep() {
    std::size_t off = 0;
    for (int b : varying) {
      const Block& bl = blocks[b];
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

BandedSolver::BandedSolver(const ceres::Problem& problem, const std::vector<double*>& band_blocks) : impl_(new Impl) {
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
    m.plus_offset.push_back(-1);
    return index[values] = static_cast<int>(m.blocks.size()) - 1;
  };
  for (double* v : band_blocks) {
    if (!problem.HasParameterBlock(v)) throw std::invalid_argument("BandedSolver: a band block is not in the problem");
    if (index.count(v)) throw std::invalid_argument("BandedSolver: a band block is listed twice");
    Block& bl = m.blocks[static_cast<std::size_t>(blockOf(v))];
    if (bl.constant) continue;
    bl.column = m.nb;
    m.nb += bl.tangent;
  }
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<int> border_blocks;
  for (ceres::ResidualBlockId id : ids) {
    Residual res;
    res.cost = problem.GetCostFunctionForResidualBlock(id);
    res.loss = problem.GetLossFunctionForResidualBlock(id);
    res.num_residuals = res.cost->num_residuals();
    std::vector<double*> pb;
    problem.GetParameterBlocksForResidualBlock(id, &pb);
    for (double* v : pb) {
      const int b = blockOf(v);
      res.blocks.push_back(b);
      Block& bl = m.blocks[static_cast<std::size_t>(b)];
      if (!bl.constant && bl.column == -1) {  // border, numbered below
        border_blocks.push_back(b);
        bl.column = -2;
      }
    }
    m.residuals.push_back(std::move(res));
  }
  // Border blocks in the order of the first band row they couple to: row i of B = L^-1-fill of
  // the coupling is then zero beyond the first active(i) border columns (a staircase), which
  // solveStep exploits (bias knots of a long log couple to later and later rows).
  std::unordered_map<int, int> first_row;
  for (const Residual& res : m.residuals) {
    int lo = m.nb;
    for (int b : res.blocks) {
      const Block& bl = m.blocks[static_cast<std::size_t>(b)];
      if (!bl.constant && bl.column >= 0) lo = std::min(lo, bl.column);
    }
    for (int b : res.blocks) {
      const Block& bl = m.blocks[static_cast<std::size_t>(b)];
      if (bl.constant || bl.column != -2) continue;
      auto [it, inserted] = first_row.emplace(b, lo);
      if (!inserted) it->second = std::min(it->second, lo);
    }
  }
  std::stable_sort(border_blocks.begin(), border_blocks.end(),
                   [&](int a, int b) { return first_row[a] < first_row[b]; });
  for (int b : border_blocks) {
    Block& bl = m.blocks[static_cast<std::size_t>(b)];
    bl.column = m.nb + m.nd;
    m.nd += bl.tangent;
    for (int c = 0; c < bl.tangent; ++c) m.border_first_row.push_back(first_row[b]);
  }
  std::size_t plus_size = 0;
  for (std::size_t b = 0; b < m.blocks.size(); ++b) {
    const Block& bl = m.blocks[b];
    if (bl.constant || bl.column < 0) continue;
    m.varying.push_back(static_cast<int>(b));
    if (bl.manifold) {
      m.plus_offset[b] = static_cast<int>(plus_size);
      plus_size += static_cast<std::size_t>(bl.ambient * bl.tangent);
    }
  }
  m.plus_jacobians.assign(plus_size, 0.0);
  std::size_t ambient_total = 0;
  for (int b : m.varying) ambient_total += static_cast<std::size_t>(m.blocks[static_cast<std::size_t>(b)].ambient);
  m.x_saved.assign(ambient_total, 0.0);
  for (Residual& res : m.residuals) {
    int lo = std::numeric_limits<int>::max(), hi = -1;
    for (int b : res.blocks) {
      const Block& bl = m.blocks[static_cast<std::size_t>(b)];
      if (bl.constant) continue;
      for (int c = 0; c < bl.tangent; ++c) res.columns.push_back(bl.column + c);
      if (bl.column < m.nb) {
        lo = std::min(lo, bl.column);
        hi = std::max(hi, bl.column + bl.tangent - 1);
      }
    }
    if (hi >= 0) m.w = std::max(m.w, hi - lo);
  }
  if (m.w > kMaxBandwidth)
    throw std::invalid_argument("BandedSolver: bandwidth " + std::to_string(m.w) + " exceeds " +
                                std::to_string(kMaxBandwidth) + " (is the band order right?)");
}

BandedSolver::~BandedSolver() { delete impl_; }

int BandedSolver::bandColumns() const { return impl_->nb; }
int BandedSolver::borderColumns() const { return impl_->nd; }
int BandedSolver::bandwidth() const { return impl_->w; }

BandedSolverSummary BandedSolver::solve(const BandedSolverOptions& options) {
  Impl& m = *impl_;
  BandedSolverSummary sum;
  // Threads: contiguous runs of residual blocks with about equal rows.
  const int threads = std::max(1, std::min(options.num_threads, 16));
  if (static_cast<int>(m.acc.size()) != threads) {  // first solve, or another thread count
    m.acc.assign(static_cast<std::size_t>(threads), Accumulator{});
    std::size_t total = 0;
    for (const Residual& r : m.residuals) total += static_cast<std::size_t>(r.num_residuals);
    std::size_t k = 0, done = 0;
    for (int t = 0; t < threads; ++t) {
      Accumulator& a = m.acc[static_cast<std::size_t>(t)];
      a.first = k;
      const std::size_t target = total * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads);
      while (k < m.residuals.size() && (done < target || t == threads - 1)) done += static_cast<std::size_t>(m.residuals[k++].num_residuals);
      a.last = k;
      a.row_lo = std::numeric_limits<int>::max();
      a.row_hi = -1;
      for (std::size_t i = a.first; i < a.last; ++i)
        for (int c : m.residuals[i].columns)
          if (c < m.nb) a.row_lo = std::min(a.row_lo, c), a.row_hi = std::max(a.row_hi, c);
      if (t == 0) a.row_lo = 0, a.row_hi = m.nb - 1;  // acc[0] holds the sum
      // Zero once; evaluate() clears the rows each run touches (the others stay zero).
      a.band.assign(static_cast<std::size_t>(m.nb) * m.stride(), 0.0);
      a.coupling.assign(static_cast<std::size_t>(m.nb) * m.nd, 0.0);
      a.border.assign(static_cast<std::size_t>(m.nd) * m.nd, 0.0);
      a.gradient.assign(static_cast<std::size_t>(m.nb + m.nd), 0.0);
    }
  }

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
  std::vector<double> damping;
  while (sum.iterations < options.max_iterations) {
    const std::vector<double>& g = m.acc[0].gradient;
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
    const bool solved = m.solveStep(mu, &damping);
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
      dd += damping[i] * m.delta[i] * m.delta[i];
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
      if (std::isfinite(new_cost) && std::fabs(cost - new_cost) <= options.function_tolerance * cost && model >= 0.0) {
        sum.converged = true;
        sum.message = "function tolerance reached";
        break;
      }
      radius /= decrease;
      decrease *= 2.0;
    }
  }
  if (!sum.converged && !sum.failed && sum.message.empty()) sum.message = "maximum number of iterations reached";
  sum.final_cost = cost;
  return sum;
}

}  // namespace fusion
