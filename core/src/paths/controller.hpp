#pragma once
// A loading path as a small controller around run_path's shared loop (paths.cpp): the loop
// steps, applies the servo, records by strain and ends at eps_a_max; a controller sets the
// servo's targets, may steer them after each step, checks each record, and says when its path
// has failed. One controller per path of the paper (§3, §4.2, Fig. 12).
#include <cstdint>
#include <memory>
#include <vector>

#include "grainfit/paths.hpp"
#include "grainfit/servo.hpp"

namespace grainfit::paths {

class PathController {
 public:
  virtual ~PathController() = default;
  /// The servo's targets at the start; `rate` (1/s) is the axial strain rate of the path.
  virtual void start(CellServo& servo, double rate) = 0;
  /// After each step, before the servo acts (constant-q's approach to q and its plateau).
  virtual void steer(const Simulation&, CellServo&, double /*eps_a*/) {}
  /// The stage recorded in each history row.
  virtual int stage() const { return 0; }
  /// Whether to record at this step besides the strain schedule (the q plateau, where the
  /// strain barely moves).
  virtual bool record_by_step(std::uint64_t /*steps*/) const { return false; }
  /// At every record: an error ends the path; setting `failed` ends it as failed (liquefied).
  virtual Status check(const HistoryRow& row, bool& failed) = 0;
  /// After each step's record: true when the path has failed now (a final record follows).
  virtual bool failed_now(double /*eps_a*/) const { return false; }
  /// The failure onset in a failed path's history.
  virtual const HistoryRow& failure_onset(const std::vector<HistoryRow>& history) const { return history.back(); }
};

/// Drained and constant-q loading (before the plateau): σ3 must stay within
/// max_confinement_error of Pc; otherwise the error names the likely cause.
Status confinement_check(const PathOptions& o, const HistoryRow& row);

std::unique_ptr<PathController> make_drained(const PathOptions& o);
std::unique_ptr<PathController> make_undrained(const PathOptions& o);
std::unique_ptr<PathController> make_constant_q(const PathOptions& o);

}  // namespace grainfit::paths
