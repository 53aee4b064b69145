// Symmetric positive definite matrices in envelope (variable-band, "skyline") storage and their
// in-place Cholesky factorization A = L L^T (Jennings 1966; George & Liu, "Computer Solution of
// Large Sparse Positive Definite Systems", 1981, ch. 4).
//
// Row i stores the columns first(i) .. i of the lower triangle, contiguously; everything left
// of first(i) is zero. The factor L has the same envelope (fill stays inside each row's
// profile), so it overwrites A:
//   L_ij = (A_ij - sum_{k = max(first(i), first(j))}^{j-1} L_ik L_jk) / L_jj   first(i) <= j < i
//   L_ii = sqrt(A_ii - sum_{k = first(i)}^{i-1} L_ik^2)
// Storage is sum_i (i - first(i) + 1) doubles; the work is sum over stored entries (i, j) of the
// overlap of rows i and j. For the continuous-time fitter's ordering (spline control points in
// time order, each slowly varying bias knot right after the last control point it touches, the
// few global parameters last) that is linear in the duration: control-point rows have a short
// profile (the band), a bias row one long profile back to the start of its support, a global
// row the full width (the dense "border"; its entries cost the length of the other row each,
// i.e. the same as forming L^-1 B for a bordered band).
//
// Self-contained (Eigen-free, no Ceres) so it can move into a shared linear-algebra layer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fusion {

class EnvelopeMatrix {
 public:
  EnvelopeMatrix() = default;
  /// An n x n zero matrix, n = first_column.size(), row i holding columns first_column[i] .. i
  /// (0 <= first_column[i] <= i, else std::invalid_argument). Allocates the storage (may throw
  /// std::bad_alloc).
  explicit EnvelopeMatrix(std::vector<int> first_column);

  int size() const { return static_cast<int>(first_.size()); }
  /// Stored doubles (the envelope's size).
  std::size_t entries() const { return values_.size(); }
  int firstColumn(int i) const { return first_[static_cast<std::size_t>(i)]; }
  /// Row i: element j - firstColumn(i) is entry (i, j), for j in [firstColumn(i), i].
  double* row(int i) { return values_.data() + offset_[static_cast<std::size_t>(i)]; }
  const double* row(int i) const { return values_.data() + offset_[static_cast<std::size_t>(i)]; }
  /// Entry (i, j), j in [firstColumn(i), i] (unchecked).
  double& at(int i, int j) { return row(i)[j - firstColumn(i)]; }
  double at(int i, int j) const { return row(i)[j - firstColumn(i)]; }
  /// Offset of row i's first stored entry in the storage (entry (i, j) is at offset(i) + j - first(i)).
  std::size_t offset(int i) const { return offset_[static_cast<std::size_t>(i)]; }
  double* data() { return values_.data(); }
  const double* data() const { return values_.data(); }

  void setZero();

  /// In-place Cholesky A = L L^T (see the header comment). Returns false, leaving the storage
  /// partly factored, when a pivot is not positive and finite (A not positive definite).
  bool factor();

  /// After factor(): x <- L^-1 x (x of length size()).
  void solveLower(double* x) const;
  /// After factor(): x <- L^-T x.
  void solveUpper(double* x) const;
  /// After factor(): x <- A^-1 x.
  void solve(double* x) const {
    solveLower(x);
    solveUpper(x);
  }

 private:
  std::vector<int> first_;
  std::vector<std::size_t> offset_;  // size() + 1
  std::vector<double> values_;
};

}  // namespace fusion
