// Hemisphere (sign) alignment of unit quaternions.
//
// q and -q are the same rotation. Interpolating or averaging quaternion coefficients needs
// them on one side: alignment flips q to -q where q . reference < 0. Poses read from files
// may flip sign between rows (DESIGN.md); align them before any coefficient-space method.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "dq/quaternion.h"

namespace dqpose::dq {

/// q or -q, whichever has q . reference >= 0 (q itself on a tie).
template <typename Scalar>
Quaternion<Scalar> alignedTo(const Quaternion<Scalar>& q, const Quaternion<Scalar>& reference) {
  return q.coeffs().dot(reference.coeffs()) < Scalar(0) ? negated(q) : q;
}

/// Flips every quaternion of qs with q . reference < 0. Returns how many were flipped.
template <typename Scalar>
std::size_t alignToReference(std::span<Quaternion<Scalar>> qs,
                             const Quaternion<Scalar>& reference) {
  std::size_t flips = 0;
  for (Quaternion<Scalar>& q : qs) {
    if (q.coeffs().dot(reference.coeffs()) < Scalar(0)) {
      q = negated(q);
      ++flips;
    }
  }
  return flips;
}

/// Flips quaternions so each consecutive pair has q[i-1] . q[i] >= 0; q[0] is kept.
/// Returns how many were flipped. The rotations are unchanged.
template <typename Scalar>
std::size_t alignSequence(std::span<Quaternion<Scalar>> qs) {
  std::size_t flips = 0;
  for (std::size_t i = 1; i < qs.size(); ++i) {
    if (qs[i].coeffs().dot(qs[i - 1].coeffs()) < Scalar(0)) {
      qs[i] = negated(qs[i]);
      ++flips;
    }
  }
  return flips;
}

/// std::vector overloads (a vector does not deduce to std::span<Quaternion<Scalar>>).
template <typename Scalar, typename Alloc>
std::size_t alignToReference(std::vector<Quaternion<Scalar>, Alloc>& qs,
                             const Quaternion<Scalar>& reference) {
  return alignToReference(std::span<Quaternion<Scalar>>(qs), reference);
}
template <typename Scalar, typename Alloc>
std::size_t alignSequence(std::vector<Quaternion<Scalar>, Alloc>& qs) {
  return alignSequence(std::span<Quaternion<Scalar>>(qs));
}

/// A sign-aligned copy of qs (see alignSequence).
template <typename Scalar>
std::vector<Quaternion<Scalar>> alignedSequence(std::span<const Quaternion<Scalar>> qs) {
  std::vector<Quaternion<Scalar>> out(qs.begin(), qs.end());
  alignSequence(std::span<Quaternion<Scalar>>(out));
  return out;
}

}  // namespace dqpose::dq
