// The constant-q path (Fig. 12): drained loading to q, then both stresses controlled, q held
// while σ3 decreases at a constant rate, until the axial strain runs away (failure).
#include <algorithm>

#include "controller.hpp"

namespace grainfit::paths {
namespace {

class ConstantQ final : public PathController {
 public:
  explicit ConstantQ(const PathOptions& o) : o_(o), sigma3_target_(o.Pc_Pa) {}

  void start(const Simulation& sim, CellServo& servo, double rate) override {
    rate_ = rate;
    start_drained(o_, sim, servo, rate);
  }

  void steer(const Simulation& sim, CellServo& servo, double eps_a) override {
    const double q_target = o_.constant_q.q_target_Pa;
    const Sym3 st = sim.stress();
    const double q = st.zz - 0.5 * (st.xx + st.yy);
    auto& ax = servo.axes();
    if (stage_ == 0) {
      // Approach the plateau gently: the axial rate falls with the remaining gap to q, so the
      // switch to stress control does not start with an overshoot.
      const double gap = (q_target - q) / (0.2 * q_target);
      ax[2].value = -rate_ * std::clamp(gap, 0.05, 1.0);
    }
    if (stage_ == 0 && q >= q_target) {  // switch to the q plateau: both stresses controlled
      stage_ = 1;
      eps_a_plateau_ = eps_a;
      servo.options().max_strain_rate = 50 * rate_;
    }
    if (stage_ == 1) {
      const double unloading_rate = o_.constant_q.unloading_rate_factor * o_.Pc_Pa * rate_;  // Pa/s
      sigma3_target_ = std::max(0.0, sigma3_target_ - unloading_rate * sim.dt());
      ax = {AxisTarget{AxisControl::kStress, sigma3_target_}, AxisTarget{AxisControl::kStress, sigma3_target_},
            AxisTarget{AxisControl::kStress, sigma3_target_ + q_target}};
    }
  }

  int stage() const override { return stage_; }
  bool record_by_step(std::uint64_t steps) const override { return stage_ == 1 && steps % 1000 == 0; }
  // On the plateau the servo holds q while σ3 falls; failure is the sample running away from
  // it, which is the result, not a servo fault.
  Status check(const HistoryRow& row, bool&, PathSummary& health) override {
    return stage_ == 0 ? confinement_(o_, row, health) : Status::Ok();
  }
  bool failed_now(double eps_a) const override {
    return stage_ == 1 && eps_a - eps_a_plateau_ >= o_.constant_q.failure_strain;
  }

  // The last record before the axial strain rate on the plateau exceeded the loading rate of
  // the drained stage (creep before failure is far slower).
  const HistoryRow& failure_onset(const std::vector<HistoryRow>& history) const override {
    const HistoryRow* previous = nullptr;
    for (const HistoryRow& r : history) {
      if (r.stage != 1) continue;
      if (previous && r.time_s > previous->time_s && (r.eps_a - previous->eps_a) / (r.time_s - previous->time_s) > rate_)
        return *previous;
      previous = &r;
    }
    return history.back();
  }

 private:
  PathOptions o_;
  ConfinementCheck confinement_;
  double rate_ = 0;           // 1/s, axial strain rate of the drained stage
  int stage_ = 0;             // 0 drained loading, 1 q held
  double sigma3_target_;      // Pa
  double eps_a_plateau_ = 0;  // axial strain where q was reached
};

}  // namespace

std::unique_ptr<PathController> make_constant_q(const PathOptions& o) { return std::make_unique<ConstantQ>(o); }

}  // namespace grainfit::paths
