// FitCore (fit_core.h): one solver round, banded (banded_solver.h) or ceres::Solve.
#include <ceres/solver.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "fusion/fit/core/fit_core.h"
#include "fusion/fit/solver/ceres_iteration_log.h"
#include "fusion/fit/solver/solver_failure.h"

namespace dqpose::fusion::detail::fitcore {

RoundReport FitCore::solve(int round, bool last) {
  const int max_iterations = round == 0 ? 2 * options_.max_iterations
                             : last     ? options_.max_iterations
                                        : 1;
  const bool debug = static_cast<bool>(options_.log);
  RoundReport r;
  const auto t0 = std::chrono::steady_clock::now();
  if (options_.solver == FitSolver::kBanded) {
    if (linear_solver_name_.empty()) {
      setStage("analysing the problem and allocating the normal matrix");
      ensureBanded();
      setStage("solving (round " + std::to_string(round + 1) + ")");
      linear_solver_name_ = "ENVELOPE_CHOLESKY (" + std::to_string(banded_->bandColumns()) +
                            " band columns, bandwidth " + std::to_string(banded_->bandwidth()) +
                            ", " + std::to_string(banded_->interleavedColumns()) +
                            " interleaved, " + std::to_string(banded_->borderColumns()) +
                            " border columns, " + std::to_string(banded_->envelopeEntries()) +
                            " entries)";
    }
    BandedSolverOptions bo;
    bo.max_iterations = max_iterations;
    bo.function_tolerance = options_.function_tolerance;
    bo.parameter_tolerance = options_.parameter_tolerance;
    bo.gradient_tolerance = options_.gradient_tolerance;
    bo.initial_trust_region_radius = kInitialTrustRegionRadius;
    bo.num_threads = std::max(1, options_.num_threads);
    const BandedSolverSummary s = banded_->solve(bo);
    if (debug) {
      char buf[320];
      std::snprintf(
          buf, sizeof buf,
          "banded: %d steps (%d taken), cost %.9g -> %.9g, %s; evaluation %.3f s, linear %.3f s",
          s.iterations, s.successful_steps, s.initial_cost, s.final_cost, s.message.c_str(),
          s.evaluate_seconds, s.linear_seconds);
      options_.log(buf);
    }
    if (s.failed) throw SolverFailure(s.message);
    r.iterations = s.iterations;
    r.initial_cost = s.initial_cost;
    r.final_cost = s.final_cost;
    r.termination = s.converged ? "CONVERGENCE" : "NO_CONVERGENCE";
  } else {
    solveCeres(max_iterations, debug, &r);
  }
  r.seconds = seconds(t0, std::chrono::steady_clock::now());
  if (options_.progress || debug) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "round %d: %d iterations, cost %.6g -> %.6g, %.2f s (%s)",
                  round + 1, r.iterations, r.initial_cost, r.final_cost, r.seconds,
                  r.termination.c_str());
    report(buf);
  }
  return r;
}

void FitCore::solveCeres(int max_iterations, bool debug, RoundReport* r) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // Eigen's simplicial Cholesky (AMD ordering): on this banded normal matrix it needs less CPU
  // than CHOLMOD's supernodal factorization (whose BLAS / OpenMP threads also spin).
  so.sparse_linear_algebra_library_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE) ? ceres::EIGEN_SPARSE
                                                                            : ceres::SUITE_SPARSE;
  so.initial_trust_region_radius = kInitialTrustRegionRadius;
  so.num_threads = std::max(1, options_.num_threads);
  so.max_num_iterations = max_iterations;
  so.function_tolerance = options_.function_tolerance;
  so.parameter_tolerance = options_.parameter_tolerance;
  so.gradient_tolerance = options_.gradient_tolerance;
  so.logging_type = ceres::SILENT;  // per-iteration lines go to FitOptions::log
  CeresIterationLog iteration_log(options_.log);
  if (debug) so.callbacks.push_back(&iteration_log);
  linear_solver_name_ =
      std::string("SPARSE_NORMAL_CHOLESKY/") +
      ceres::SparseLinearAlgebraLibraryTypeToString(so.sparse_linear_algebra_library_type);
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem_.get(), &summary);
  if (debug) options_.log(summary.FullReport());
  r->iterations = static_cast<int>(summary.iterations.size()) - 1;
  r->initial_cost = summary.initial_cost;
  r->final_cost = summary.final_cost;
  r->termination = ceres::TerminationTypeToString(summary.termination_type);
  if (summary.termination_type == ceres::FAILURE) throw SolverFailure(summary.message);
}

BandedSolver& FitCore::ensureBanded() {
  if (!banded_) {
    std::vector<double*> order;
    bandBlocks(&order);
    // The bias knots are interleaved after the control points of their support; the global
    // blocks form the border (banded_solver.h).
    std::vector<double*> border;
    if (setup_.imu) border = {grav_, eg_, ea_, cal_rot_, cal_lever_, cal_offset_, cal_drift_};
    banded_ = std::make_unique<BandedSolver>(*problem_, order, border);
  }
  return *banded_;
}

void FitCore::report(const char* line) const {
  if (options_.progress) {
    options_.progress(line);
  } else if (options_.log) {
    options_.log(std::string("fit: ") + line);
  }
}

}  // namespace dqpose::fusion::detail::fitcore
