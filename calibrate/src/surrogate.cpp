#include "grainfit/calibrate/surrogate.hpp"

#include <ceres/ceres.h>
#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

namespace grainfit::calibrate {
namespace {

struct QuadraticResidual {
  QuadraticResidual(double u, double y) : u_(u), y_(y) {}
  template <class T>
  bool operator()(const T* const abc, T* residual) const {
    residual[0] = abc[0] + abc[1] * u_ + abc[2] * u_ * u_ - y_;
    return true;
  }
  double u_, y_;
};

double nlopt_minimise(const std::function<double(double)>& f, double lo, double hi, double x_start) {
  nlopt::opt opt(nlopt::LN_COBYLA, 1);
  opt.set_lower_bounds(std::vector<double>{lo});
  opt.set_upper_bounds(std::vector<double>{hi});
  opt.set_xtol_abs(1e-6 * std::max(1.0, hi - lo));
  opt.set_maxeval(500);
  auto trampoline = [](const std::vector<double>& x, std::vector<double>&, void* data) {
    return (*static_cast<const std::function<double(double)>*>(data))(x[0]);
  };
  opt.set_min_objective(trampoline, const_cast<std::function<double(double)>*>(&f));
  std::vector<double> x{std::clamp(x_start, lo, hi)};
  double best = 0;
  try {
    opt.optimize(x, best);
  } catch (const std::exception&) {
    // NLopt reports round-off stops as exceptions; x holds the best point found.
  }
  // A quadratic's minimum on an interval may sit on a bound the local search did not reach.
  double xb = std::clamp(x[0], lo, hi);
  for (double cand : {lo, hi})
    if (f(cand) < f(xb)) xb = cand;
  return xb;
}

}  // namespace

Quadratic fit_quadratic(const std::vector<double>& x, const std::vector<double>& y, bool linear_only) {
  Quadratic q;
  const std::size_t n = x.size();
  if (n == 0) return q;
  double mean = 0, ymean = 0;
  for (std::size_t k = 0; k < n; ++k) mean += x[k], ymean += y[k];
  q.x0 = mean / n;
  q.a = ymean / n;
  if (n == 1) return q;
  double abc[3] = {q.a, 0.0, 0.0};
  ceres::Problem problem;
  for (std::size_t k = 0; k < n; ++k)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<QuadraticResidual, 1, 3>(new QuadraticResidual(x[k] - q.x0, y[k])),
                             n > 3 ? new ceres::SoftLOneLoss(1.0) : nullptr, abc);
  if (linear_only || n < 3) problem.SetManifold(abc, new ceres::SubsetManifold(3, {2}));
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.logging_type = ceres::SILENT;
  options.max_num_iterations = 100;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  q.a = abc[0];
  q.b = abc[1];
  q.c = (linear_only || n < 3) ? 0.0 : abc[2];
  return q;
}

double minimise_bounded(const Quadratic& f, double lo, double hi, double x_start) {
  return nlopt_minimise([&](double x) { return f(x); }, lo, hi, x_start);
}

double solve_bounded(const Quadratic& f, double target, double lo, double hi, double x_start) {
  return nlopt_minimise([&](double x) { const double e = f(x) - target; return e * e; }, lo, hi, x_start);
}

double solve_increasing(const std::vector<double>& x, const std::vector<double>& y, bool linear_only, double target,
                        double lo, double hi, double x_start, Quadratic& fit) {
  fit = fit_quadratic(x, y, linear_only);
  double root = solve_bounded(fit, target, lo, hi, x_start);
  if (x.empty() || fit.c == 0) return root;
  const auto [xmin, xmax] = std::minmax_element(x.begin(), x.end());
  // The slope is linear in x: positive at both ends of the span means positive throughout.
  const double a = std::min(*xmin, root), b = std::max(*xmax, root);
  if (fit.slope(a) > 0 && fit.slope(b) > 0) return root;
  fit = fit_quadratic(x, y, true);
  return solve_bounded(fit, target, lo, hi, x_start);
}

}  // namespace grainfit::calibrate
