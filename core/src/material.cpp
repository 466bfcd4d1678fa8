#include "grainfit/material.hpp"

#include <sstream>

namespace grainfit {
namespace {
bool finite_in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

}  // namespace

Status ContactModel::validate() const {
  if (!(std::isfinite(Ec_Pa) && Ec_Pa > 0)) return out_of_range("contact model", "Ec_Pa", Ec_Pa, "> 0");
  if (!finite_in(alpha_s, 0.0, 1e3)) return out_of_range("contact model", "alpha_s", alpha_s, "[0, 1000]");
  if (!finite_in(alpha_r, 0.0, 1e3)) return out_of_range("contact model", "alpha_r", alpha_r, "[0, 1000]");
  if (!finite_in(eta_r, 0.0, 1e3)) return out_of_range("contact model", "eta_r", eta_r, "[0, 1000]");
  if (!(std::isfinite(friction_angle_rad) && friction_angle_rad >= 0 &&
        friction_angle_rad < std::numbers::pi / 2))
    return out_of_range("contact model", "phi_c (deg)", rad_to_deg(friction_angle_rad), "[0, 90)");
  if (!finite_in(sigmaA_Pa, 0.0, 1e12)) return out_of_range("contact model", "sigmaA_Pa", sigmaA_Pa, "[0, 1e12]");
  if (!finite_in(alpha_tw, 0.0, 1e3)) return out_of_range("contact model", "alpha_tw", alpha_tw, "[0, 1000]");
  if (!std::isfinite(eta_tw)) return out_of_range("contact model", "eta_tw", eta_tw, "finite (negative: elastic)");
  return Status::Ok();
}

}  // namespace grainfit
