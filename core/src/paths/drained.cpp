// Drained triaxial compression (§3): lateral stresses held at Pc by the servo, constant axial
// strain rate.
#include <cmath>
#include <sstream>

#include "controller.hpp"

namespace grainfit::paths {

Status confinement_check(const PathOptions& o, const HistoryRow& r) {
  if (std::abs(r.sigma3_Pa - o.Pc_Pa) <= o.drained.max_confinement_error * o.Pc_Pa) return Status::Ok();
  std::ostringstream s;
  s << path_name(o.kind) << " path lost its confinement at eps_a = " << 100 * r.eps_a << " %: sigma3 = "
    << r.sigma3_Pa / 1e3 << " kPa against " << o.Pc_Pa / 1e3 << " kPa (coordination " << r.coordination
    << "). Likely cause: the sample collapsed faster than the lateral servo may strain it ("
    << o.lateral_rate_factor << " x the axial rate); a larger inertia number or a denser preparation avoids it";
  return Status::Error(ErrorCode::kNotConverged, s.str());
}

namespace {

class Drained final : public PathController {
 public:
  explicit Drained(const PathOptions& o) : o_(o) {}
  void start(CellServo& servo, double rate) override {
    servo.axes() = {AxisTarget{AxisControl::kStress, o_.Pc_Pa}, AxisTarget{AxisControl::kStress, o_.Pc_Pa},
                    AxisTarget{AxisControl::kStrainRate, -rate}};
  }
  Status check(const HistoryRow& row, bool&) override { return confinement_check(o_, row); }

 private:
  PathOptions o_;
};

}  // namespace

std::unique_ptr<PathController> make_drained(const PathOptions& o) { return std::make_unique<Drained>(o); }

}  // namespace grainfit::paths
