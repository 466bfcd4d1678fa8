// Undrained triaxial compression (§4.2): isochoric, the lateral strain rates cancel the axial
// one exactly (εv = 0 to round-off); the effective path p′-q is recorded. Static liquefaction
// (p′ below a fraction of Pc) ends it as failed.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "controller.hpp"

namespace grainfit::paths {
namespace {

class Undrained final : public PathController {
 public:
  explicit Undrained(const PathOptions& o) : o_(o) {}
  void start(const Simulation&, CellServo& servo, double rate) override {
    servo.axes() = {AxisTarget{AxisControl::kStrainRate, 0.5 * rate}, AxisTarget{AxisControl::kStrainRate, 0.5 * rate},
                    AxisTarget{AxisControl::kStrainRate, -rate}};
  }
  Status check(const HistoryRow& row, bool& failed, PathSummary& health) override {
    health.max_isochoric_error = std::max(health.max_isochoric_error, std::abs(row.eps_v));
    if (std::abs(row.eps_v) > o_.undrained.max_isochoric_error) {
      std::ostringstream s;
      s << "undrained path is not isochoric at eps_a = " << 100 * row.eps_a << " %: |eps_v| = " << std::abs(row.eps_v)
        << " above the tolerance " << o_.undrained.max_isochoric_error;
      return Status::Error(ErrorCode::kNotConverged, s.str());
    }
    if (row.p_Pa < o_.undrained.liquefaction_fraction * o_.Pc_Pa) failed = true;  // no effective stress left
    return Status::Ok();
  }

 private:
  PathOptions o_;
};

}  // namespace

std::unique_ptr<PathController> make_undrained(const PathOptions& o) { return std::make_unique<Undrained>(o); }

}  // namespace grainfit::paths
