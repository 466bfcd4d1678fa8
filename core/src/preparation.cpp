#include "grainfit/preparation.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

namespace grainfit {
namespace {

double density_of(const Particles& p) {
  double m = 0;
  for (double v : p.mass) m += v;
  return m / p.solid_volume();
}

// Steps the simulation under the isotropic servo until equilibrium (stress and Uf tolerances)
// or the step budget runs out.
Status equilibrate(Simulation& sim, CellServo& servo, const CompactionOptions& o, int stage,
                   std::uint64_t min_steps, PreparationResult& result, const PreparationProgress& progress,
                   std::uint64_t& steps_taken) {
  const double fast = strain_rate_for_inertia(sim.particles(), o.fast_inertia_number, o.Pc_Pa);
  const double slow = strain_rate_for_inertia(sim.particles(), o.slow_inertia_number, o.Pc_Pa);
  servo.options().max_strain_rate = stage == 0 ? fast : slow;
  steps_taken = 0;
  while (true) {
    for (int k = 0; k < o.check_interval; ++k) {
      if (Status s = sim.step(); !s) return s;
      servo.apply(sim);
    }
    steps_taken += o.check_interval;
    const Measurements m = sim.measure();
    PreparationRecord rec{stage, sim.step_count(), sim.time(), m.porosity, m.unbalanced_force,
                          m.p_Pa, m.coordination, servo.stress_error()};
    result.history.push_back(rec);
    if (progress && !progress(rec)) return Status::Error(ErrorCode::kNotConverged, "preparation aborted by the caller");
    if (m.p_Pa > o.percolation_fraction * o.Pc_Pa) servo.options().max_strain_rate = slow;
    if (steps_taken >= min_steps && servo.stress_error() < o.stress_tolerance && m.unbalanced_force < o.uf_tolerance)
      return Status::Ok();
    if (steps_taken >= o.max_steps) {
      std::ostringstream s;
      s << (stage == 0 ? "compaction" : "release") << " did not reach equilibrium in " << o.max_steps
        << " steps (Uf = " << m.unbalanced_force << ", stress error = " << servo.stress_error()
        << ", porosity = " << m.porosity << ")";
      return Status::Error(ErrorCode::kNotConverged, s.str());
    }
  }
}

}  // namespace

Status CompactionOptions::validate() const {
  if (!(std::isfinite(Pc_Pa) && Pc_Pa > 0)) return out_of_range("compaction", "Pc_Pa", Pc_Pa, "> 0");
  if (!(std::isfinite(sigmaA_Pa) && sigmaA_Pa >= 0)) return out_of_range("compaction", "sigmaA_Pa", sigmaA_Pa, ">= 0");
  if (friction_comp_rad && !(*friction_comp_rad >= 0 && *friction_comp_rad < std::numbers::pi / 2))
    return out_of_range("compaction", "phi_c_comp (rad)", *friction_comp_rad, "[0, pi/2)");
  if (!(stress_tolerance > 0 && stress_tolerance < 1)) return out_of_range("compaction", "stress_tolerance", stress_tolerance, "(0, 1)");
  if (!(uf_tolerance > 0 && uf_tolerance < 1)) return out_of_range("compaction", "uf_tolerance", uf_tolerance, "(0, 1)");
  if (!(damping >= 0 && damping < 1)) return out_of_range("compaction", "damping", damping, "[0, 1)");
  if (!(fast_inertia_number > 0 && fast_inertia_number <= 1)) return out_of_range("compaction", "fast_inertia_number", fast_inertia_number, "(0, 1]");
  if (!(slow_inertia_number > 0 && slow_inertia_number <= fast_inertia_number))
    return out_of_range("compaction", "slow_inertia_number", slow_inertia_number, "(0, fast_inertia_number]");
  if (!(percolation_fraction > 0 && percolation_fraction < 1)) return out_of_range("compaction", "percolation_fraction", percolation_fraction, "(0, 1)");
  if (check_interval < 1) return out_of_range("compaction", "check_interval", check_interval, ">= 1");
  if (max_steps < 1) return out_of_range("compaction", "max_steps", static_cast<double>(max_steps), ">= 1");
  return Status::Ok();
}

double strain_rate_for_inertia(const Particles& particles, double inertia_number, double p_Pa) {
  return inertia_number / (particles.mean_diameter() * std::sqrt(density_of(particles) / p_Pa));
}

Result<PreparationResult> prepare_sample(Simulation& sim, const CompactionOptions& o,
                                         const PreparationProgress& progress) {
  if (Status s = o.validate(); !s) return s;
  const auto t0 = std::chrono::steady_clock::now();
  const ContactModel final_model = sim.model();
  const SimulationOptions final_options = sim.options();
  PreparationResult result;

  // Step 2: compaction with adhesion or lubrication.
  ContactModel comp = final_model;
  comp.sigmaA_Pa = o.sigmaA_Pa;
  if (o.friction_comp_rad) comp.friction_angle_rad = *o.friction_comp_rad;
  if (Status s = sim.set_model(comp); !s) return s;
  if (o.sigmaA_Pa > 0) sim.enable_adhesion();
  sim.set_damping(o.damping);
  CellServo servo({AxisTarget{AxisControl::kStress, o.Pc_Pa}, AxisTarget{AxisControl::kStress, o.Pc_Pa},
                   AxisTarget{AxisControl::kStress, o.Pc_Pa}},
                  ServoOptions{});
  if (Status s = equilibrate(sim, servo, o, 0, 0, result, progress, result.compaction_steps); !s) return s;
  result.porosity_after_compaction = sim.measure().porosity;

  // Step 3: adhesion removed from every contact, friction restored, new equilibrium.
  sim.disable_adhesion();
  ContactModel released = final_model;
  released.sigmaA_Pa = 0;
  if (Status s = sim.set_model(released); !s) return s;
  if (Status s = equilibrate(sim, servo, o, 1, o.release_min_steps, result, progress, result.release_steps); !s)
    return s;
  result.porosity = sim.measure().porosity;

  sim.set_damping(final_options.damping);
  sim.set_velocity_gradient({0, 0, 0});
  sim.mutable_cell().reset_strain();
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace grainfit
