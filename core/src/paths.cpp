#include "grainfit/paths.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "grainfit/preparation.hpp"
#include "grainfit/servo.hpp"
#include "paths/controller.hpp"

namespace grainfit {
namespace {

HistoryRow record(const Simulation& sim, const CellServo& servo, double Pc_Pa, int stage, double wall) {
  const Measurements m = sim.measure();
  HistoryRow r;
  r.eps_a = m.strain.z;
  r.eps_v = m.eps_v;
  r.q_Pa = m.q_Pa;
  r.p_Pa = m.p_Pa;
  r.sigma1_Pa = m.sigma_axial_Pa;
  r.sigma3_Pa = m.sigma_lateral_Pa;
  r.porosity = m.porosity;
  r.coordination = m.coordination;
  r.mechanical_coordination = m.mechanical_coordination;
  r.unbalanced_force = m.unbalanced_force;
  r.inertia_number = m.inertia_number;
  r.time_s = sim.time();
  r.wall_s = wall;
  r.step = sim.step_count();
  r.stage = stage;
  const Vec3 sigma = m.stress_Pa.diagonal();
  for (int k = 0; k < 3; ++k)
    if (servo.axes()[k].control == AxisControl::kStress)
      r.servo_error = std::max(r.servo_error, std::abs(sigma[k] - servo.axes()[k].value) / Pc_Pa);
  return r;
}

}  // namespace

const char* path_name(PathKind kind) {
  switch (kind) {
    case PathKind::kDrained: return "drained";
    case PathKind::kUndrained: return "undrained";
    case PathKind::kConstantQ: return "constant_q";
  }
  return "?";
}

Status DrainedOptions::validate() const {
  if (!(max_confinement_error > 0 && max_confinement_error <= 1))
    return out_of_range("loading path", "max_confinement_error", max_confinement_error, "(0, 1]");
  if (!(window_eps >= 0 && window_eps <= 0.1)) return out_of_range("loading path", "window_eps", window_eps, "[0, 0.1]");
  return Status::Ok();
}

Status UndrainedOptions::validate() const {
  if (!(liquefaction_fraction >= 0 && liquefaction_fraction < 1))
    return out_of_range("loading path", "liquefaction_fraction", liquefaction_fraction, "[0, 1)");
  if (!(max_isochoric_error > 0 && max_isochoric_error < 1))
    return out_of_range("loading path", "max_isochoric_error", max_isochoric_error, "(0, 1)");
  return Status::Ok();
}

Status ConstantQOptions::validate() const {
  if (!(q_target_Pa > 0 && std::isfinite(q_target_Pa))) return out_of_range("loading path", "q_target_Pa", q_target_Pa, "> 0");
  if (!(unloading_rate_factor > 0)) return out_of_range("loading path", "unloading_rate_factor", unloading_rate_factor, "> 0");
  if (!(failure_strain > 0 && failure_strain < 1)) return out_of_range("loading path", "failure_strain", failure_strain, "(0, 1)");
  return Status::Ok();
}

Status PathOptions::validate() const {
  if (!(std::isfinite(Pc_Pa) && Pc_Pa > 0)) return out_of_range("loading path", "Pc_Pa", Pc_Pa, "> 0");
  if (!(inertia_number > 0 && inertia_number <= 1)) return out_of_range("loading path", "inertia_number", inertia_number, "(0, 1]");
  if (!(eps_a_max > 0 && eps_a_max <= 1)) return out_of_range("loading path", "eps_a_max", eps_a_max, "(0, 1]");
  if (!(damping >= 0 && damping < 1)) return out_of_range("loading path", "damping", damping, "[0, 1)");
  if (!(record_every_eps > 0 && record_every_eps <= 0.1)) return out_of_range("loading path", "record_every_eps", record_every_eps, "(0, 0.1]");
  if (!(lateral_rate_factor > 0 && lateral_rate_factor <= 1e6)) return out_of_range("loading path", "lateral_rate_factor", lateral_rate_factor, "(0, 1e6]");
  if (!(lateral_cap_inertia_number >= 0 && lateral_cap_inertia_number <= 1))
    return out_of_range("loading path", "lateral_cap_inertia_number", lateral_cap_inertia_number, "[0, 1]");
  switch (kind) {
    case PathKind::kDrained: return drained.validate();
    case PathKind::kUndrained: return undrained.validate();
    case PathKind::kConstantQ:
      if (Status st = drained.validate(); !st) return st;
      return constant_q.validate();
  }
  return Status::Ok();
}

PathSummary summarise(const std::vector<HistoryRow>& h, double residual_from_eps) {
  PathSummary s;
  if (h.empty()) return s;
  s.n0 = h.front().porosity;
  double s1 = 0, s3 = 0;
  int n = 0;
  for (const HistoryRow& r : h) {
    const double phi = mobilised_friction_deg(r.sigma1_Pa, r.sigma3_Pa);
    if (phi > s.phi_peak_deg) {
      s.phi_peak_deg = phi;
      s.eps_a_at_peak = r.eps_a;
    }
    s.q_peak_Pa = std::max(s.q_peak_Pa, r.q_Pa);
    s.max_contraction = std::max(s.max_contraction, r.eps_v);
    if (r.eps_a >= residual_from_eps) {
      s1 += r.sigma1_Pa;
      s3 += r.sigma3_Pa;
      ++n;
    }
  }
  s.phi_residual_deg = n > 0 ? mobilised_friction_deg(s1 / n, s3 / n) : std::nan("");
  // Least-squares slope of εv against εa over the last 5 % of axial strain.
  const double end = h.back().eps_a;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (const HistoryRow& r : h) {
    if (r.eps_a < end - 0.05) continue;
    sx += r.eps_a;
    sy += r.eps_v;
    sxx += r.eps_a * r.eps_a;
    sxy += r.eps_a * r.eps_v;
    ++m;
  }
  const double den = m * sxx - sx * sx;
  s.dilatancy_end = (m >= 2 && den > 0) ? -(m * sxy - sx * sy) / den : 0.0;
  return s;
}

double lateral_rate_cap(const Particles& particles, const PathOptions& o, double axial_rate) {
  return std::max(o.lateral_rate_factor * axial_rate,
                  strain_rate_for_inertia(particles, o.lateral_cap_inertia_number, o.Pc_Pa));
}

namespace {

std::unique_ptr<paths::PathController> controller_for(const PathOptions& o) {
  switch (o.kind) {
    case PathKind::kDrained: return paths::make_drained(o);
    case PathKind::kUndrained: return paths::make_undrained(o);
    case PathKind::kConstantQ: return paths::make_constant_q(o);
  }
  return nullptr;
}

}  // namespace

// The loop every path shares: step, let the controller steer, apply the servo, record by strain
// (and by step where the controller asks), check each record, end at eps_a_max or on failure.
Result<PathResult> run_path(Simulation& sim, const PathOptions& o, double residual_from_eps,
                            const PathProgress& progress) {
  if (Status s = o.validate(); !s) return s;
  const auto t0 = std::chrono::steady_clock::now();
  auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  if (Status s = sim.set_damping(o.damping); !s) return s;
  sim.mutable_cell().reset_strain();
  const double rate = strain_rate_for_inertia(sim.particles(), o.inertia_number, o.Pc_Pa);  // 1/s

  const std::unique_ptr<paths::PathController> path = controller_for(o);
  if (!path) return Status::Invalid("loading path: unknown kind " + std::to_string(static_cast<int>(o.kind)));
  CellServo servo;
  ServoOptions so;
  so.max_strain_rate = lateral_rate_cap(sim.particles(), o, rate);
  servo.options() = so;
  path->start(sim, servo, rate);
  servo.apply(sim);

  PathResult result;
  auto record_now = [&] { result.history.push_back(record(sim, servo, o.Pc_Pa, path->stage(), wall())); };
  record_now();
  if (progress && !progress(result.history.back())) return Status::Error(ErrorCode::kNotConverged, "aborted");
  double next_record = o.record_every_eps;
  const std::uint64_t step_budget =
      static_cast<std::uint64_t>(50.0 * o.eps_a_max / (rate * sim.dt())) + 1000000;  // generous
  std::uint64_t steps = 0;
  bool failed = false;
  while (true) {
    if (Status s = sim.step(); !s) return s;
    ++steps;
    const double eps_a = sim.cell().log_strain().z;
    path->steer(sim, servo, eps_a);
    servo.apply(sim);
    bool done = eps_a >= o.eps_a_max;
    if (eps_a >= next_record || done || path->record_by_step(steps)) {
      next_record = eps_a + o.record_every_eps;
      record_now();
      const HistoryRow& r = result.history.back();
      if (progress && !progress(r)) return Status::Error(ErrorCode::kNotConverged, "loading path aborted by the caller");
      if (Status s = path->check(r, failed, result.summary); !s) return s;
      done = done || failed;
    }
    if (path->failed_now(eps_a)) {
      record_now();
      failed = done = true;
    }
    if (done) break;
    if (steps > step_budget) {
      std::ostringstream s;
      s << path_name(o.kind) << " path did not reach its end within " << step_budget << " steps (eps_a = " << eps_a
        << "); for constant-q, the sample may not fail under the requested q";
      return Status::Error(ErrorCode::kNotConverged, s.str());
    }
  }
  result.steps = steps;
  result.wall_time_s = wall();
  const PathSummary health = result.summary;  // what the checks measured
  result.summary = summarise(result.history, residual_from_eps);
  result.summary.max_servo_error = health.max_servo_error;
  result.summary.max_isochoric_error = health.max_isochoric_error;
  result.summary.failed = failed;
  if (failed) {
    const HistoryRow& onset = path->failure_onset(result.history);
    result.summary.failure_p_Pa = onset.p_Pa;
    result.summary.failure_q_Pa = onset.q_Pa;
    result.summary.failure_eps_a = onset.eps_a;
  }
  return result;
}

}  // namespace grainfit
