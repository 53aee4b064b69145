// Internal: how the fitter's solve (banded or Ceres) reports that it could not proceed, from
// deep inside the rounds loop up to fitTrajectory, which turns it into FitResult::status =
// FitStatus::kSolverFailed (fusion/fit/fit.h). Never escapes the library.
#pragma once

#include <stdexcept>
#include <string>

namespace dqpose::fusion::detail {

class SolverFailure : public std::runtime_error {
 public:
  explicit SolverFailure(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace dqpose::fusion::detail
