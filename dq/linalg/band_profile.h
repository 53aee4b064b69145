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
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace dqpose::dq {

/// The row profile (first stored column per row) of a symmetric matrix's lower triangle.
/// Copies share one immutable description (the matrices, factors and windows of one problem
/// hold the same profile). Every row's entries first(i) .. i are contiguous in the value array
/// (rowStart(i) .. rowStart(i) + i - first(i)); an envelope's rows follow each other without
/// gaps.
class BandProfile {
 public:
  BandProfile() : d_(std::make_shared<Data>()) {}

  /// n x n with half-bandwidth w: A_ij = 0 for |i - j| > w.
  static BandProfile band(int n, int w) {
    if (n < 0 || w < 0) throw std::invalid_argument("BandProfile::band: n and w must be >= 0");
    auto d = std::make_shared<Data>();
    d->n = n;
    d->w = w;
    d->band = true;
    d->first.resize(static_cast<std::size_t>(n));
    d->base.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      d->first[static_cast<std::size_t>(i)] = std::max(0, i - w);
      d->base[static_cast<std::size_t>(i)] =
          static_cast<std::ptrdiff_t>(i) * (w + 1) + static_cast<std::ptrdiff_t>(w - i);
    }
    d->storage = static_cast<std::size_t>(n) * static_cast<std::size_t>(w + 1);
    return BandProfile(std::move(d));
  }

  /// Row i holds columns first[i] .. i (0 <= first[i] <= i, else std::invalid_argument; any
  /// pattern).
  static BandProfile envelope(std::vector<int> first) {
    auto d = std::make_shared<Data>();
    d->n = static_cast<int>(first.size());
    d->band = false;
    d->first = std::move(first);
    d->base.resize(d->first.size());
    std::ptrdiff_t offset = 0;
    for (int i = 0; i < d->n; ++i) {
      const int f = d->first[static_cast<std::size_t>(i)];
      if (f < 0 || f > i)
        throw std::invalid_argument("BandProfile::envelope: row " + std::to_string(i) +
                                    " starts at column " + std::to_string(f) +
                                    " (need 0 <= first[i] <= i)");
      d->w = std::max(d->w, i - f);
      d->base[static_cast<std::size_t>(i)] = offset - f;
      offset += i - f + 1;
    }
    d->storage = static_cast<std::size_t>(offset);
    return BandProfile(std::move(d));
  }

  int size() const { return d_->n; }
  /// The widest row: max_i (i - first(i)) (the half-bandwidth of a band).
  int bandwidth() const { return d_->w; }
  bool isBand() const { return d_->band; }
  /// First stored column of row i.
  int first(int i) const { return d_->first[static_cast<std::size_t>(i)]; }
  /// Number of stored values (padding included).
  std::size_t storage() const { return d_->storage; }
  /// True when (i, j), i >= j, lies inside the profile.
  bool contains(int i, int j) const { return j <= i && j >= first(i); }
  /// Index of (i, j), i >= j >= first(i), in the value array.
  std::size_t index(int i, int j) const {
    assert(contains(i, j));
    return static_cast<std::size_t>(d_->base[static_cast<std::size_t>(i)] + j);
  }
  /// Index of row i's first stored entry, (i, first(i)); the row continues contiguously to (i, i).
  std::size_t rowStart(int i) const { return index(i, first(i)); }

  /// Calls f(k) for every row k > j whose profile reaches column j, in increasing k. (An
  /// envelope builds its column index on the first call: one int per stored off-diagonal entry.)
  template <typename F>
  void forEachBelow(int j, F&& f) const {
    if (d_->band) {
      const int last = std::min(d_->n - 1, j + d_->w);
      for (int k = j + 1; k <= last; ++k) f(k);
      return;
    }
    const Columns& c = columns();
    const std::size_t end = c.start[static_cast<std::size_t>(j) + 1];
    for (std::size_t e = c.start[static_cast<std::size_t>(j)]; e < end; ++e) f(c.rows[e]);
  }
  /// Same, in decreasing k.
  template <typename F>
  void forEachBelowReversed(int j, F&& f) const {
    if (d_->band) {
      for (int k = std::min(d_->n - 1, j + d_->w); k > j; --k) f(k);
      return;
    }
    const Columns& c = columns();
    const std::size_t begin = c.start[static_cast<std::size_t>(j)];
    for (std::size_t e = c.start[static_cast<std::size_t>(j) + 1]; e-- > begin;) f(c.rows[e]);
  }

  bool operator==(const BandProfile& o) const {
    return d_ == o.d_ || (d_->n == o.d_->n && d_->band == o.d_->band && d_->w == o.d_->w &&
                          d_->first == o.d_->first);
  }

 private:
  struct Columns {  // column j's rows are rows[start[j] .. start[j + 1])
    std::vector<std::size_t> start;
    std::vector<int> rows;
  };
  struct Data {
    int n = 0;
    int w = 0;
    bool band = true;
    std::vector<int> first;
    std::vector<std::ptrdiff_t> base;  // index(i, j) = base[i] + j
    std::size_t storage = 0;
    mutable std::once_flag columns_once;  // envelope only, built by the first forEachBelow
    mutable Columns columns;
  };
  explicit BandProfile(std::shared_ptr<Data> d) : d_(std::move(d)) {}

  /// The envelope's column index: the rows k > j with first(k) <= j, ascending, for every column j.
  const Columns& columns() const {
    std::call_once(d_->columns_once, [d = d_.get()] {
      std::vector<std::size_t> below(d->first.size() + 1,
                                     0);  // entries below the diagonal per column
      for (int i = 0; i < d->n; ++i)
        for (int j = d->first[static_cast<std::size_t>(i)]; j < i; ++j)
          ++below[static_cast<std::size_t>(j) + 1];
      for (std::size_t j = 1; j < below.size(); ++j) below[j] += below[j - 1];
      d->columns.rows.resize(below.back());
      std::vector<std::size_t> fill(below.begin(), below.end() - 1);
      for (int i = 0; i < d->n; ++i)
        for (int j = d->first[static_cast<std::size_t>(i)]; j < i; ++j)
          d->columns.rows[fill[static_cast<std::size_t>(j)]++] = i;
      d->columns.start = std::move(below);
    });
    return d_->columns;
  }

  std::shared_ptr<const Data> d_;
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
  /// A[first .. first+len) += s G (G len x len, column-major, symmetric; the block inside the
  /// profile).
  void addBlock(int first, const Scalar* G, int len, const Scalar& s) {
    for (int r = 0; r < len; ++r)
      for (int c = 0; c <= r; ++c) (*this)(first + r, first + c) += s * G[c * len + r];
  }

  /// Row i's stored entries, contiguous: row(i)[j - profile().first(i)] is (i, j), j = first(i) ..
  /// i.
  Scalar* row(int i) { return values_.data() + profile_.rowStart(i); }
  const Scalar* row(int i) const { return values_.data() + profile_.rowStart(i); }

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

}  // namespace dqpose::dq
