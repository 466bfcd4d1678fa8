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
    double wanted;
    if (stiffness[k] > 0) {
      wanted = -options_.gain * error / (stiffness[k] * dt);  // dσ ≈ −K·D·dt
    } else {
      wanted = error > 0 ? -options_.max_strain_rate : options_.max_strain_rate;
    }
    wanted = std::clamp(wanted, -options_.max_strain_rate, options_.max_strain_rate);
    d[k] += options_.smoothing * (wanted - d[k]);
  }
  sim.set_velocity_gradient(d);
}

}  // namespace grainfit
