#include "grainfit/servo.hpp"

#include <algorithm>
#include <cmath>

namespace grainfit {

void CellServo::apply(Simulation& sim) {
  const Sym3 stress = sim.stress();
  const Vec3 sigma = stress.diagonal();
  const Vec3 stiffness = sim.stiffness_estimate();
  const double dt = sim.dt();
  Vec3 d = sim.cell().velocity_gradient;
  stress_error_ = 0;
  for (int k = 0; k < 3; ++k) {
    const AxisTarget& a = axes_[k];
    if (a.control == AxisControl::kStrainRate) {
      d[k] = a.value;
      continue;
    }
    const double error = a.value - sigma[k];  // > 0: more compression needed, shrink
    if (a.value != 0) stress_error_ = std::max(stress_error_, std::abs(error / a.value));
    const double rmax = options_.max_strain_rate;
    if (!(stiffness[k] > 0)) {  // no contacts yet: close in (or open up) at the largest rate
      integral_[k] = 0;
      d[k] = error > 0 ? -rmax : rmax;
      continue;
    }
    const double per_error = 1.0 / (stiffness[k] * dt);  // dσ ≈ −K·D·dt
    integral_[k] = std::clamp(integral_[k] - options_.integral_gain * error * per_error, -rmax, rmax);
    d[k] = std::clamp(integral_[k] - options_.gain * error * per_error, -rmax, rmax);
  }
  sim.set_velocity_gradient(d);
}

}  // namespace grainfit
