// fusion::BandedSolver (banded Levenberg-Marquardt on a ceres::Problem) against ceres::Solve and
// against the dense normal equations: a nonlinear chain of rotation (manifold) and position
// blocks with border blocks, Ceres-level Cauchy loss (the corrector path), a linear problem
// (one step is exact), thread counts, band order, constant and unused blocks, failures.
#include <ceres/autodiff_cost_function.h>
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/fit/model/quaternion_manifold.h"
#include "fusion/fit/solver/banded_solver.h"
#include "support/quat_testing.h"

using namespace dqpose;

namespace {

using fusion::BandedSolver;
using fusion::BandedSolverOptions;
using fusion::BandedSolverSummary;

/// R(q) v + b - u: a rotated-vector measurement with a border bias b.
struct RotatedVector {
  Eigen::Vector3d v, u;
  template <typename T>
  bool operator()(const T* q, const T* b, T* r) const {
    const Eigen::Quaternion<T> Q = Eigen::Map<const Eigen::Quaternion<T>>(q);
    const Eigen::Matrix<T, 3, 1> x = Q * v.cast<T>();
    for (int k = 0; k < 3; ++k) r[k] = x[k] + b[k] - T(u[k]);
    return true;
  }
};

/// vec(d^-1 q_i^-1 q_j) (twice the rotation-vector error): relative rotation between neighbours.
struct RelativeRotation {
  Eigen::Quaterniond d;
  double weight;
  template <typename T>
  bool operator()(const T* qi, const T* qj, T* r) const {
    const Eigen::Quaternion<T> Qi = Eigen::Map<const Eigen::Quaternion<T>>(qi);
    const Eigen::Quaternion<T> Qj = Eigen::Map<const Eigen::Quaternion<T>>(qj);
    Eigen::Quaternion<T> e = d.cast<T>().conjugate() * Qi.conjugate() * Qj;
    const T s = e.w() < T(0) ? T(-1) : T(1);  // sign-invariant
    for (int k = 0; k < 3; ++k) r[k] = T(2.0 * weight) * s * e.vec()[k];
    return true;
  }
};

/// p_j - p_i - R(q_i) s - [c0, c1, 0]: odometry with a 2-vector border offset.
struct Odometry {
  Eigen::Vector3d s;
  template <typename T>
  bool operator()(const T* qi, const T* pi, const T* pj, const T* c, T* r) const {
    const Eigen::Quaternion<T> Qi = Eigen::Map<const Eigen::Quaternion<T>>(qi);
    const Eigen::Matrix<T, 3, 1> x = Qi * s.cast<T>();
    r[0] = pj[0] - pi[0] - x[0] - c[0];
    r[1] = pj[1] - pi[1] - x[1] - c[1];
    r[2] = pj[2] - pi[2] - x[2];
    return true;
  }
};

/// p_j - p_i - s - [c0, c1, 0]: linear odometry.
struct LinearOdometry {
  Eigen::Vector3d s;
  template <typename T>
  bool operator()(const T* pi, const T* pj, const T* c, T* r) const {
    r[0] = pj[0] - pi[0] - T(s[0]) - c[0];
    r[1] = pj[1] - pi[1] - T(s[1]) - c[1];
    r[2] = pj[2] - pi[2] - T(s[2]);
    return true;
  }
};

/// p_i - m: absolute position (linear).
struct Absolute {
  Eigen::Vector3d m;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = p[k] - T(m[k]);
    return true;
  }
};

class BandedSolverTest : public ::testing::Test {
 protected:
  static constexpr int kN = 40;

  void SetUp() override { makeData(); }

  void makeData() {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 0.01);
    q_true_.clear();
    p_true_.clear();
    for (int i = 0; i < kN; ++i) {
      q_true_.push_back(dq::quatExp(Eigen::Vector3d(0.3 * i, std::sin(0.2 * i), 0.1)));
      p_true_.push_back(Eigen::Vector3d(0.1 * i, std::cos(0.3 * i), 0.05 * i * i / kN));
    }
    // Start: noisy truth, quaternions with random signs (the solution is sign-free).
    q0_.assign(4 * kN, 0.0);
    p0_.assign(3 * kN, 0.0);
    for (int i = 0; i < kN; ++i) {
      Eigen::Quaterniond q = q_true_[i] * dq::quatExp(Eigen::Vector3d(0.2 * noise(rng) / 0.01,
                                                                      noise(rng), noise(rng)));
      if (i % 3 == 1) q = dq::negated(q);
      Eigen::Map<Eigen::Vector4d>{&q0_[4 * i]} = q.coeffs();
      Eigen::Map<Eigen::Vector3d>{&p0_[3 * i]} =
          p_true_[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * 5.0;
    }
  }

  /// Builds the problem on the given parameter memory; loss: Cauchy on the rotated-vector terms.
  void build(ceres::Problem* problem, std::vector<double>& q, std::vector<double>& p, double* b,
             double* c, bool loss, bool nonlinear = true) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> noise(0.0, 0.01);
    for (int i = 0; i < kN; ++i) {
      problem->AddParameterBlock(&q[4 * i], 4, &manifold_);
      problem->AddParameterBlock(&p[3 * i], 3);
    }
    const Eigen::Vector3d b_true(0.02, -0.01, 0.03);
    const Eigen::Vector2d c_true(0.01, -0.02);
    for (int i = 0; i < kN; ++i) {
      if (nonlinear) {
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector3d v = test::randomUnit(rng);
          Eigen::Vector3d u =
              q_true_[i] * v + b_true + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
          if (i == 7 && k == 0) u += Eigen::Vector3d(0.5, 0.5, 0.0);  // an outlier for the loss
          problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<RotatedVector, 3, 4, 3>(new RotatedVector{v, u}),
              loss ? new ceres::CauchyLoss(0.05) : nullptr, &q[4 * i], b);
        }
      }
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<Absolute, 3, 3>(
              new Absolute{p_true_[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))}),
          nullptr, &p[3 * i]);
      if (i + 1 < kN) {
        if (nonlinear) {
          const Eigen::Quaterniond d = q_true_[i].conjugate() * q_true_[i + 1] *
                                       dq::quatExp(Eigen::Vector3d(noise(rng), 0, 0));
          problem->AddResidualBlock(new ceres::AutoDiffCostFunction<RelativeRotation, 3, 4, 4>(
                                        new RelativeRotation{d, 3.0}),
                                    nullptr, &q[4 * i], &q[4 * (i + 1)]);
          const Eigen::Vector3d s =
              q_true_[i].conjugate() *
              (p_true_[i + 1] - p_true_[i] - Eigen::Vector3d(c_true.x(), c_true.y(), 0));
          problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<Odometry, 3, 4, 3, 3, 2>(new Odometry{s}), nullptr,
              &q[4 * i], &p[3 * i], &p[3 * (i + 1)], c);
        } else {
          const Eigen::Vector3d s = p_true_[i + 1] - p_true_[i] -
                                    Eigen::Vector3d(c_true.x(), c_true.y(), 0) +
                                    Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
          problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<LinearOdometry, 3, 3, 3, 2>(new LinearOdometry{s}),
              nullptr, &p[3 * i], &p[3 * (i + 1)], c);
        }
      }
    }
  }

  std::vector<double*> bandOrder(std::vector<double>& q, std::vector<double>& p) {
    std::vector<double*> order;
    for (int i = 0; i < kN; ++i) {
      order.push_back(&q[4 * i]);
      order.push_back(&p[3 * i]);
    }
    return order;
  }

  static BandedSolverOptions tight(int threads = 2) {
    BandedSolverOptions o;
    o.max_iterations = 100;
    o.function_tolerance = 1e-15;
    o.parameter_tolerance = 1e-14;
    o.gradient_tolerance = 1e-14;
    o.num_threads = threads;
    return o;
  }

  static ceres::Solver::Options ceresTight() {
    ceres::Solver::Options o;
    o.linear_solver_type = ceres::DENSE_QR;
    o.max_num_iterations = 200;
    o.function_tolerance = 1e-15;
    o.parameter_tolerance = 1e-14;
    o.gradient_tolerance = 1e-14;
    return o;
  }

  /// Largest difference of two solutions (rotations up to sign, as angles).
  static double maxDifference(const std::vector<double>& qa, const std::vector<double>& pa,
                              const std::vector<double>& qb, const std::vector<double>& pb) {
    double d = 0.0;
    for (int i = 0; i < kN; ++i) {
      const Eigen::Quaterniond a =
          dq::quatFromCoeffs(Eigen::Vector4d(Eigen::Map<const Eigen::Vector4d>(&qa[4 * i])));
      const Eigen::Quaterniond b =
          dq::quatFromCoeffs(Eigen::Vector4d(Eigen::Map<const Eigen::Vector4d>(&qb[4 * i])));
      d = std::max(d, static_cast<double>(test::angleBetween(a, b)));
      d = std::max(d, (Eigen::Map<const Eigen::Vector3d>(&pa[3 * i]) -
                       Eigen::Map<const Eigen::Vector3d>(&pb[3 * i]))
                          .norm());
    }
    return d;
  }

  /// The same problem twice on copies of the start: a for the banded solver, b for ceres::Solve.
  struct Twin {
    std::vector<double> qa, pa, qb, pb;
    double ba[3] = {0, 0, 0}, ca[2] = {0, 0}, bb[3] = {0, 0, 0}, cb[2] = {0, 0};
    std::unique_ptr<ceres::Problem> a, b;
  };
  std::unique_ptr<Twin> twin(bool loss) {
    auto t = std::make_unique<Twin>();
    t->qa = t->qb = q0_;
    t->pa = t->pb = p0_;
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    t->a = std::make_unique<ceres::Problem>(po);
    t->b = std::make_unique<ceres::Problem>(po);
    build(t->a.get(), t->qa, t->pa, t->ba, t->ca, loss);
    build(t->b.get(), t->qb, t->pb, t->bb, t->cb, loss);
    return t;
  }

  fusion::RightQuaternionManifold manifold_;
  std::vector<Eigen::Quaterniond> q_true_;
  std::vector<Eigen::Vector3d> p_true_;
  std::vector<double> q0_, p0_;
};

TEST_F(BandedSolverTest, SameMinimumAsCeresWithManifoldBorderAndLoss) {
  for (int variant = 0; variant < 4; ++variant) {
    const bool loss = variant % 2 == 1, border = variant >= 2;
    SCOPED_TRACE(std::string(loss ? "Cauchy loss" : "no loss") +
                 (border ? ", b and c as border" : ", b and c interleaved"));
    const std::unique_ptr<Twin> t = twin(loss);
    const std::vector<double*> globals =
        border ? std::vector<double*>{t->ba, t->ca} : std::vector<double*>{};
    BandedSolver solver(*t->a, bandOrder(t->qa, t->pa), globals);
    EXPECT_EQ(solver.bandColumns(), 6 * kN);
    // b and c touch every band block: interleaved after the last one, i.e. a border either way.
    EXPECT_EQ(solver.borderColumns(), border ? 5 : 0);
    EXPECT_EQ(solver.interleavedColumns(), border ? 0 : 5);
    EXPECT_EQ(solver.columns(), 6 * kN + 5);
    if (border) {
      EXPECT_EQ(solver.bandwidth(), 11);  // (q_i, p_i, q_i+1, p_i+1): 12 columns
      // Band rows: the band; b's 3 and c's 2 rows: the full width.
      std::size_t entries = 0;
      for (int r = 0; r < 6 * kN; ++r)
        entries += static_cast<std::size_t>(std::min(r, 6 + r % 6) + 1);
      for (int r = 6 * kN; r < 6 * kN + 5; ++r) entries += static_cast<std::size_t>(r + 1);
      EXPECT_EQ(solver.envelopeEntries(), entries);
    } else {
      // b's last band block is the last q: b goes between it and the last p, whose rows then
      // reach back over b's 3 columns too.
      EXPECT_EQ(solver.bandwidth(), 14);
    }
    const BandedSolverSummary s = solver.solve(tight());
    EXPECT_TRUE(s.converged) << s.message;
    EXPECT_FALSE(s.failed);
    EXPECT_LT(s.final_cost, s.initial_cost);

    ceres::Solver::Summary cs;
    ceres::Solve(ceresTight(), t->b.get(), &cs);
    ASSERT_TRUE(cs.IsSolutionUsable());
    EXPECT_NEAR(s.final_cost, cs.final_cost, 1e-10 * cs.final_cost);
    EXPECT_LT(maxDifference(t->qa, t->pa, t->qb, t->pb), 1e-7);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(t->ba[k], t->bb[k], 1e-7);
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(t->ca[k], t->cb[k], 1e-7);
    // the quaternions stay unit
    for (int i = 0; i < kN; ++i)
      EXPECT_NEAR(Eigen::Map<Eigen::Vector4d>(&t->qa[4 * i]).norm(), 1.0, 1e-14);
  }
}

TEST_F(BandedSolverTest, LinearProblemIsSolvedExactlyByTheFirstStep) {
  std::vector<double> q = q0_, p = p0_;
  double b[3] = {0, 0, 0}, c[2] = {0.3, -0.2};
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  build(&problem, q, p, b, c, false, /*nonlinear=*/false);
  // Dense reference: x* = x0 - (J^T J)^-1 J^T r over the position blocks and c.
  double cost0 = 0.0;
  std::vector<double> r;
  ceres::CRSMatrix crs;
  std::vector<double*> params;
  for (int i = 0; i < kN; ++i) params.push_back(&p[3 * i]);
  params.push_back(c);
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = params;
  ASSERT_TRUE(problem.Evaluate(eo, &cost0, &r, nullptr, &crs));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row)
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) J(row, crs.cols[k]) = crs.values[k];
  const Eigen::VectorXd rv =
      Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
  const Eigen::VectorXd dx = -(J.transpose() * J).ldlt().solve(J.transpose() * rv);
  std::vector<double> expect_p(p);
  for (int i = 0; i < 3 * kN; ++i) expect_p[i] += dx[i];
  const double expect_c0 = c[0] + dx[3 * kN], expect_c1 = c[1] + dx[3 * kN + 1];

  std::vector<double*> order;
  for (int i = 0; i < kN; ++i) order.push_back(&p[3 * i]);  // the q blocks are unused
  BandedSolver solver(problem, order);
  EXPECT_EQ(solver.bandwidth(), 5);
  BandedSolverOptions o = tight();
  o.initial_trust_region_radius = 1e16;  // Gauss-Newton
  o.max_iterations = 1;
  const BandedSolverSummary s = solver.solve(o);
  EXPECT_EQ(s.successful_steps, 1);
  for (int i = 0; i < 3 * kN; ++i) EXPECT_NEAR(p[i], expect_p[i], 1e-12) << i;
  EXPECT_NEAR(c[0], expect_c0, 1e-12);
  EXPECT_NEAR(c[1], expect_c1, 1e-12);
  // parameter blocks without residuals are left alone exactly
  for (int i = 0; i < 4 * kN; ++i) EXPECT_EQ(q[i], q0_[i]);
}

TEST_F(BandedSolverTest, ThreadCountAndBandOrderDoNotChangeTheSolution) {
  std::vector<double> qr, pr;
  {
    qr = q0_, pr = p0_;
    double b[3] = {0, 0, 0}, c[2] = {0, 0};
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    build(&problem, qr, pr, b, c, true);
    BandedSolver solver(problem, bandOrder(qr, pr));
    ASSERT_TRUE(solver.solve(tight(1)).converged);
  }
  for (int variant = 0; variant < 3; ++variant) {
    SCOPED_TRACE(variant);
    std::vector<double> q = q0_, p = p0_;
    double b[3] = {0, 0, 0}, c[2] = {0, 0};
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    build(&problem, q, p, b, c, true);
    std::vector<double*> order = bandOrder(q, p);
    if (variant == 2) std::reverse(order.begin(), order.end());
    BandedSolver solver(problem, order);
    const BandedSolverSummary s = solver.solve(tight(variant == 0 ? 2 : 3));
    EXPECT_TRUE(s.converged) << s.message;
    EXPECT_LT(maxDifference(q, p, qr, pr), 1e-9);
  }
}

TEST_F(BandedSolverTest, ConstantBlocksStayAndMatchCeres) {
  const std::unique_ptr<Twin> t = twin(false);
  t->a->SetParameterBlockConstant(&t->qa[4 * 5]);
  t->a->SetParameterBlockConstant(t->ca);
  t->b->SetParameterBlockConstant(&t->qb[4 * 5]);
  t->b->SetParameterBlockConstant(t->cb);
  BandedSolver solver(*t->a, bandOrder(t->qa, t->pa));
  EXPECT_EQ(solver.bandColumns(), 6 * kN - 3);
  EXPECT_EQ(solver.interleavedColumns(), 3);
  EXPECT_EQ(solver.borderColumns(), 0);
  EXPECT_TRUE(solver.solve(tight()).converged);
  ceres::Solver::Summary cs;
  ceres::Solve(ceresTight(), t->b.get(), &cs);
  EXPECT_LT(maxDifference(t->qa, t->pa, t->qb, t->pb), 1e-7);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(t->qa[4 * 5 + k], q0_[4 * 5 + k]);
  EXPECT_EQ(t->ca[0], 0.0);
  EXPECT_EQ(t->ca[1], 0.0);
}

struct Failing : ceres::SizedCostFunction<1, 3> {
  bool Evaluate(double const* const*, double*, double**) const override { return false; }
};

TEST_F(BandedSolverTest, FailingEvaluationAndBadBandOrder) {
  std::vector<double> p = p0_;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  Failing failing;
  problem.AddResidualBlock(&failing, nullptr, &p[0]);
  BandedSolver solver(problem, {&p[0]});
  const BandedSolverSummary s = solver.solve(tight());
  EXPECT_TRUE(s.failed);
  EXPECT_FALSE(s.converged);
  EXPECT_EQ(p, p0_);

  double other[3] = {0, 0, 0};
  EXPECT_THROW(BandedSolver(problem, {other}), std::invalid_argument);         // not in the problem
  EXPECT_THROW(BandedSolver(problem, {&p[0], &p[0]}), std::invalid_argument);  // twice
}

}  // namespace
