// LDL^T factorization of a symmetric band or envelope matrix (dq/linalg/band_profile.h), in
// place, with solves and the selected inverse: the entries of A^-1 inside A's profile (the
// marginal variances and band covariances of a Gaussian with information matrix A, or the
// leverages of a smoother), in O(n w^2). The member of dq's banded family for matrices that
// may be semidefinite (banded_cholesky.h needs positive definite ones, banded_lu.h takes any).
//
// Factor, column by column (L unit lower triangular, stored in place of A's strict lower
// triangle, D on the diagonal):
//   D_j  = A_jj - sum_{k < j} L_jk^2 D_k,
//   L_ij = (A_ij - sum_{k = max(first(i), first(j))}^{j-1} L_ik L_jk D_k) / D_j   (rows i > j in
//   the profile).
// Selected inverse Z = A^-1 (Takahashi, Fagan & Chin 1973), backwards over i: for rows j > i in
// column i's pattern, Z_ji = -sum_{k > i} Z_jk L_ki, and Z_ii = 1/D_i - sum_{k > i} Z_ki L_ki;
// every Z_jk it needs lies inside the profile. On a band this is the arithmetic, in the same order,
// of fusion/fit/solver/noise_estimation's former BandedSpd, which is now an interface over this
// class.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "dq/linalg/band_profile.h"

namespace dqpose::dq {

/// A, filled through matrix() (InPlaceBandFactorization), becomes L (strictly lower) with D on
/// the diagonal in factor() / factorRegularized().
template <typename Scalar>
class BandedLdlt : public InPlaceBandFactorization<Scalar> {
 public:
  using InPlaceBandFactorization<Scalar>::InPlaceBandFactorization;

  const Scalar& pivot(int j) const { return a_(j, j); }
  const Scalar& lower(int i, int j) const { return a_(i, j); }

  /// L D L^T = A in place; false if a pivot is zero or not finite (A singular to working
  /// precision). Indefinite A is fine.
  bool factor() { return factorWithFloor(Scalar(0), false); }

  /// L D L^T of a positive semidefinite A whose pivots below ridge * max_i A_ii (and below
  /// max(1e-300, the smallest normal Scalar)) are raised to that floor: a rank-deficient
  /// normal-equation surrogate (e.g. a control point no measurement touches) becomes a
  /// well-defined nearby SPD matrix. Never fails.
  void factorRegularized(const Scalar& ridge) {
    const BandProfile& p = a_.profile();
    Scalar max_diag(0);
    for (int i = 0; i < p.size(); ++i) max_diag = std::max(max_diag, a_(i, i));
    const Scalar tiny = std::max(Scalar(1e-300), std::numeric_limits<Scalar>::min());
    factorWithFloor(std::max(ridge * max_diag, tiny), true);
  }

  /// x <- A^-1 x after factoring.
  void solve(Scalar* x) const {
    const BandProfile& p = a_.profile();
    for (int i = 0; i < p.size(); ++i) {
      Scalar s = x[i];
      for (int k = p.first(i); k < i; ++k) s -= a_(i, k) * x[k];
      x[i] = s;
    }
    for (int i = 0; i < p.size(); ++i) x[i] /= a_(i, i);
    for (int i = p.size() - 1; i >= 0; --i) {
      Scalar s = x[i];
      p.forEachBelow(i, [&](int k) { s -= a_(k, i) * x[k]; });
      x[i] = s;
    }
  }

  /// The entries of A^-1 inside the profile (file comment), after factoring.
  SymmetricBandMatrix<Scalar> selectedInverse() const {
    const BandProfile& p = a_.profile();
    SymmetricBandMatrix<Scalar> z(p);
    for (int i = p.size() - 1; i >= 0; --i) {
      p.forEachBelowReversed(i, [&](int j) {
        Scalar v(0);
        p.forEachBelow(i, [&](int k) { v -= (j >= k ? z(j, k) : z(k, j)) * a_(k, i); });
        z(j, i) = v;
      });
      Scalar v = Scalar(1) / a_(i, i);
      p.forEachBelow(i, [&](int k) { v -= z(k, i) * a_(k, i); });
      z(i, i) = v;
    }
    return z;
  }

 private:
  bool factorWithFloor(const Scalar& floor, bool raise) {
    using std::isfinite;
    const BandProfile& p = a_.profile();
    for (int j = 0; j < p.size(); ++j) {
      const int k0 = p.first(j);
      Scalar d = a_(j, j);
      for (int k = k0; k < j; ++k) d -= a_(j, k) * a_(j, k) * a_(k, k);
      if (raise) {
        if (!(d > floor)) d = floor;
      } else if (d == Scalar(0) || !isfinite(d)) {
        return false;
      }
      a_(j, j) = d;
      p.forEachBelow(j, [&](int i) {
        Scalar v = a_(i, j);
        for (int k = std::max(k0, p.first(i)); k < j; ++k) v -= a_(i, k) * a_(j, k) * a_(k, k);
        a_(i, j) = v / d;
      });
    }
    return true;
  }

  using InPlaceBandFactorization<Scalar>::a_;
};

}  // namespace dqpose::dq
