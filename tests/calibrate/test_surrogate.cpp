// The surrogate used by the stages: a Ceres fit of a quadratic, minimised or inverted with NLopt
// inside bounds.
#include <gtest/gtest.h>

#include "grainfit/calibrate/surrogate.hpp"

namespace grainfit::calibrate {
namespace {

TEST(Surrogate, FitsAQuadraticExactly) {
  std::vector<double> x{0.1, 0.3, 0.5, 0.9}, y;
  for (double v : x) y.push_back(2.0 - 3.0 * v + 4.0 * v * v);
  const Quadratic q = fit_quadratic(x, y);
  for (double v : {0.0, 0.2, 0.7, 1.0}) EXPECT_NEAR(q(v), 2.0 - 3.0 * v + 4.0 * v * v, 1e-6);
  EXPECT_NEAR(minimise_bounded(q, 0, 1, 0.9), 3.0 / 8.0, 1e-4);
  EXPECT_NEAR(minimise_bounded(q, 0.5, 1, 0.9), 0.5, 1e-9);  // the minimum outside: the bound
}

TEST(Surrogate, TwoPointsGiveALineAndItsRoot) {
  const Quadratic q = fit_quadratic({0.1, 0.3}, {20.0, 30.0});
  EXPECT_EQ(q.c, 0.0);
  EXPECT_NEAR(solve_bounded(q, 25.0, 0, 1, 0.1), 0.2, 1e-4);
  EXPECT_NEAR(solve_bounded(q, 90.0, 0, 1, 0.1), 1.0, 1e-9);  // unreachable target: the bound
}

TEST(Surrogate, OneOutlierDoesNotDominate) {
  // Soft-L1 loss: a single point off by a lot moves the fit far less than least squares would.
  std::vector<double> x{0, 0.2, 0.4, 0.6, 0.8, 1.0}, y;
  for (double v : x) y.push_back(1.0 + v);
  y[3] += 5.0;
  const Quadratic q = fit_quadratic(x, y, true);
  EXPECT_NEAR(q.slope(0.5), 1.0, 0.6);
}

}  // namespace
}  // namespace grainfit::calibrate

namespace grainfit::calibrate {
namespace {

// Stage 1's points of a twin calibration (φ0 in degrees against ηr; three seed replicates at
// 0.1879): the least-squares quadratic is convex with its vertex inside the data, so φ0 = 31.19°
// has a second root far below the data, which the plain solve found. φ0 rises with ηr, so the
// root must be on a rising curve.
TEST(Surrogate, IncreasingQuantityKeepsItsRootOnTheRisingBranch) {
  const std::vector<double> x{0.15, 0.45, 0.1799, 0.1879, 0.1879, 0.1879};
  const std::vector<double> y{30.45, 37.71, 30.735, 30.575, 30.88, 30.05};
  const Quadratic q = fit_quadratic(x, y);
  ASSERT_GT(q.c, 0);
  EXPECT_LT(q.slope(0.15), 0);  // the fitted curve falls at the left of its data
  EXPECT_LT(solve_bounded(q, 31.19, 0.0, 1.0, 0.1879), 0.1);  // and the plain solve leaves them
  Quadratic fit;
  const double root = solve_increasing(x, y, false, 31.19, 0.0, 1.0, 0.1879, fit);
  EXPECT_GT(fit.slope(0.15), 0);
  EXPECT_GT(fit.slope(0.45), 0);
  EXPECT_NEAR(fit(root), 31.19, 1e-3);
  EXPECT_GT(root, 0.15);  // within the data, not below them
  EXPECT_LT(root, 0.3);
  // A rising quadratic is kept as it is.
  const std::vector<double> xr{0.1, 0.2, 0.3, 0.4}, yr{28, 30, 33, 37};
  Quadratic rising;
  const double r2 = solve_increasing(xr, yr, false, 31.5, 0.0, 1.0, 0.2, rising);
  const Quadratic plain = fit_quadratic(xr, yr);
  EXPECT_EQ(rising.c, plain.c);
  EXPECT_EQ(r2, solve_bounded(plain, 31.5, 0.0, 1.0, 0.2));
}

}  // namespace
}  // namespace grainfit::calibrate
