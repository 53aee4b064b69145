// Levenberg-Marquardt for a ceres::Problem whose normal matrix has an envelope (variable-band)
// structure in a given order of parameter blocks: the structure of every continuous-time spline
// fit. Each measurement touches the K control points of one segment (the band), a slowly
// varying bias knot touches the control points of its support (seconds of them), and a few
// global blocks (gravity; later time offset, extrinsic) touch everything.
//
// Why not ceres::Solve: the fitter solves several rounds (noise re-estimation between them),
// each a weighted least-squares problem Gauss-Newton finishes in one or two steps. Every
// ceres::Solve call repeats the preprocessing, the fill-reducing ordering and the symbolic
// analysis of J^T J. Here the structure is analysed once, and a step accumulates J^T J straight
// into envelope storage and factors it in O(entries x row overlap) (dq/linalg/banded_cholesky.h on
// an envelope profile).
//
// Column order (the "layout"), all of it in tangent coordinates:
//   - band blocks, in the given (time) order;
//   - every other non-constant block that is not a border block is INTERLEAVED right after the
//     last band block it shares a residual with (a bias knot after the last control point of
//     its support); one that shares none goes after the band, before the border;
//   - border blocks, in the given order, last.
// With that order a row's profile (first stored column) is the first column of any residual
// touching it: control-point rows keep the narrow band (plus the few columns of a bias knot
// interleaved just before them), a bias row has one long profile back to the start of its
// support, a border row the full width. Storage and work are linear in the number of control
// points, whatever the number of bias knots. (The previous solver kept every non-band block in a
// dense border: the border x band storage L^-1 B grew with the square of the duration.)
//
// The objective, the residual and Jacobian evaluation (the problem's own CostFunctions,
// LossFunctions with Ceres' corrector, Manifolds) and the trust-region rule are Ceres': the
// step solves (J^T J + mu D) delta = -J^T r with D = diag(J^T J) clamped to [1e-6, 1e32],
// mu = 1 / radius, radius updated as in Ceres' LEVENBERG_MARQUARDT strategy; a step is taken
// when the relative decrease ratio exceeds 1e-3. Terminates like Ceres: relative cost change
// <= function_tolerance, step <= parameter_tolerance (|x| + parameter_tolerance), max-norm of
// the gradient <= gradient_tolerance, or max_iterations; and, unlike Ceres, without evaluating
// the candidate when the model's own predicted decrease is <= function_tolerance * cost (one
// evaluation less per weighted least-squares round that Gauss-Newton has already solved).
// A cost function that also implements TangentJacobianCost gives its Jacobians in tangent
// coordinates directly (no ambient Jacobian times PlusJacobian).
//
// Threads: the residual blocks are cut into 2 x num_threads contiguous chunks; the even chunks
// are evaluated in parallel, then the odd ones, each accumulating straight into the shared
// normal matrix. Rows that two chunks of one colour both touch (the border, a constant bias, a
// bias knot longer than a chunk) are accumulated per thread and added afterwards. The result
// does not depend on the thread count beyond the rounding of the summation order.
//
// Preconditions: the problem's structure (blocks, residuals, constancy) does not change after
// construction. Memory: the envelope twice (the normal matrix and its factor) plus the problem.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/problem.h>

#include <cstddef>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace dqpose::fusion {

/// A cost function that can also evaluate its Jacobians in the tangent spaces of its parameter
/// blocks' manifolds: jacobians[k] (when not null) is num_residuals x TangentSize(block k),
/// row-major; blocks without a manifold have tangent = ambient. The residuals must equal
/// Evaluate's.
class TangentJacobianCost : public ceres::CostFunction {
 public:
  virtual bool EvaluateTangent(double const* const* parameters, double* residuals,
                               double** jacobians) const = 0;
};

/// Thrown by BandedSolver::solve (a std::bad_alloc) when the normal matrix and its factor do not
/// fit in memory; bytes() is what they need.
class NormalMatrixTooLarge : public std::bad_alloc {
 public:
  explicit NormalMatrixTooLarge(std::size_t bytes) : bytes_(bytes) {}
  const char* what() const noexcept override { return "the normal matrix does not fit in memory"; }
  std::size_t bytes() const { return bytes_; }

 private:
  std::size_t bytes_;
};

/// Optional interface of a cost function whose rows fall into groups (the fitter: pose
/// cross-validation folds, gyro, accelerometer, smoothness), for BandedSolver::linearizeWindow.
class RowGroupedCost {
 public:
  virtual ~RowGroupedCost() = default;
  /// group[r] >= 0 for each of the cost's num_residuals rows.
  virtual void rowGroups(int* group) const = 0;
};

/// A local linearization of a BandedSolver's problem (BandedSolver::linearizeWindow).
class BandedSolverWindow {
 public:
  BandedSolverWindow();
  ~BandedSolverWindow();
  BandedSolverWindow(BandedSolverWindow&&) noexcept;
  BandedSolverWindow& operator=(BandedSolverWindow&&) noexcept;
  int columns() const;         ///< tangent columns of the window's blocks
  int residualBlocks() const;  ///< residual blocks touching them

 private:
  friend class BandedSolver;
  struct Data;
  std::unique_ptr<Data> d_;
};

struct BandedSolverOptions {
  int max_iterations = 50;
  double function_tolerance = 1e-6;
  double parameter_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  double initial_trust_region_radius = 1e4;  // Ceres' default
  int num_threads = 1;
};

struct BandedSolverSummary {
  int iterations = 0;  // steps tried (accepted or not), Ceres' count
  int successful_steps = 0;
  double initial_cost = 0.0;  // 1/2 sum rho(|r|^2), as Ceres reports it
  double final_cost = 0.0;
  bool converged = false;  // a tolerance was met (not max_iterations or a failure)
  bool failed = false;     // evaluation failed at the start point, or no step could be solved
  std::string message;
  double evaluate_seconds = 0.0;  // residuals, Jacobians and J^T J accumulation
  double linear_seconds = 0.0;    // factorization and solves
};

class BandedSolver {
 public:
  /// band_blocks: parameter blocks in band (time) order; border_blocks: the global blocks (put
  /// last, dense rows). Constant blocks in either list are skipped; every other non-constant
  /// block a residual uses is interleaved (see the header comment). Throws std::invalid_argument
  /// for a block not in the problem or listed twice. The envelope is allocated by the first
  /// solve (NormalMatrixTooLarge when it does not fit).
  BandedSolver(const ceres::Problem& problem, const std::vector<double*>& band_blocks,
               const std::vector<double*>& border_blocks = {});
  ~BandedSolver();
  BandedSolver(const BandedSolver&) = delete;
  BandedSolver& operator=(const BandedSolver&) = delete;

  /// Minimizes the problem's cost in place (the parameter blocks' memory).
  BandedSolverSummary solve(const BandedSolverOptions& options);

  /// Linearizes, at the current state, the problem restricted to the band blocks [first_band,
  /// last_band) of the band order, every other block held at its value: the residual blocks
  /// touching them, one normal matrix and gradient per row group (RowGroupedCost; group 0 for
  /// other costs), num_groups of them. For cheap local refits with reweighted or deleted rows
  /// (the fitter's cross-validation, fit_weight_selection.h): costs one evaluation of those
  /// residual blocks; memory num_groups + 1 envelopes of the window.
  BandedSolverWindow linearizeWindow(int first_band, int last_band, int num_groups);
  /// Solves the Gauss-Newton step of the window's system with row group g weighted by
  /// weights[g], (sum_g w_g N_g) delta = -sum_g w_g J_g^T r_g, and applies it to the window's
  /// blocks from their state at linearization. False (the blocks left at that state) when the
  /// weighted system is not positive definite.
  bool stepWindow(BandedSolverWindow& window, const std::vector<double>& weights);
  /// Puts the window's blocks back to their state at linearization.
  void restoreWindow(const BandedSolverWindow& window);

  /// The marginal covariance of the border's tangent columns under J^T J at the current state:
  /// the inverse of the border's Schur complement, from the bottom-right block L_dd of the
  /// undamped factor (J^T J = L L^T gives S = L_dd L_dd^T). One evaluation with Jacobians and
  /// one factorization (after a solve). Not scaled by the residuals: `cost` and `rows` (all
  /// residuals) are given for that. ok false when J^T J is not positive definite.
  struct BorderCovariance {
    bool ok = false;
    std::vector<double> covariance;  ///< borderColumns()^2, row-major
    double cost = 0.0;
    int rows = 0;
  };
  BorderCovariance borderCovariance();
  /// The first column of a border block in borderCovariance (0 .. borderColumns()-1); -1 when
  /// it is constant, unused or not a border block.
  int borderColumn(const double* values) const;

  int columns() const;             ///< all varying tangent columns
  int bandColumns() const;         ///< of the band blocks
  int interleavedColumns() const;  ///< of the interleaved blocks
  int borderColumns() const;       ///< of the border blocks
  /// Widest profile (row - first stored column) of a band row.
  int bandwidth() const;
  /// Doubles in one copy of the envelope.
  std::size_t envelopeEntries() const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace dqpose::fusion
