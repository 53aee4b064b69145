// Envelope Cholesky (envelope_cholesky.h).
#include "fusion/fit/solver/envelope_cholesky.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fusion {
namespace {

/// sum_k a[k] b[k], four partial sums (the envelope's inner loop).
inline double dot(const double* a, const double* b, int n) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    s0 += a[k] * b[k];
    s1 += a[k + 1] * b[k + 1];
    s2 += a[k + 2] * b[k + 2];
    s3 += a[k + 3] * b[k + 3];
  }
  for (; k < n; ++k) s0 += a[k] * b[k];
  return (s0 + s1) + (s2 + s3);
}

}  // namespace

EnvelopeMatrix::EnvelopeMatrix(std::vector<int> first_column) : first_(std::move(first_column)) {
  offset_.resize(first_.size() + 1);
  std::size_t total = 0;
  for (std::size_t i = 0; i < first_.size(); ++i) {
    const int f = first_[i];
    if (f < 0 || f > static_cast<int>(i))
      throw std::invalid_argument("EnvelopeMatrix: row " + std::to_string(i) + " starts at column " + std::to_string(f));
    offset_[i] = total;
    total += i - static_cast<std::size_t>(f) + 1;
  }
  offset_[first_.size()] = total;
  values_.assign(total, 0.0);
}

void EnvelopeMatrix::setZero() { std::fill(values_.begin(), values_.end(), 0.0); }

bool EnvelopeMatrix::factor() {
  const int n = size();
  for (int i = 0; i < n; ++i) {
    double* ri = row(i);
    const int fi = first_[static_cast<std::size_t>(i)];
    for (int j = fi; j < i; ++j) {
      const double* rj = row(j);
      const int fj = first_[static_cast<std::size_t>(j)];
      const int k0 = std::max(fi, fj);
      const double s = ri[j - fi] - dot(ri + (k0 - fi), rj + (k0 - fj), j - k0);
      ri[j - fi] = s / rj[j - fj];
    }
    const double d = ri[i - fi] - dot(ri, ri, i - fi);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    ri[i - fi] = std::sqrt(d);
  }
  return true;
}

void EnvelopeMatrix::solveLower(double* x) const {
  const int n = size();
  for (int i = 0; i < n; ++i) {
    const double* ri = row(i);
    const int fi = first_[static_cast<std::size_t>(i)];
    x[i] = (x[i] - dot(ri, x + fi, i - fi)) / ri[i - fi];
  }
}

void EnvelopeMatrix::solveUpper(double* x) const {
  // Column sweep over the rows of L (= the columns of L^T).
  for (int i = size() - 1; i >= 0; --i) {
    const double* ri = row(i);
    const int fi = first_[static_cast<std::size_t>(i)];
    const double xi = x[i] / ri[i - fi];
    x[i] = xi;
    for (int j = fi; j < i; ++j) x[j] -= ri[j - fi] * xi;
  }
}

}  // namespace fusion
