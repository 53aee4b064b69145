// The command-line names of the interpolation methods and couplings as the contract fixes them
// (../shared/DESIGN.md, "The dqpose command line"; the binary's own table is in
// tools/cli_options.cpp): test labels, and the --method / --coupling arguments of the CLI tests.
#pragma once

#include "dq/pose_interpolator.h"

namespace dqpose::test {

inline const char* methodName(dq::InterpolationMethod method) {
  switch (method) {
    case dq::InterpolationMethod::kNlerp:
      return "nlerp";
    case dq::InterpolationMethod::kSlerp:
      return "slerp";
    case dq::InterpolationMethod::kSclerp:
      return "sclerp";
    case dq::InterpolationMethod::kDlb:
      return "dlb";
    case dq::InterpolationMethod::kSquad:
      return "squad";
    case dq::InterpolationMethod::kBezier:
      return "bezier";
    case dq::InterpolationMethod::kBSpline:
      return "bspline";
  }
  return "?";
}

inline const char* couplingName(dq::PoseCoupling coupling) {
  return coupling == dq::PoseCoupling::kSplit ? "split" : "dq";
}

}  // namespace dqpose::test
