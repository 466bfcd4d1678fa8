// Drained triaxial compression (§3): lateral stresses held at Pc by the servo, constant axial
// strain rate.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "controller.hpp"

namespace grainfit::paths {

Status ConfinementCheck::operator()(const PathOptions& o, const HistoryRow& r, PathSummary& health) {
  health.max_servo_error = std::max(health.max_servo_error, r.servo_error);
  window_.emplace_back(r.eps_a, r.servo_error);
  sum_ += r.servo_error;
  while (window_.size() > 1 && window_.front().first < r.eps_a - o.drained.window_eps) {
    sum_ -= window_.front().second;
    window_.pop_front();
  }
  const double mean = sum_ / static_cast<double>(window_.size());
  if (mean <= o.drained.max_confinement_error) return Status::Ok();
  std::ostringstream s;
  s << path_name(o.kind) << " path lost its confinement at eps_a = " << 100 * r.eps_a << " %: the stress servo is "
    << 100 * mean << " % of Pc off its target over the last " << 100 * o.drained.window_eps
    << " % of axial strain (tolerance " << 100 * o.drained.max_confinement_error << " %; sigma3 = " << r.sigma3_Pa / 1e3
    << " kPa against Pc = " << o.Pc_Pa / 1e3 << " kPa, coordination " << r.coordination
    << "). Likely cause: the sample collapsed faster than the lateral servo may strain it; "
       "a denser preparation, a larger sample or a larger lateral_cap_inertia_number avoids it";
  return Status::Error(ErrorCode::kNotConverged, s.str());
}

double elastic_lateral_rate(double alpha_s, double rate) { return (1 - alpha_s) / (4 + alpha_s) * rate; }

// Without the preset the PI control starts from zero lateral rate and needs an error to build
// it: at I = 1e-2 that start transient was 5.5 % of Pc at 200 kPa and 8.5 % at 50 kPa (dense,
// N = 2,000), against 0.5 % at I = 1e-3 (experiments/results/fidelity).
void start_drained(const PathOptions& o, const Simulation& sim, CellServo& servo, double rate) {
  servo.axes() = {AxisTarget{AxisControl::kStress, o.Pc_Pa}, AxisTarget{AxisControl::kStress, o.Pc_Pa},
                  AxisTarget{AxisControl::kStrainRate, -rate}};
  const double lateral = elastic_lateral_rate(sim.model().alpha_s, rate);
  servo.preset_rate(0, lateral);
  servo.preset_rate(1, lateral);
}

namespace {

class Drained final : public PathController {
 public:
  explicit Drained(const PathOptions& o) : o_(o) {}
  void start(const Simulation& sim, CellServo& servo, double rate) override { start_drained(o_, sim, servo, rate); }
  Status check(const HistoryRow& row, bool&, PathSummary& health) override { return confinement_(o_, row, health); }

 private:
  PathOptions o_;
  ConfinementCheck confinement_;
};

}  // namespace

std::unique_ptr<PathController> make_drained(const PathOptions& o) { return std::make_unique<Drained>(o); }

}  // namespace grainfit::paths
