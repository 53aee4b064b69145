// Helpers for the residual tests of the fitter: evaluate a ceres::CostFunction on plain
// vectors, and check its analytic Jacobians against central differences (test::centralDiff)
//  - quaternion blocks [x y z w] in the TANGENT space of RightQuaternionManifold: J_a P(q)
//    against d r(q exp(delta)) / d delta at 0 (what Ceres uses), and in the AMBIENT space against
//    a reference functor that normalizes its input (J_a must also annihilate the radial
//    direction q: J_a q = 0);
//  - Euclidean blocks directly.
// Control-point scenarios: ordinary, identity, tiny (1e-8) and near-pi rotations.
#pragma once

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "dq/quaternion.h"
#include "dq/spline/basis.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "support/numdiff.h"
#include "support/quat_testing.h"

namespace dqpose::test {

using Params = std::vector<std::vector<double>>;

struct Evaluation {
  Eigen::VectorXd r;
  std::vector<Eigen::MatrixXd> J;  // per block, residuals x block size
};

inline std::vector<const double*> pointers(const Params& p) {
  std::vector<const double*> out;
  for (const auto& b : p) out.push_back(b.data());
  return out;
}

inline Evaluation evaluate(const ceres::CostFunction& c, const Params& p, bool jacobians = true) {
  const int m = c.num_residuals();
  Evaluation e;
  e.r.resize(m);
  std::vector<std::vector<double>> storage;
  std::vector<double*> jp;
  for (std::size_t b = 0; b < p.size(); ++b) {
    storage.emplace_back(static_cast<std::size_t>(m) * p[b].size(), std::nan(""));
    jp.push_back(storage.back().data());
  }
  const std::vector<const double*> ptr = pointers(p);
  EXPECT_TRUE(c.Evaluate(ptr.data(), e.r.data(), jacobians ? jp.data() : nullptr));
  if (jacobians) {
    for (std::size_t b = 0; b < p.size(); ++b) {
      const int n = static_cast<int>(p[b].size());
      e.J.push_back(
          Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              storage[b].data(), m, n));
    }
  }
  return e;
}

inline Eigen::Vector4d xyzw(const Eigen::Quaterniond& q) { return q.coeffs(); }
inline Eigen::Quaterniond quatOf(const std::vector<double>& b) {
  return dq::quatFromXyzw(b[0], b[1], b[2], b[3]);
}
inline std::vector<double> block(const Eigen::Quaterniond& q) {
  return {q.x(), q.y(), q.z(), q.w()};
}
inline std::vector<double> block(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// test::relativeError after removing the central-difference roundoff floor, ~10 eps |r| / h
/// (h = 1e-6): residuals of 1e4 (fast near-pi rotations through a lever arm, whitened) leave
/// ~1e-6 of noise in a numeric derivative whose true value is 0.
inline double jacobianError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric,
                            double residual_scale) {
  const double roundoff = 10.0 * 2.2e-16 * std::max(1.0, residual_scale) / 1e-6;
  const double diff = (analytic - numeric).cwiseAbs().maxCoeff();
  return std::max(0.0, diff - roundoff) / std::max(1.0, numeric.cwiseAbs().maxCoeff());
}

/// Checks every block's Jacobian of `cost` at p (is_quat[b]: a quaternion block), and, if
/// `functor` is given (r = functor(p)), the residual against it and the ambient Jacobians.
/// tol: bound on jacobianError (relative error above the roundoff floor).
inline void checkJacobians(const ceres::CostFunction& cost, const Params& p,
                           const std::vector<bool>& is_quat,
                           const std::function<Eigen::VectorXd(const Params&)>& functor, double tol,
                           const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(cost.parameter_block_sizes().size(), p.size());
  for (std::size_t b = 0; b < p.size(); ++b)
    ASSERT_EQ(cost.parameter_block_sizes()[b], static_cast<int>(p[b].size()));
  const Evaluation e = evaluate(cost, p);
  ASSERT_TRUE(e.r.allFinite()) << e.r.transpose();
  // Residual only (jacobians == nullptr) gives the same residual.
  EXPECT_EQ(evaluate(cost, p, false).r, e.r);
  auto residual = [&](const Params& q) { return evaluate(cost, q, false).r; };
  const double r_scale = e.r.cwiseAbs().maxCoeff();
  for (std::size_t b = 0; b < p.size(); ++b) {
    SCOPED_TRACE("block " + std::to_string(b));
    ASSERT_TRUE(e.J[b].allFinite()) << e.J[b];
    if (is_quat[b]) {
      const Eigen::Quaterniond q = quatOf(p[b]);
      auto f = [&](const Eigen::VectorXd& d) {
        Params x = p;
        x[b] = block(Eigen::Quaterniond(q * dq::quatExp(Eigen::Vector3d(d))));
        return residual(x);
      };
      const Eigen::MatrixXd num = test::centralDiff(f, Eigen::VectorXd::Zero(3));
      const Eigen::Matrix<double, 4, 3> P =
          fusion::RightQuaternionManifold::plusJacobian(p[b].data());
      const Eigen::MatrixXd tangent = e.J[b] * P;
      EXPECT_LT(jacobianError(tangent, num, r_scale), tol) << "tangent\nanalytic\n"
                                                           << tangent << "\nnumeric\n"
                                                           << num;
      // The radial direction changes nothing.
      EXPECT_LT((e.J[b] * xyzw(q)).cwiseAbs().maxCoeff(),
                1e-12 * std::max(1.0, e.J[b].cwiseAbs().maxCoeff()));
    } else {
      auto f = [&](const Eigen::VectorXd& v) {
        Params x = p;
        x[b].assign(v.data(), v.data() + v.size());
        return residual(x);
      };
      const Eigen::VectorXd x0 =
          Eigen::Map<const Eigen::VectorXd>(p[b].data(), static_cast<Eigen::Index>(p[b].size()));
      const Eigen::MatrixXd num = test::centralDiff(f, x0);
      EXPECT_LT(jacobianError(e.J[b], num, r_scale), tol) << "analytic\n"
                                                          << e.J[b] << "\nnumeric\n"
                                                          << num;
    }
    if (functor) {
      const Eigen::VectorXd x0 =
          Eigen::Map<const Eigen::VectorXd>(p[b].data(), static_cast<Eigen::Index>(p[b].size()));
      auto g = [&](const Eigen::VectorXd& v) {
        Params x = p;
        x[b].assign(v.data(), v.data() + v.size());
        return functor(x);
      };
      const Eigen::MatrixXd num = test::centralDiff(g, x0);
      EXPECT_LT(jacobianError(e.J[b], num, r_scale), tol) << "ambient vs functor\nanalytic\n"
                                                          << e.J[b] << "\nnumeric\n"
                                                          << num;
    }
  }
  if (functor) {
    const Eigen::VectorXd rf = functor(p);
    EXPECT_LT((rf - e.r).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, e.r.cwiseAbs().maxCoeff()))
        << rf.transpose() << "\nvs\n"
        << e.r.transpose();
  }
}

/// Calls a templated functor (T = double) on Params.
template <typename F>
Eigen::VectorXd callFunctor(const F& f, const Params& p, int m) {
  Eigen::VectorXd r(m);
  const std::vector<const double*> ptr = pointers(p);
  EXPECT_TRUE(f(ptr.data(), r.data()));
  return r;
}

/// A control-point configuration: first rotation, increment angle, residual angle.
struct Scenario {
  std::string name;
  double base_angle;       ///< angle of the first control point
  double increment_angle;  ///< angle between consecutive control points (random axes)
  double residual_angle;   ///< angle of the measurement error (pose residuals)
};

inline std::vector<Scenario> scenarios() {
  return {{"ordinary", 1.3, 0.3, 0.2},
          {"identity", 0.0, 0.0, 0.0},
          {"tiny", 1e-8, 1e-8, 1e-8},
          {"near pi", M_PI - 1e-9, 3.0, M_PI - 1e-4}};
}

/// K rotation control points of a scenario (random axes) as blocks [x y z w].
template <int K>
Params rotationBlocks(const Scenario& s, std::mt19937_64& rng) {
  Params out;
  Eigen::Quaterniond q = dq::quatExp(Eigen::Vector3d(s.base_angle * test::randomUnit(rng)));
  for (int i = 0; i < K; ++i) {
    out.push_back(block(q));
    q = (q * dq::quatExp(Eigen::Vector3d(s.increment_angle * test::randomUnit(rng)))).normalized();
  }
  return out;
}

/// K position control points (random, metres).
template <int K>
Params positionBlocks(std::mt19937_64& rng, double scale = 0.3) {
  std::normal_distribution<double> n(0.0, scale);
  Params out;
  for (int i = 0; i < K; ++i) out.push_back({n(rng), n(rng), n(rng)});
  return out;
}

/// The normalized segment times tested: both ends and an interior point.
inline std::vector<double> segmentTimes() { return {0.0, 0.37, 1.0}; }
inline constexpr double kInvDt = 20.0;  // knot spacing 50 ms

/// Orders 3 .. 6 for typed tests.
using Orders = ::testing::Types<std::integral_constant<int, 3>, std::integral_constant<int, 4>,
                                std::integral_constant<int, 5>, std::integral_constant<int, 6>>;

inline Params concat(Params a, const Params& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace dqpose::test
