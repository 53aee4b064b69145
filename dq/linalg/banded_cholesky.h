// Cholesky factorization A = L L^T of a symmetric positive definite band or envelope matrix
// (dq/linalg/band_profile.h), in place, and the triangular solves: the SPD member of dq's
// banded family (banded_lu.h: general band; banded_ldlt.h: LDL^T with the selected inverse).
// The continuous-time fitter's envelope Levenberg-Marquardt (fusion/fit/solver/banded_solver)
// factors its normal matrix with it.
//
// Row-oriented (Jennings 1966; George & Liu, "Computer Solution of Large Sparse Positive
// Definite Systems", 1981, ch. 4): for every row i and column j = first(i) .. i,
//   L_ij = (A_ij - sum_{k = max(first(i), first(j))}^{j-1} L_ik L_jk) / L_jj,
//   L_ii = sqrt(A_ii - sum_{k = first(i)}^{i-1} L_ik^2),
// each sum a dot product of two contiguous stored row pieces (four partial sums). Fill stays
// inside each row's profile, so L overwrites A. The work is O(n w^2) for a band of
// half-bandwidth w and the sum over stored entries (i, j) of the overlap of rows i and j for an
// envelope: linear in n for the fitter's order (control points in time, each bias knot after
// the last control point it touches, the few global parameters last as full rows).
#pragma once

#include <algorithm>
#include <cmath>

#include "dq/linalg/band_profile.h"

namespace dqpose::dq {

namespace detail {
/// sum_k a[k] b[k] with four partial sums ((s0 + s1) + (s2 + s3)): the envelope's inner loop.
template <typename Scalar>
Scalar bandDot(const Scalar* a, const Scalar* b, int n) {
  Scalar s0(0), s1(0), s2(0), s3(0);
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
}  // namespace detail

/// A, filled through matrix() (InPlaceBandFactorization), becomes L (lower triangle, diagonal
/// included) in factor().
template <typename Scalar>
class BandedCholesky : public InPlaceBandFactorization<Scalar> {
 public:
  using InPlaceBandFactorization<Scalar>::InPlaceBandFactorization;

  /// L_ij after factor() (i >= j inside the profile).
  const Scalar& lower(int i, int j) const { return a_(i, j); }

  /// L L^T = A in place. False (and the factor unusable) if a pivot is not positive and finite,
  /// i.e. A is not positive definite to working precision.
  bool factor() {
    using std::isfinite;
    using std::sqrt;
    const BandProfile& p = a_.profile();
    for (int i = 0; i < p.size(); ++i) {
      Scalar* ri = a_.row(i);
      const int fi = p.first(i);
      for (int j = fi; j < i; ++j) {
        const Scalar* rj = a_.row(j);
        const int fj = p.first(j);
        const int k0 = std::max(fi, fj);
        const Scalar s = ri[j - fi] - detail::bandDot(ri + (k0 - fi), rj + (k0 - fj), j - k0);
        ri[j - fi] = s / rj[j - fj];
      }
      const Scalar d = ri[i - fi] - detail::bandDot(ri, ri, i - fi);
      if (!(d > Scalar(0)) || !isfinite(d)) return false;
      ri[i - fi] = sqrt(d);
    }
    return true;
  }

  /// x <- L^-1 x (forward substitution), x of size().
  void solveLower(Scalar* x) const {
    const BandProfile& p = a_.profile();
    for (int i = 0; i < p.size(); ++i) {
      const Scalar* ri = a_.row(i);
      const int fi = p.first(i);
      x[i] = (x[i] - detail::bandDot(ri, x + fi, i - fi)) / ri[i - fi];
    }
  }
  /// x <- L^-T x (backward substitution, a column sweep over the rows of L = the columns of L^T).
  void solveUpper(Scalar* x) const {
    const BandProfile& p = a_.profile();
    for (int i = p.size() - 1; i >= 0; --i) {
      const Scalar* ri = a_.row(i);
      const int fi = p.first(i);
      const Scalar xi = x[i] / ri[i - fi];
      x[i] = xi;
      for (int j = fi; j < i; ++j) x[j] -= ri[j - fi] * xi;
    }
  }
  /// x <- A^-1 x.
  void solve(Scalar* x) const {
    solveLower(x);
    solveUpper(x);
  }

 private:
  using InPlaceBandFactorization<Scalar>::a_;
};

}  // namespace dqpose::dq
