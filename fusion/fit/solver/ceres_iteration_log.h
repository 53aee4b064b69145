// Internal: Ceres' per-iteration summary as one line per iteration to a callback (the fitter's
// FitOptions::log under FitSolver::kCeres), instead of Ceres printing to standard output.
#pragma once

#include <ceres/iteration_callback.h>

#include <cstdio>
#include <functional>
#include <string>
#include <utility>

namespace dqpose::fusion::detail {

class CeresIterationLog : public ceres::IterationCallback {
 public:
  explicit CeresIterationLog(std::function<void(const std::string&)> log) : log_(std::move(log)) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "ceres: iter %3d cost %.9e cost_change %.3e |gradient| %.3e |step| %.3e tr_ratio "
                  "%.3e tr_radius %.3e "
                  "ls_iter %d %s",
                  s.iteration, s.cost, s.cost_change, s.gradient_max_norm, s.step_norm,
                  s.relative_decrease, s.trust_region_radius, s.linear_solver_iterations,
                  s.step_is_successful ? "" : "(rejected)");
    if (log_) log_(buf);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  std::function<void(const std::string&)> log_;
};

}  // namespace dqpose::fusion::detail
