// Levenberg-Marquardt for a ceres::Problem whose Jacobian is banded in a given order of
// parameter blocks plus a few dense "border" columns: the structure of every continuous-time
// spline fit (each measurement touches the K control points of one segment, and the global
// blocks: biases, gravity, intrinsics).
//
// Why not ceres::Solve: the fitter solves several rounds (noise re-estimation between them),
// each a weighted least-squares problem Gauss-Newton finishes in one or two steps. Every
// ceres::Solve call repeats the preprocessing, the fill-reducing ordering and the symbolic
// analysis of J^T J, which on the 75 s real recording cost more than the steps themselves
// (~1 s per round against ~0.3 s per step). Here the structure is analysed once, and a step
// accumulates J^T J straight into band storage and factors it in O(n w^2).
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
//
// Linear algebra: band columns (the tangent coordinates of the band blocks, in the given
// order) with bandwidth w = the widest column span of any residual block; border columns (every
// other non-constant block, in order of first use). With H = [A B; B^T C]:
//   A = L L^T (banded Cholesky, row-wise band storage), Y = L^-1 B, S = C - Y^T Y (dense LLT),
//   then delta_border = S^-1 (h - Y^T L^-1 f), delta_band = L^-T (L^-1 f - Y delta_border).
// Evaluation runs on num_threads threads over contiguous runs of residual blocks, each with its
// own accumulator.
//
// Preconditions: the problem's structure (blocks, residuals, constancy) does not change after
// construction; every residual block touching band blocks has a column span <= the bandwidth it
// implies (checked: the solver throws std::invalid_argument if the span exceeds kMaxBandwidth).
#pragma once

#include <ceres/problem.h>

#include <string>
#include <vector>

namespace fusion {

struct BandedSolverOptions {
  int max_iterations = 50;
  double function_tolerance = 1e-6;
  double parameter_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  double initial_trust_region_radius = 1e4;  // Ceres' default
  int num_threads = 1;
};

struct BandedSolverSummary {
  int iterations = 0;            // steps tried (accepted or not), Ceres' count
  int successful_steps = 0;
  double initial_cost = 0.0;     // 1/2 sum rho(|r|^2), as Ceres reports it
  double final_cost = 0.0;
  bool converged = false;        // a tolerance was met (not max_iterations or a failure)
  bool failed = false;           // evaluation failed at the start point, or no step could be solved
  std::string message;
  double evaluate_seconds = 0.0;  // residuals, Jacobians and J^T J accumulation
  double linear_seconds = 0.0;    // factorization and solves
};

class BandedSolver {
 public:
  static constexpr int kMaxBandwidth = 512;

  /// band_blocks: parameter blocks of problem in band order (constant ones are skipped); every
  /// other non-constant block that a residual uses is a border block.
  BandedSolver(const ceres::Problem& problem, const std::vector<double*>& band_blocks);
  ~BandedSolver();
  BandedSolver(const BandedSolver&) = delete;
  BandedSolver& operator=(const BandedSolver&) = delete;

  /// Minimizes the problem's cost in place (the parameter blocks' memory).
  BandedSolverSummary solve(const BandedSolverOptions& options);

  int bandColumns() const;
  int borderColumns() const;
  int bandwidth() const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace fusion
