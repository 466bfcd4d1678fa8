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
