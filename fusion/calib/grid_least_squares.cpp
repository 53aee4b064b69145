#include "fusion/calib/grid_least_squares.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace dqpose::fusion::calib {
namespace {

constexpr double kNullEigenvalue = 1e-10;  ///< relative to the largest, after unit-diagonal scaling
constexpr double kNullComponent = 1e-3;

struct PseudoInverse {
  Eigen::MatrixXd inverse;
  std::vector<bool> undetermined;
};

/// Pseudo-inverse of a symmetric PSD matrix, scaled to unit diagonal first (see the header).
PseudoInverse pseudoInverse(const Eigen::MatrixXd& H) {
  const Eigen::Index n = H.rows();
  PseudoInverse out{Eigen::MatrixXd::Zero(n, n),
                    std::vector<bool>(static_cast<std::size_t>(n), false)};
  if (n == 0) return out;
  Eigen::VectorXd d(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    d[i] = H(i, i) > 0.0 ? 1.0 / std::sqrt(H(i, i)) : 0.0;
    if (d[i] == 0.0) out.undetermined[static_cast<std::size_t>(i)] = true;
  }
  const Eigen::MatrixXd Hs = d.asDiagonal() * H * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Hs);
  const double top = eig.eigenvalues().maxCoeff();
  Eigen::MatrixXd inv = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double lambda = eig.eigenvalues()[k];
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    if (top > 0.0 && lambda > kNullEigenvalue * top) {
      inv += v * v.transpose() / lambda;
    } else {
      for (Eigen::Index i = 0; i < n; ++i)
        if (std::abs(v[i]) > kNullComponent) out.undetermined[static_cast<std::size_t>(i)] = true;
    }
  }
  out.inverse = d.asDiagonal() * inv * d.asDiagonal();
  return out;
}

std::vector<Eigen::Index> freeIndices(const std::vector<bool>& free) {
  std::vector<Eigen::Index> idx;
  for (std::size_t i = 0; i < free.size(); ++i)
    if (free[i]) idx.push_back(static_cast<Eigen::Index>(i));
  return idx;
}

}  // namespace

GridNormalEquations::GridNormalEquations(std::size_t grid_size, int num_params)
    : H_(Eigen::MatrixXd::Zero(num_params, num_params)),
      g_(Eigen::VectorXd::Zero(num_params)),
      score_(grid_size),
      present_(grid_size, 0),
      p_(num_params) {}

void GridNormalEquations::add(std::size_t j, const Eigen::Vector3d& r,
                              const Eigen::Matrix<double, 3, Eigen::Dynamic>& J) {
  H_.noalias() += J.transpose() * J;
  score_[j] = J.transpose() * r;
  g_ += score_[j];
  present_[j] = 1;
  sse_ += r.squaredNorm();
  ++rows_;
}

double GridNormalEquations::rms() const {
  return rows_ == 0 ? 0.0 : std::sqrt(sse_ / (3.0 * static_cast<double>(rows_)));
}

Eigen::VectorXd GridNormalEquations::step(const std::vector<bool>& free) const {
  const std::vector<Eigen::Index> idx = freeIndices(free);
  const auto nf = static_cast<Eigen::Index>(idx.size());
  Eigen::MatrixXd Hf(nf, nf);
  Eigen::VectorXd gf(nf);
  for (Eigen::Index a = 0; a < nf; ++a) {
    gf[a] = g_[idx[static_cast<std::size_t>(a)]];
    for (Eigen::Index b = 0; b < nf; ++b)
      Hf(a, b) = H_(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]);
  }
  const Eigen::VectorXd df = -pseudoInverse(Hf).inverse * gf;
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(p_);
  for (Eigen::Index a = 0; a < nf; ++a) dx[idx[static_cast<std::size_t>(a)]] = df[a];
  return dx;
}

Eigen::MatrixXd GridNormalEquations::covariance(const std::vector<bool>& free,
                                                int bandwidth) const {
  const std::vector<Eigen::Index> idx = freeIndices(free);
  const auto nf = static_cast<Eigen::Index>(idx.size());
  Eigen::MatrixXd Hf(nf, nf);
  for (Eigen::Index a = 0; a < nf; ++a)
    for (Eigen::Index b = 0; b < nf; ++b)
      Hf(a, b) = H_(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]);
  const PseudoInverse pinv = pseudoInverse(Hf);
  // Scores as columns (zero where a row is missing), so each lag's sum is one matrix product.
  const auto n = static_cast<Eigen::Index>(present_.size());
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nf, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!present_[static_cast<std::size_t>(j)]) continue;
    for (Eigen::Index a = 0; a < nf; ++a)
      M(a, j) = score_[static_cast<std::size_t>(j)][idx[static_cast<std::size_t>(a)]];
  }
  Eigen::MatrixXd S = M * M.transpose();
  for (int l = 1; l <= bandwidth && l < n; ++l) {
    const double w = 1.0 - static_cast<double>(l) / static_cast<double>(bandwidth + 1);
    const Eigen::MatrixXd c = M.leftCols(n - l) * M.rightCols(n - l).transpose();
    S += w * (c + c.transpose());
  }
  const Eigen::MatrixXd cf = pinv.inverse * S * pinv.inverse;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(p_, p_);
  for (Eigen::Index a = 0; a < nf; ++a) {
    for (Eigen::Index b = 0; b < nf; ++b)
      cov(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]) = cf(a, b);
    if (pinv.undetermined[static_cast<std::size_t>(a)])
      cov(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(a)]) =
          std::numeric_limits<double>::infinity();
  }
  return cov;
}

}  // namespace dqpose::fusion::calib
