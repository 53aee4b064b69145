// Cholesky factorization A = L L^T of a symmetric positive definite band or envelope matrix
// (dq/linalg/band_profile.h), in place, and the triangular solves: the SPD member of dq's
// banded family (banded_lu.h: general band; banded_ldlt.h: LDL^T with the selected inverse).
//
// Row-oriented (Jennings' envelope scheme): for every row i and column j = first(i) .. i,
//   L_ij = (A_ij - sum_{k = max(first(i), first(j))}^{j-1} L_ik L_jk) / L_jj,
//   L_ii = sqrt(A_ii - sum_{k = first(i)}^{i-1} L_ik^2),
// so the work is O(n w^2) for a band of half-bandwidth w and O(sum of squared row lengths) for an
// envelope. On a band this is the arithmetic, in the same order, of fusion/fit/solver/banded_solver's band
// factorization and its forward / backward substitutions (which can move onto this class with
// identical results); a dense border coupled to the band (B, C of [A B; B^T C]) is eliminated by
// the caller with solveLower on B's columns and a dense Cholesky of C - Y^T Y.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

#include "dq/linalg/band_profile.h"

namespace dq {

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
      const int fi = p.first(i);
      for (int j = fi; j <= i; ++j) {
        Scalar s = a_(i, j);
        for (int k = std::max(fi, p.first(j)); k < j; ++k) s -= a_(i, k) * a_(j, k);
        if (j < i) {
          a_(i, j) = s / a_(j, j);
        } else {
          if (!(s > Scalar(0)) || !isfinite(s)) return false;
          a_(i, i) = sqrt(s);
        }
      }
    }
    return true;
  }

  /// x <- L^-1 x (forward substitution), x of size().
  void solveLower(Scalar* x) const {
    const BandProfile& p = a_.profile();
    for (int i = 0; i < p.size(); ++i) {
      Scalar s = x[i];
      for (int k = p.first(i); k < i; ++k) s -= a_(i, k) * x[k];
      x[i] = s / a_(i, i);
    }
  }
  /// x <- L^-T x (backward substitution).
  void solveUpper(Scalar* x) const {
    const BandProfile& p = a_.profile();
    for (int i = p.size() - 1; i >= 0; --i) {
      Scalar s = x[i];
      p.forEachBelow(i, [&](int k) { s -= a_(k, i) * x[k]; });
      x[i] = s / a_(i, i);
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

}  // namespace dq
