// Banded LU with partial pivoting (the LAPACK dgbtrf / dgbtrs scheme) for a general n x n
// matrix with kl sub- and ku super-diagonals: the non-symmetric member of dq's banded family
// (banded_cholesky.h and banded_ldlt.h hold the symmetric ones). Used by the interpolating
// B-spline solves (dq/spline/interpolate.h), whose collocation + end-condition systems are banded
// but not symmetric.
//
// Storage: row-major band, row i holding columns i - kl .. i + ku + kl (pivoting raises U's
// bandwidth to kl + ku, which the storage holds). O(n kl (kl + ku)) to factor, O(n (2 kl + ku))
// per right-hand side to solve. Templated on the Scalar (float, double, long double, Jet).
#pragma once

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

namespace dqpose::dq {

template <typename Scalar>
class BandedLu {
 public:
  /// An n x n matrix with kl sub- and ku super-diagonals, all zero.
  BandedLu(int n, int kl, int ku)
      : n_(n),
        kl_(kl),
        ku_(ku),
        w_(2 * kl + ku + 1),
        a_(new Scalar[static_cast<std::size_t>(n) * w_]),
        piv_(static_cast<std::size_t>(n), 0) {
    setZero();
  }

  int size() const { return n_; }
  int lowerBandwidth() const { return kl_; }
  int upperBandwidth() const { return ku_; }
  void setZero() { std::fill(a_.get(), a_.get() + static_cast<std::size_t>(n_) * w_, Scalar(0)); }
  /// Entry (i, j); before factor(): -kl <= j - i <= ku.
  Scalar& at(int i, int j) {
    assert(j - i >= -kl_ && j - i <= ku_ + kl_);
    return a_[static_cast<std::size_t>(i) * w_ + static_cast<std::size_t>(j - i + kl_)];
  }
  const Scalar& at(int i, int j) const {
    return a_[static_cast<std::size_t>(i) * w_ + static_cast<std::size_t>(j - i + kl_)];
  }

  /// Factors in place (P A = L U); false if a pivot is exactly zero (singular matrix).
  bool factor() {
    using std::abs;
    for (int c = 0; c < n_; ++c) {
      const int last = std::min(n_ - 1, c + kl_);
      int p = c;
      Scalar best = abs(at(c, c));
      for (int r = c + 1; r <= last; ++r) {
        const Scalar v = abs(at(r, c));
        if (v > best) {
          best = v;
          p = r;
        }
      }
      if (!(best > Scalar(0))) return false;
      piv_[static_cast<std::size_t>(c)] = p;
      const int jmax = std::min(n_ - 1, c + ku_ + kl_);
      if (p != c) {
        for (int j = c; j <= jmax; ++j) std::swap(at(c, j), at(p, j));
      }
      const Scalar inv = Scalar(1) / at(c, c);
      for (int r = c + 1; r <= last; ++r) {
        const Scalar l = at(r, c) * inv;
        at(r, c) = l;
        if (l == Scalar(0)) continue;
        for (int j = c + 1; j <= jmax; ++j) at(r, j) -= l * at(c, j);
      }
    }
    return true;
  }

  /// Solves A x = b in place (after factor()) for nrhs right-hand sides stored row-major
  /// (b[i * nrhs + m]).
  void solve(Scalar* b, int nrhs) const {
    for (int c = 0; c < n_; ++c) {
      const int p = piv_[static_cast<std::size_t>(c)];
      if (p != c)
        for (int m = 0; m < nrhs; ++m) std::swap(b[c * nrhs + m], b[p * nrhs + m]);
      const int last = std::min(n_ - 1, c + kl_);
      for (int r = c + 1; r <= last; ++r) {
        const Scalar l = at(r, c);
        for (int m = 0; m < nrhs; ++m) b[r * nrhs + m] -= l * b[c * nrhs + m];
      }
    }
    for (int r = n_ - 1; r >= 0; --r) {
      const int jmax = std::min(n_ - 1, r + ku_ + kl_);
      const Scalar inv = Scalar(1) / at(r, r);
      for (int m = 0; m < nrhs; ++m) {
        Scalar s = b[r * nrhs + m];
        for (int j = r + 1; j <= jmax; ++j) s -= at(r, j) * b[j * nrhs + m];
        b[r * nrhs + m] = s * inv;
      }
    }
  }

 private:
  int n_, kl_, ku_;
  std::size_t w_;
  std::unique_ptr<Scalar[]> a_;  // n x w, allocated without a zeroing pass of its own
  std::vector<int> piv_;
};

}  // namespace dqpose::dq
