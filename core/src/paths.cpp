#include "grainfit/paths.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "grainfit/preparation.hpp"
#include "grainfit/servo.hpp"

namespace grainfit {
namespace {

Status bad(const char* field, double v, const char* allowed) {
  std::ostringstream s;
  s << "loading path: " << field << " = " << v << " is out of range; allowed: " << allowed;
  return Status::Invalid(s.str());
}

HistoryRow record(const Simulation& sim, int stage, double wall) {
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

Status PathOptions::validate() const {
  if (!(std::isfinite(Pc_Pa) && Pc_Pa > 0)) return bad("Pc_Pa", Pc_Pa, "> 0");
  if (!(inertia_number > 0 && inertia_number <= 1)) return bad("inertia_number", inertia_number, "(0, 1]");
  if (!(eps_a_max > 0 && eps_a_max <= 1)) return bad("eps_a_max", eps_a_max, "(0, 1]");
  if (!(damping >= 0 && damping < 1)) return bad("damping", damping, "[0, 1)");
  if (!(record_every_eps > 0 && record_every_eps <= 0.1)) return bad("record_every_eps", record_every_eps, "(0, 0.1]");
  if (kind == PathKind::kConstantQ) {
    if (!(q_target_Pa > 0 && std::isfinite(q_target_Pa))) return bad("q_target_Pa", q_target_Pa, "> 0");
    if (!(unloading_rate_factor > 0)) return bad("unloading_rate_factor", unloading_rate_factor, "> 0");
    if (!(failure_strain > 0 && failure_strain < 1)) return bad("failure_strain", failure_strain, "(0, 1)");
  }
  if (!(liquefaction_fraction >= 0 && liquefaction_fraction < 1))
    return bad("liquefaction_fraction", liquefaction_fraction, "[0, 1)");
  if (!(lateral_rate_factor > 0 && lateral_rate_factor <= 1e6)) return bad("lateral_rate_factor", lateral_rate_factor, "(0, 1e6]");
  if (!(max_confinement_error > 0)) return bad("max_confinement_error", max_confinement_error, "> 0");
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

Result<PathResult> run_path(Simulation& sim, const PathOptions& o, double residual_from_eps,
                            const PathProgress& progress) {
  if (Status s = o.validate(); !s) return s;
  const auto t0 = std::chrono::steady_clock::now();
  auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  if (Status s = sim.set_damping(o.damping); !s) return s;
  sim.mutable_cell().reset_strain();
  const double rate = strain_rate_for_inertia(sim.particles(), o.inertia_number, o.Pc_Pa);  // 1/s

  CellServo servo;
  ServoOptions so;
  so.max_strain_rate = o.lateral_rate_factor * rate;
  servo.options() = so;
  auto& ax = servo.axes();
  switch (o.kind) {
    case PathKind::kDrained:
    case PathKind::kConstantQ:
      ax = {AxisTarget{AxisControl::kStress, o.Pc_Pa}, AxisTarget{AxisControl::kStress, o.Pc_Pa},
            AxisTarget{AxisControl::kStrainRate, -rate}};
      break;
    case PathKind::kUndrained:  // isochoric: the lateral rates cancel the axial one exactly
      ax = {AxisTarget{AxisControl::kStrainRate, 0.5 * rate}, AxisTarget{AxisControl::kStrainRate, 0.5 * rate},
            AxisTarget{AxisControl::kStrainRate, -rate}};
      break;
  }
  servo.apply(sim);

  PathResult result;
  result.history.push_back(record(sim, 0, 0.0));
  if (progress && !progress(result.history.back())) return Status::Error(ErrorCode::kNotConverged, "aborted");
  int stage = 0;
  double next_record = o.record_every_eps;
  double sigma3_target = o.Pc_Pa;
  double eps_a_plateau = 0;
  const double unloading_rate = o.unloading_rate_factor * o.Pc_Pa * rate;  // Pa/s
  const std::uint64_t step_budget =
      static_cast<std::uint64_t>(50.0 * o.eps_a_max / (rate * sim.dt())) + 1000000;  // generous
  std::uint64_t steps = 0;
  while (true) {
    if (Status s = sim.step(); !s) return s;
    ++steps;
    const double eps_a = sim.cell().log_strain().z;
    if (o.kind == PathKind::kConstantQ) {
      const Sym3 st = sim.stress();
      const double q = st.zz - 0.5 * (st.xx + st.yy);
      if (stage == 0) {
        // Approach the plateau gently: the axial rate falls with the remaining gap to q, so the
        // switch to stress control does not start with an overshoot.
        const double gap = (o.q_target_Pa - q) / (0.2 * o.q_target_Pa);
        ax[2].value = -rate * std::clamp(gap, 0.05, 1.0);
      }
      if (stage == 0 && q >= o.q_target_Pa) {  // switch to the q plateau: both stresses controlled
        stage = 1;
        eps_a_plateau = eps_a;
        servo.options().max_strain_rate = 50 * rate;
      }
      if (stage == 1) {
        sigma3_target = std::max(0.0, sigma3_target - unloading_rate * sim.dt());
        ax = {AxisTarget{AxisControl::kStress, sigma3_target}, AxisTarget{AxisControl::kStress, sigma3_target},
              AxisTarget{AxisControl::kStress, sigma3_target + o.q_target_Pa}};
      }
    }
    servo.apply(sim);
    bool done = eps_a >= o.eps_a_max;
    // Records by strain, and by step on the q plateau where the strain barely moves.
    if (eps_a >= next_record || done || (stage == 1 && steps % 1000 == 0)) {
      next_record = eps_a + o.record_every_eps;
      result.history.push_back(record(sim, stage, wall()));
      const HistoryRow& r = result.history.back();
      if (progress && !progress(r)) return Status::Error(ErrorCode::kNotConverged, "loading path aborted by the caller");
      if (o.kind != PathKind::kUndrained && stage == 0 &&
          std::abs(r.sigma3_Pa - o.Pc_Pa) > o.max_confinement_error * o.Pc_Pa) {
        std::ostringstream s;
        s << path_name(o.kind) << " path lost its confinement at eps_a = " << 100 * r.eps_a << " %: sigma3 = "
          << r.sigma3_Pa / 1e3 << " kPa against " << o.Pc_Pa / 1e3 << " kPa (coordination " << r.coordination
          << "). Likely cause: the sample collapsed faster than the lateral servo may strain it ("
          << o.lateral_rate_factor << " x the axial rate); a larger inertia number or a denser preparation avoids it";
        return Status::Error(ErrorCode::kNotConverged, s.str());
      }
      if (o.kind == PathKind::kUndrained && r.p_Pa < o.liquefaction_fraction * o.Pc_Pa) {
        result.summary.failed = true;  // static liquefaction: no effective stress left
        done = true;
      }
    }
    if (o.kind == PathKind::kConstantQ && stage == 1 && eps_a - eps_a_plateau >= o.failure_strain) {
      result.history.push_back(record(sim, stage, wall()));
      result.summary.failed = true;
      done = true;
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
  result.summary = [&] {
    PathSummary s = summarise(result.history, residual_from_eps);
    s.failed = result.summary.failed;
    return s;
  }();
  if (result.summary.failed) {
    // Failure onset, constant-q: the last record before the axial strain rate on the plateau
    // exceeded the loading rate of the drained stage (creep before failure is far slower).
    const HistoryRow* onset = &result.history.back();
    if (o.kind == PathKind::kConstantQ) {
      const HistoryRow* previous = nullptr;
      for (const HistoryRow& r : result.history) {
        if (r.stage != 1) continue;
        if (previous && r.time_s > previous->time_s &&
            (r.eps_a - previous->eps_a) / (r.time_s - previous->time_s) > rate) {
          onset = previous;
          break;
        }
        previous = &r;
      }
    }
    result.summary.failure_p_Pa = onset->p_Pa;
    result.summary.failure_q_Pa = onset->q_Pa;
    result.summary.failure_eps_a = onset->eps_a;
  }
  return result;
}

}  // namespace grainfit
