#pragma once
// DEM results are noisy (a few per cent in q, ±0.5° in φ0 for 2,000 spheres), so the stages
// never follow raw DEM values with a local optimiser. They fit a smooth, low-order surrogate
// through the points evaluated so far (Ceres, least squares with a soft-L1 loss so that one
// outlier does not dominate), and minimise or invert the surrogate within the bounds (NLopt,
// derivative-free, bounded). Each new DEM point then refits the surrogate.
#include <vector>

namespace grainfit::calibrate {

/// y ≈ a + b·(x − x0) + c·(x − x0)², x0 the mean of the data (for conditioning).
struct Quadratic {
  double a = 0, b = 0, c = 0, x0 = 0;
  double operator()(double x) const { const double u = x - x0; return a + b * u + c * u * u; }
  double slope(double x) const { return b + 2 * c * (x - x0); }
};

/// Least-squares fit; with two points the curvature is held at zero (a line), with one point
/// the value is constant. `linear_only` forces c = 0.
Quadratic fit_quadratic(const std::vector<double>& x, const std::vector<double>& y, bool linear_only = false);

/// Bounded minimum of f on [lo, hi] (NLopt, derivative-free), started at x_start.
double minimise_bounded(const Quadratic& f, double lo, double hi, double x_start);

/// The x in [lo, hi] where f(x) is closest to target (minimises (f − target)²).
double solve_bounded(const Quadratic& f, double target, double lo, double hi, double x_start);

/// The root of f(x) = target for a quantity known to increase with x (φ0 with ηr: rolling
/// resistance only adds strength, the paper's Figs. 3-4). A quadratic through a few noisy points
/// can turn over inside the bracket, and the target then has a second root on the wrong branch
/// (seen: seed replicates at one ηr bent the fit so that the root jumped from 0.19 to 0.07). So
/// `fit` is the least-squares quadratic (a line with `linear_only`) when it rises over the data
/// and its root, else the line through the same points; returns the root in [lo, hi].
double solve_increasing(const std::vector<double>& x, const std::vector<double>& y, bool linear_only, double target,
                        double lo, double hi, double x_start, Quadratic& fit);

}  // namespace grainfit::calibrate
