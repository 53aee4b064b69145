// Storage of the symmetric members of dq's banded family (banded_cholesky.h, banded_ldlt.h):
// the lower triangle of a symmetric n x n matrix kept row by row, row i holding the columns
// first(i) .. i. A band of half-bandwidth w is first(i) = max(0, i - w); a variable profile
// ("envelope", "skyline") may give single rows a longer reach, e.g. a bias parameter ordered
// right after the last spline control point it couples to, whose row reaches back to the first
// one. LL^T and LDL^T factors of a matrix fill only inside its profile (every k between
// max(first(i), first(j)) and j is stored in both rows i and j), so the factorizations work in
// place, in O(sum_i (i - first(i))^2) time.
//
// A band is stored with a fixed row stride w + 1, entry (i, j) at i (w + 1) + (j - i + w) (the
// layout of fusion/fit/solver/banded_solver's band), an envelope row after row without padding.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <stdexcept>
#include <utility>
#include <vector>

namespace dq {

/// The row profile (first stored column per row) of a symmetric matrix's lower triangle.
class BandProfile {
 public:
  BandProfile() = default;

  /// n x n with half-bandwidth w: A_ij = 0 for |i - j| > w.
  static BandProfile band(int n, int w) {
    if (n < 0 || w < 0) throw std::invalid_argument("BandProfile::band: n and w must be >= 0");
    BandProfile p;
    p.n_ = n;
    p.w_ = w;
    p.band_ = true;
    p.first_.resize(static_cast<std::size_t>(n));
    p.base_.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      p.first_[static_cast<std::size_t>(i)] = std::max(0, i - w);
      p.base_[static_cast<std::size_t>(i)] =
          static_cast<std::ptrdiff_t>(i) * (w + 1) + static_cast<std::ptrdiff_t>(w - i);
    }
    p.storage_ = static_cast<std::size_t>(n) * static_cast<std::size_t>(w + 1);
    return p;
  }

  /// Row i holds columns first[i] .. i (0 <= first[i] <= i; any pattern).
  static BandProfile envelope(std::vector<int> first) {
    BandProfile p;
    p.n_ = static_cast<int>(first.size());
    p.band_ = false;
    p.first_ = std::move(first);
    p.base_.resize(p.first_.size());
    std::ptrdiff_t offset = 0;
    std::vector<std::size_t> below(p.first_.size() + 1, 0);  // entries below the diagonal per column
    for (int i = 0; i < p.n_; ++i) {
      const int f = p.first_[static_cast<std::size_t>(i)];
      if (f < 0 || f > i) throw std::invalid_argument("BandProfile::envelope: need 0 <= first[i] <= i");
      p.w_ = std::max(p.w_, i - f);
      p.base_[static_cast<std::size_t>(i)] = offset - f;
      offset += i - f + 1;
      for (int j = f; j < i; ++j) ++below[static_cast<std::size_t>(j) + 1];
    }
    p.storage_ = static_cast<std::size_t>(offset);
    // Column index: the rows k > j with first(k) <= j, ascending, for every column j.
    for (std::size_t j = 1; j < below.size(); ++j) below[j] += below[j - 1];
    p.column_start_ = below;
    p.column_rows_.resize(below.back());
    std::vector<std::size_t> fill(below.begin(), below.end() - 1);
    for (int i = 0; i < p.n_; ++i)
      for (int j = p.first_[static_cast<std::size_t>(i)]; j < i; ++j) p.column_rows_[fill[static_cast<std::size_t>(j)]++] = i;
    return p;
  }

  int size() const { return n_; }
  /// The widest row: max_i (i - first(i)) (the half-bandwidth of a band).
  int bandwidth() const { return w_; }
  bool isBand() const { return band_; }
  /// First stored column of row i.
  int first(int i) const { return first_[static_cast<std::size_t>(i)]; }
  /// Number of stored values (padding included).
  std::size_t storage() const { return storage_; }
  /// True when (i, j), i >= j, lies inside the profile.
  bool contains(int i, int j) const { return j <= i && j >= first(i); }
  /// Index of (i, j), i >= j >= first(i), in the value array.
  std::size_t index(int i, int j) const {
    assert(contains(i, j));
    return static_cast<std::size_t>(base_[static_cast<std::size_t>(i)] + j);
  }

  /// Calls f(k) for every row k > j whose profile reaches column j, in increasing k.
  template <typename F>
  void forEachBelow(int j, F&& f) const {
    if (band_) {
      const int last = std::min(n_ - 1, j + w_);
      for (int k = j + 1; k <= last; ++k) f(k);
      return;
    }
    const std::size_t end = column_start_[static_cast<std::size_t>(j) + 1];
    for (std::size_t e = column_start_[static_cast<std::size_t>(j)]; e < end; ++e) f(column_rows_[e]);
  }
  /// Same, in decreasing k.
  template <typename F>
  void forEachBelowReversed(int j, F&& f) const {
    if (band_) {
      for (int k = std::min(n_ - 1, j + w_); k > j; --k) f(k);
      return;
    }
    const std::size_t begin = column_start_[static_cast<std::size_t>(j)];
    for (std::size_t e = column_start_[static_cast<std::size_t>(j) + 1]; e-- > begin;) f(column_rows_[e]);
  }

  bool operator==(const BandProfile& o) const { return n_ == o.n_ && band_ == o.band_ && w_ == o.w_ && first_ == o.first_; }

 private:
  int n_ = 0;
  int w_ = 0;
  bool band_ = true;
  std::vector<int> first_;
  std::vector<std::ptrdiff_t> base_;  // index(i, j) = base_[i] + j
  std::size_t storage_ = 0;
  std::vector<std::size_t> column_start_;  // envelope only: column j's rows are
  std::vector<int> column_rows_;           // column_rows_[column_start_[j] .. column_start_[j + 1])
};

/// The lower triangle of a symmetric matrix on a BandProfile, with the accumulation operations
/// of normal equations.
template <typename Scalar>
class SymmetricBandMatrix {
 public:
  SymmetricBandMatrix() = default;
  /// All zero.
  explicit SymmetricBandMatrix(BandProfile profile)
      : profile_(std::move(profile)), values_(profile_.storage(), Scalar(0)) {}

  const BandProfile& profile() const { return profile_; }
  int size() const { return profile_.size(); }
  void setZero() { std::fill(values_.begin(), values_.end(), Scalar(0)); }

  /// Entry (i, j) for i >= j inside the profile.
  Scalar& operator()(int i, int j) { return values_[profile_.index(i, j)]; }
  const Scalar& operator()(int i, int j) const { return values_[profile_.index(i, j)]; }

  /// A(i, j) += v and A(j, i) += v for i != j; (i, j) or (j, i) inside the profile.
  void add(int i, int j, const Scalar& v) {
    if (i < j) std::swap(i, j);
    (*this)(i, j) += v;
  }
  /// A[first .. first+len) += w a a^T (the block inside the profile).
  void addOuter(int first, const Scalar* a, int len, const Scalar& w) {
    for (int r = 0; r < len; ++r)
      for (int c = 0; c <= r; ++c) (*this)(first + r, first + c) += w * a[r] * a[c];
  }
  /// A[first .. first+len) += s G (G len x len, column-major, symmetric; the block inside the profile).
  void addBlock(int first, const Scalar* G, int len, const Scalar& s) {
    for (int r = 0; r < len; ++r)
      for (int c = 0; c <= r; ++c) (*this)(first + r, first + c) += s * G[c * len + r];
  }

  /// The stored values (profile().index(i, j) addresses them; padding entries of a band are 0).
  std::vector<Scalar>& values() { return values_; }
  const std::vector<Scalar>& values() const { return values_; }

 private:
  BandProfile profile_;
  std::vector<Scalar> values_;
};

/// What the in-place factorizations (BandedCholesky, BandedLdlt) share: the matrix on its
/// profile, filled through matrix(), then overwritten by its factor.
template <typename Scalar>
class InPlaceBandFactorization {
 public:
  /// A zero matrix on the profile.
  explicit InPlaceBandFactorization(BandProfile profile) : a_(std::move(profile)) {}
  /// Takes A (the lower triangle on its profile).
  explicit InPlaceBandFactorization(SymmetricBandMatrix<Scalar> a) : a_(std::move(a)) {}

  int size() const { return a_.size(); }
  const BandProfile& profile() const { return a_.profile(); }
  /// A before factoring, its factor after.
  SymmetricBandMatrix<Scalar>& matrix() { return a_; }
  const SymmetricBandMatrix<Scalar>& matrix() const { return a_; }

 protected:
  SymmetricBandMatrix<Scalar> a_;
};

}  // namespace dq
