// The smallest eigenvalue of a small symmetric positive definite matrix (n <= 8), as
// MSM needs it for N = I - H^T Q Q^T H: internal to retrieval.
//
// Everything comes from the inverse moments of the shifted matrix, s1 = tr((A - sI)^-1)
// and s2 = |(A - sI)^-1|_F^2, one Cholesky factor L and L^-1 away. With them,
// n / (s1 + sqrt((n - 1)(n s2 - s1^2))) lower-bounds the distance from s to the
// smallest eigenvalue (Wolkowicz-Styan's bound on the largest eigenvalue of the
// inverse), and s1 / s2 upper-bounds it. The lower bound is exact when the
// eigenvalues are all equal or one is far below the rest, so it is tight where MSM's
// rankings need it (all canonical angles small), where 1 / s1 alone is off by up to n.
// Stepping s by that lower bound is Laguerre's method on the characteristic
// polynomial: from below the smallest root it climbs to it monotonically and
// converges cubically for a simple root.
#pragma once

#include <optional>

namespace ps {

inline constexpr int kSmallEigenMax = 8;

struct InverseMoments {
  double s1 = 0, s2 = 0;
};

// The moments of A - shift I, A row-major n x n (only its lower triangle is read);
// nullopt when A - shift I is not positive definite (or n is outside [1, 8]).
std::optional<InverseMoments> inverse_moments(const double* a, int n, double shift);

// How far the smallest eigenvalue of A - shift I at least is above zero.
double smallest_eigenvalue_gap_bound(const InverseMoments& moments, int n);

// The smallest eigenvalue of A, to a relative 1e-12, by Laguerre's method from 0;
// nullopt when A is not positive definite or the iteration stalls (eigenvalues
// clustered to far below the tolerance: use an eigensolver).
std::optional<double> smallest_eigenvalue(const double* a, int n);

}  // namespace ps
