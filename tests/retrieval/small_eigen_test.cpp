// The smallest eigenvalue of small positive definite matrices (retrieval/small_eigen):
// against Eigen's eigensolver on spectra like MSM's (spread, all small, clustered),
// and the bounds it steps by staying on their side of the eigenvalue.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "retrieval/small_eigen.hpp"

namespace ps {
namespace {

using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Q diag(eigenvalues) Q^T for a random rotation Q.
Mat with_spectrum(const Eigen::VectorXd& eigenvalues, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  const auto n = eigenvalues.size();
  Mat r(n, n);
  for (Eigen::Index i = 0; i < r.size(); ++i) r.data()[i] = normal(rng);
  const Eigen::HouseholderQR<Mat> qr(r);
  const Mat q = qr.householderQ();
  return q * eigenvalues.asDiagonal() * q.transpose();
}

Eigen::VectorXd spectrum(int kind, int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd ev(n);
  const double base = 1e-4 + 0.1 * unit(rng);
  for (int i = 0; i < n; ++i) {
    switch (kind) {
      case 0: ev(i) = unit(rng); break;                         // spread over [0, 1]
      case 1: ev(i) = 1e-4 + 1e-2 * unit(rng); break;           // all small: close matches
      case 2: ev(i) = base * (1 + 1e-3 * unit(rng)); break;     // clustered within 0.1%
      default: ev(i) = i < 2 ? base * (1 + 1e-7 * i) : 0.5 + 0.1 * i;  // a near-double smallest
    }
  }
  return ev;
}

TEST(SmallEigen, SmallestEigenvalueMatchesAnEigensolver) {
  std::mt19937_64 rng(7);
  int solved = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + trial % 8;
    const int kind = (trial / 8) % 4;
    const Mat a = with_spectrum(spectrum(kind, n, rng), rng);
    const double expected = Eigen::SelfAdjointEigenSolver<Mat>(a, Eigen::EigenvaluesOnly).eigenvalues()(0);
    const auto found = smallest_eigenvalue(a.data(), n);
    if (!found) continue;  // allowed only for stalls, counted below
    ++solved;
    EXPECT_NEAR(*found, expected, 1e-10 * expected + 1e-15) << "trial " << trial << " n " << n << " kind " << kind;
  }
  EXPECT_GE(solved, 1990);
}

TEST(SmallEigen, BoundsBracketTheSmallestEigenvalue) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 1000; ++trial) {
    const int n = 1 + trial % 8;
    const Eigen::VectorXd ev = spectrum(trial % 4, n, rng);
    const Mat a = with_spectrum(ev, rng);
    const double smallest = ev.minCoeff();
    const auto moments = inverse_moments(a.data(), n, 0.0);
    ASSERT_TRUE(moments);
    const double lower = smallest_eigenvalue_gap_bound(*moments, n);
    EXPECT_LE(lower, smallest * (1 + 1e-9));
    EXPECT_GE(lower, 1.0 / moments->s1 * (1 - 1e-12));  // never looser than the trace bound
    EXPECT_GE(moments->s1 / moments->s2, smallest * (1 - 1e-9));
    // Shifted halfway to the eigenvalue, the bound is on the remaining gap.
    const auto shifted = inverse_moments(a.data(), n, smallest / 2);
    ASSERT_TRUE(shifted);
    EXPECT_LE(smallest_eigenvalue_gap_bound(*shifted, n), smallest / 2 * (1 + 1e-9));
  }
}

TEST(SmallEigen, EqualEigenvaluesAreFoundInOneStep) {
  std::mt19937_64 rng(3);
  const Mat a = with_spectrum(Eigen::VectorXd::Constant(5, 0.02), rng);
  const auto moments = inverse_moments(a.data(), 5, 0.0);
  ASSERT_TRUE(moments);
  // Short only by the bound's allowance for rounding (a relative 3e-7).
  const double bound = smallest_eigenvalue_gap_bound(*moments, 5);
  EXPECT_LE(bound, 0.02);
  EXPECT_GT(bound, 0.02 * (1 - 1e-6));
}

TEST(SmallEigen, NotPositiveDefiniteIsRefused) {
  std::mt19937_64 rng(5);
  Eigen::VectorXd ev(4);
  ev << -1e-3, 0.2, 0.5, 0.9;
  const Mat a = with_spectrum(ev, rng);
  EXPECT_FALSE(inverse_moments(a.data(), 4, 0.0));
  EXPECT_FALSE(smallest_eigenvalue(a.data(), 4));
  const Mat singular = Mat::Zero(3, 3);
  EXPECT_FALSE(smallest_eigenvalue(singular.data(), 3));
  EXPECT_FALSE(inverse_moments(a.data(), 9, 0.0));  // larger than kSmallEigenMax
}

}  // namespace
}  // namespace ps
