#include "retrieval/small_eigen.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ps {

std::optional<InverseMoments> inverse_moments(const double* a, int n, double shift) {
  if (n < 1 || n > kSmallEigenMax) return std::nullopt;
  double l[kSmallEigenMax][kSmallEigenMax] = {};
  for (int j = 0; j < n; ++j) {  // Cholesky, column by column (plain loops: Eigen's set-up dominates at 5 x 5)
    double diag = a[j * n + j] - shift;
    for (int k = 0; k < j; ++k) diag -= l[j][k] * l[j][k];
    if (!(diag > 0)) return std::nullopt;
    l[j][j] = std::sqrt(diag);
    const double inverse = 1.0 / l[j][j];
    for (int i = j + 1; i < n; ++i) {
      double v = a[i * n + j];
      for (int k = 0; k < j; ++k) v -= l[i][k] * l[j][k];
      l[i][j] = v * inverse;
    }
  }
  double x[kSmallEigenMax][kSmallEigenMax] = {};  // X = L^-1, lower triangular, a column at a time
  for (int c = 0; c < n; ++c) {
    for (int i = c; i < n; ++i) {
      double v = i == c ? 1.0 : 0.0;
      for (int k = c; k < i; ++k) v -= l[i][k] * x[k][c];
      x[i][c] = v / l[i][i];
    }
  }
  // (A - shift I)^-1 = X^T X: s1 its trace, s2 its squared Frobenius norm.
  InverseMoments moments;
  for (int p = 0; p < n; ++p) {
    for (int q = p; q < n; ++q) {
      double v = 0;
      for (int i = q; i < n; ++i) v += x[i][p] * x[i][q];
      if (p == q) {
        moments.s1 += v;
        moments.s2 += v * v;
      } else {
        moments.s2 += 2 * v * v;
      }
    }
  }
  return moments;
}

double smallest_eigenvalue_gap_bound(const InverseMoments& moments, int n) {
  // n s2 - s1^2 cancels when the eigenvalues are nearly equal; its rounding (about
  // n^2 eps s1^2) is added so the bound stays below the eigenvalue. That shortens a
  // Laguerre step by a relative 1e-7 at most.
  const double s1_squared = moments.s1 * moments.s1;
  const double rounding = 4.0 * n * n * std::numeric_limits<double>::epsilon() * s1_squared;
  const double spread = (n - 1) * (std::max(0.0, n * moments.s2 - s1_squared) + rounding);
  return n / (moments.s1 + std::sqrt(spread));
}

std::optional<double> smallest_eigenvalue(const double* a, int n) {
  auto moments = inverse_moments(a, n, 0.0);
  if (!moments) return std::nullopt;
  double shift = 0;
  for (int iteration = 0; iteration < 40; ++iteration) {
    const double step = smallest_eigenvalue_gap_bound(*moments, n);
    const double above = moments->s1 / moments->s2;  // the eigenvalue is within [shift + step, shift + above]
    shift += step;
    if (above - step <= 1e-12 * shift) return shift;
    moments = inverse_moments(a, n, shift);
    // Singular to rounding: the step, short of the eigenvalue by its rounding allowance,
    // left less than rounding between them.
    if (!moments) return shift;
  }
  return std::nullopt;
}

}  // namespace ps
