#include "grainfit/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>
#include <sstream>
#include <string>

#include "spin_wait.hpp"
#include "team_region.hpp"

namespace grainfit {
namespace {

double median_of(const double* v, int n) {
  std::vector<double> s(v, v + n);
  std::sort(s.begin(), s.end());
  return s[s.size() / 2];
}

}  // namespace

Status SimulationOptions::validate() const {
  if (!(std::isfinite(dt_safety) && dt_safety > 0 && dt_safety <= 100))
    return out_of_range("simulation options", "dt_safety", dt_safety, "(0, 100]");
  if (!(std::isfinite(fixed_dt_s) && fixed_dt_s >= 0)) return out_of_range("simulation options", "fixed_dt_s", fixed_dt_s, ">= 0");
  if (timestep_interval < 1) return out_of_range("simulation options", "timestep_interval", timestep_interval, ">= 1");
  if (!(std::isfinite(damping) && damping >= 0 && damping < 1)) return out_of_range("simulation options", "damping", damping, "[0, 1)");
  if (!(std::isfinite(skin_per_diameter) && skin_per_diameter > 0 && skin_per_diameter <= 2))
    return out_of_range("simulation options", "skin_per_diameter", skin_per_diameter, "(0, 2]");
  if (threads < 0 || threads > 1024) return out_of_range("simulation options", "threads", threads, "[0, 1024] (0: OpenMP default)");
  if (thread_probe_interval < 8)
    return out_of_range("simulation options", "thread_probe_interval", thread_probe_interval, ">= 8");
  if (team_exchange != TeamExchange::kAutomatic && team_exchange != TeamExchange::kInPlace &&
      team_exchange != TeamExchange::kMirror)
    return out_of_range("simulation options", "team_exchange", static_cast<int>(team_exchange),
                        "0 (automatic), 1 (in place) or 2 (the first thread's copy)");
  if (!(max_overlap_ratio > 0 && max_overlap_ratio <= 1))
    return out_of_range("simulation options", "max_overlap_ratio", max_overlap_ratio, "(0, 1]");
  if (!(max_step_travel_ratio > 0 && max_step_travel_ratio <= 1))
    return out_of_range("simulation options", "max_step_travel_ratio", max_step_travel_ratio, "(0, 1]");
  return Status::Ok();
}

Result<Simulation> Simulation::create(Particles particles, PeriodicCell cell, ContactModel model,
                                      SimulationOptions options, PairTable history) {
  if (Status s = model.validate(); !s) return s;
  if (Status s = options.validate(); !s) return s;
  if (Status s = particles.validate(); !s) return s;
  if (particles.size() == 0) return Status::Invalid("simulation needs at least one particle");
  for (int k = 0; k < 3; ++k)
    if (!(std::isfinite(cell.length[k]) && cell.length[k] > 0))
      return Status::Invalid("periodic cell: edge lengths must be positive and finite");
  Simulation sim;
  sim.particles_ = std::move(particles);
  sim.cell_ = cell;
  sim.model_ = model;
  sim.options_ = options;
  for (std::size_t r = 0; r < history.size(); ++r) {
    if (history.i[r] >= history.j[r] || history.j[r] >= sim.particles_.size() ||
        (r > 0 && (history.i[r - 1] > history.i[r] || (history.i[r - 1] == history.i[r] && history.j[r - 1] >= history.j[r]))))
      return Status::Invalid("contact history: rows must be pairs i < j < N sorted by (i, j); row " + std::to_string(r) + " is not");
  }
  sim.pairs_ = std::move(history);
  if (Status s = sim.rebuild_list(); !s) return s;
  sim.update_timestep();
  return sim;
}

WorkerTeam* Simulation::team_workers() {
  return threaded_last_step_ ? &workers_.get(omp_get_max_threads()) : nullptr;
}

Status Simulation::rebuild_list() {
  const double skin = options_.skin_per_diameter * particles_.mean_diameter();
  // Once per rebuild, not every step: a pass over the radii is 0.4 % of a step at N = 10,000.
  min_radius_at_build_ = particles_.min_radius();
  mirror_fresh_ = false;  // the rows, hence the particles the first thread reads, change
  // On the team when the last step ran there (the table is the same either way).
  return neighbors_.rebuild(particles_, cell_, skin, pairs_, threaded_last_step_, team_workers());
}

void Simulation::update_timestep() {
  // On the team when the last step ran there (the same value either way).
  critical_ = critical_timestep(particles_, cell_, pairs_, model_, options_.timestep_method, threaded_last_step_,
                                team_workers());
  dt_ = options_.fixed_dt_s > 0 ? options_.fixed_dt_s : options_.dt_safety * critical_.dt_critical_s;
  steps_since_timestep_ = 0;
}

void Simulation::refresh_timestep() { update_timestep(); }

void Simulation::disable_adhesion() {
  adhesion_on_ = false;
  pairs_.clear_adhesion();
}

Status Simulation::set_model(const ContactModel& model) {
  if (Status s = model.validate(); !s) return s;
  model_ = model;
  update_timestep();
  return Status::Ok();
}

Status Simulation::set_options(const SimulationOptions& options) {
  if (Status s = options.validate(); !s) return s;
  // Only what the time step is made of refreshes it: a refresh restarts the update count
  // (timestep_interval), so an unconditional one shifted the time-step schedule, hence the
  // trajectory, when only the threading mode changed (bench_step --adaptive 0).
  const bool new_dt = options.dt_safety != options_.dt_safety || options.timestep_method != options_.timestep_method ||
                      options.fixed_dt_s != options_.fixed_dt_s;
  options_ = options;
  if (new_dt) update_timestep();
  return Status::Ok();
}

Status Simulation::set_damping(double damping) {
  if (!(damping >= 0 && damping < 1)) return out_of_range("simulation options", "damping", damping, "[0, 1)");
  options_.damping = damping;
  return Status::Ok();
}

void Simulation::stop_motion() {
  for (auto& v : particles_.velocity) v = {};
  for (auto& w : particles_.angular_velocity) w = {};
  mirror_fresh_ = false;
}

int Simulation::step_modes(StepMode (&modes)[3]) const {
  const int threads = omp_get_max_threads();
  if (threads < 2 || pairs_.size() < options_.min_rows_for_threads) {
    modes[0] = StepMode::kOneThread;
    return 1;
  }
  int n = 0;
  if (options_.adaptive_threads) modes[n++] = StepMode::kOneThread;
  const TeamExchange e = threads == 2 ? options_.team_exchange : TeamExchange::kInPlace;  // the copy: two threads
  if (e != TeamExchange::kMirror) modes[n++] = StepMode::kTeamInPlace;
  if (e != TeamExchange::kInPlace) modes[n++] = StepMode::kTeamMirror;
  return n;
}

Status Simulation::step() {
  if (options_.threads > 0) omp_set_num_threads(options_.threads);
  // Threads where they win: above min_rows_for_threads, either always, or (adaptive) in the mode
  // the last probe found faster; on two threads, the same for the two ways of sharing the
  // particles at their boundary (TeamExchange). A probe runs kProbeSteps steps in each mode
  // open to it (step_modes: one thread, the team in place, the team with the first thread's
  // copy) every thread_probe_interval steps, times the last of each mode's steps (after
  // kProbeWarmup) and keeps the fastest mode; between probes every team
  // step is timed too, and the team is given up as soon as its steps are slower than the
  // one-thread ones (another job took a core). Every mode gives the same bits.
  StepMode modes[3];
  const int mode_count = step_modes(modes);
  if (mode_count > 1 && probe_index_ < 0 && steps_ >= next_thread_probe_) probe_index_ = 0;
  if (probe_index_ >= mode_count * kProbeSteps) probe_index_ = -1;  // fewer modes than when it began
  const bool probing = mode_count > 1 && probe_index_ >= 0;
  StepMode mode = modes[0];
  if (probing) {
    mode = modes[probe_index_ / kProbeSteps];
  } else if (mode_count > 1) {
    mode = std::find(modes, modes + mode_count, preferred_) != modes + mode_count ? preferred_ : modes[mode_count - 1];
  }
  const bool threaded = mode != StepMode::kOneThread;
  const bool timed = probing || (threaded && options_.adaptive_threads && mode_count > 1);
  threaded_last_step_ = threaded;
  threaded_steps_ += threaded ? 1 : 0;
  const auto t_start = timed ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
  // The contact pass, then the integrator, in one run of the simulation's WorkerTeam
  // (worker_team.hpp: no system call on the way in or out, where an OpenMP region makes one at
  // each end) with a barrier between them (a join and a fork cost ~5 µs more of a 230 µs step
  // on two threads at N = 10,000). The pass also sums each particle's resultant (forces.hpp),
  // so the integrator need not gather. Every thread reduces the pass's blocks after the barrier
  // (the same sum on each) and advances only if the forces are sound; otherwise the step
  // returns the error below with the particles where they were (the blocks the second thread
  // advanced before the barrier put back).
  ContactPassTeam pass(model_, adhesion_on_, particles_, cell_, dt_, pairs_, threaded, force_workspace_);
  AdvanceTeam advance(particles_, pairs_, cell_, dt_, options_.damping, neighbors_.position_at_build(),
                      neighbors_.length_at_build(), threaded, &force_workspace_, &force_workspace_.mirror);
  // The first thread's copy where both parts run on two threads (a pass of one reduction block
  // runs on one thread).
  const bool mirrored =
      mode == StepMode::kTeamMirror && pass.team() && advance.team() && omp_get_max_threads() == 2;
  mirrored_steps_ += mirrored ? 1 : 0;
  if (mirrored && (!mirror_fresh_ || force_workspace_.mirror.x.size() != particles_.size()))
    force_workspace_.mirror.refresh(particles_);
  force_workspace_.mirror.on = mirrored;
  mirror_fresh_ = false;  // until this step has kept it current
  // Why the pass's forces must not be integrated (empty: they may).
  auto unsound = [&](const ForcePassResult& f) {
    std::string why;
    const Sym3& st = f.stress_sum;
    if (!std::isfinite(st.xx + st.yy + st.zz + st.xy + st.xz + st.yz)) {
      why = "non-finite contact forces";
    } else if (f.max_overlap_ratio > options_.max_overlap_ratio) {
      std::ostringstream s;
      s << "overlap reached " << f.max_overlap_ratio << " of the smaller radius (limit " << options_.max_overlap_ratio
        << ")";
      why = s.str();
    }
    return why;
  };
  OneShotBarrier rows_done;  // not `omp barrier`: spin_wait.hpp
  auto pass_then_advance = [&](int t, int nt) {
    pass.run(t, nt);
    rows_done.arrive();
    // The second of two threads advances what it may until the first is done with its rows
    // (it does not wait for the second's block in hand: their particles are apart).
    if (pass.team()) advance.run_early(t, nt, pass.first_blocks_done(), rows_done.arrivals(), nt);
    rows_done.wait(nt);
    if (unsound(pass.result()).empty()) advance.run(t, nt);
    else advance.undo(t);
  };
  run_on_team(pass.team() || advance.team(), team_workers(), pass_then_advance);  // nothing to start on one thread
  pass.finish();
  last_forces_ = pass.result();
  const double rmin = min_radius_at_build_;
  auto diverged = [&](const std::string& what) {
    std::ostringstream s;
    s << "simulation diverged at step " << steps_ << " (t = " << time_ << " s): " << what
      << "; likely cause: a time step too large for the contact stiffness (dt = " << dt_
      << " s, eq. 20 bound = " << critical_.dt_critical_s << " s, safety " << options_.dt_safety
      << ") or loading far too fast";
    return Status::Error(ErrorCode::kDiverged, s.str());
  };
  if (const std::string why = unsound(last_forces_); !why.empty()) return diverged(why);
  last_integration_ = advance.finish();
  // The copy holds this step's state if both parts ran on the two threads with it.
  mirror_fresh_ = mirrored;
  if (timed) {  // the two passes only: list rebuilds and time step updates are the same in every mode
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    if (probing) {
      probe_time_[probe_index_ / kProbeSteps][probe_index_ % kProbeSteps] = t;
      if (++probe_index_ == mode_count * kProbeSteps) {
        double best = 0;
        serial_step_s_ = 0;
        for (int m = 0; m < mode_count; ++m) {
          // The fastest of its counted steps: a step's noise here only adds (another job, an
          // interrupt), and the medians of 4 mistook the faster team way in a third of the probes.
          const double* counted = probe_time_[m] + kProbeWarmup;
          const double fastest = *std::min_element(counted, counted + (kProbeSteps - kProbeWarmup));
          // The team is given up against the one-thread steps' median, as before the team ways.
          if (modes[m] == StepMode::kOneThread) serial_step_s_ = median_of(counted, kProbeSteps - kProbeWarmup);
          if (m == 0 || fastest < best) {
            best = fastest;
            preferred_ = modes[m];
          }
        }
        slow_team_steps_ = 0;
        probe_index_ = -1;
        next_thread_probe_ = steps_ + static_cast<std::uint64_t>(options_.thread_probe_interval);
      }
    } else if (serial_step_s_ > 0) {
      slow_team_steps_ = t > serial_step_s_ ? slow_team_steps_ + 1 : 0;
      if (slow_team_steps_ >= kSlowStepsToGiveUp) preferred_ = StepMode::kOneThread;  // until the next probe
    }
  }
  if (!std::isfinite(last_integration_.kinetic_energy)) return diverged("non-finite velocities");
  const double travel = std::sqrt(last_integration_.max_speed2) * dt_;
  if (travel > options_.max_step_travel_ratio * rmin) {
    std::ostringstream s;
    s << "a particle moved " << travel / rmin << " of the smallest radius in one step (limit "
      << options_.max_step_travel_ratio << "): runaway kinetic energy";
    return diverged(s.str());
  }
  cell_.deform(dt_);
  time_ += dt_;
  ++steps_;
  if (neighbors_.needs_rebuild(last_integration_.max_displacement2, cell_)) {
    if (Status s = rebuild_list(); !s) return s;
    update_timestep();
  } else if (++steps_since_timestep_ >= options_.timestep_interval) {
    update_timestep();
  }
  return Status::Ok();
}

Status Simulation::run(std::uint64_t steps) {
  for (std::uint64_t k = 0; k < steps; ++k)
    if (Status s = step(); !s) return s;
  return Status::Ok();
}

Sym3 Simulation::stress() const {
  Sym3 s = last_forces_.stress_sum;
  s *= 1.0 / cell_.volume();
  return s;
}

Vec3 Simulation::stiffness_estimate() const { return (1.0 / cell_.volume()) * last_forces_.stiffness_sum; }

Measurements Simulation::measure() const {
  return grainfit::measure(particles_, cell_, pairs_, last_integration_.kinetic_energy);
}

}  // namespace grainfit
