#pragma once
// A loading path as a small controller around run_path's shared loop (paths.cpp): the loop
// steps, applies the servo, records by strain and ends at eps_a_max; a controller sets the
// servo's targets, may steer them after each step, checks each record, and says when its path
// has failed. One controller per path of the paper (§3, §4.2, Fig. 12).
#include <cstdint>
#include <deque>
#include <memory>
#include <utility>
#include <vector>

#include "grainfit/paths.hpp"
#include "grainfit/servo.hpp"

namespace grainfit::paths {

class PathController {
 public:
  virtual ~PathController() = default;
  /// The servo's targets at the start; `rate` (1/s) is the axial strain rate of the path.
  virtual void start(const Simulation& sim, CellServo& servo, double rate) = 0;
  /// After each step, before the servo acts (constant-q's approach to q and its plateau).
  virtual void steer(const Simulation&, CellServo&, double /*eps_a*/) {}
  /// The stage recorded in each history row.
  virtual int stage() const { return 0; }
  /// Whether to record at this step besides the strain schedule (the q plateau, where the
  /// strain barely moves).
  virtual bool record_by_step(std::uint64_t /*steps*/) const { return false; }
  /// At every record: an error ends the path; setting `failed` ends it as failed (liquefied).
  /// The servo's health it measures goes into `health` (max_servo_error, max_isochoric_error).
  virtual Status check(const HistoryRow& row, bool& failed, PathSummary& health) = 0;
  /// After each step's record: true when the path has failed now (a final record follows).
  virtual bool failed_now(double /*eps_a*/) const { return false; }
  /// The failure onset in a failed path's history.
  virtual const HistoryRow& failure_onset(const std::vector<HistoryRow>& history) const { return history.back(); }
};

/// Drained and constant-q loading (before the plateau): the stress servo must hold every
/// stress-controlled axis within max_confinement_error·Pc of its target, on average over the
/// records of the last DrainedOptions::window_eps of axial strain; otherwise the path ends with
/// an error that names the likely cause. Averaged, because a lost confinement persists (σ3 → 0
/// and stays) while a small sample's stress jumps at a rearrangement and recovers: 10.2 % for
/// one record of a 120-sphere sample at I = 1e-2 that was healthy before and after. Each record's
/// own error still goes into `health.max_servo_error`.
class ConfinementCheck {
 public:
  Status operator()(const PathOptions& o, const HistoryRow& row, PathSummary& health);

 private:
  std::deque<std::pair<double, double>> window_;  // (εa, servo error) of the recent records
  double sum_ = 0;                                // of the window's errors
};

/// Drained start (and constant-q's): lateral stresses at Pc, the axial rate `rate`, and the
/// lateral axes' servo started at the elastic response instead of at rest.
void start_drained(const PathOptions& o, const Simulation& sim, CellServo& servo, double rate);

/// The lateral strain rate (extension positive) that keeps σ3 constant under an axial
/// compression rate `rate` in an isotropic linear-elastic packing of contacts with ks/kn = αs,
/// under the affine assumption: ν·rate, ν = (1 − αs)/(4 + αs) (0.19 for Table 2's αs = 0.2).
double elastic_lateral_rate(double alpha_s, double rate);

std::unique_ptr<PathController> make_drained(const PathOptions& o);
std::unique_ptr<PathController> make_undrained(const PathOptions& o);
std::unique_ptr<PathController> make_constant_q(const PathOptions& o);

}  // namespace grainfit::paths
