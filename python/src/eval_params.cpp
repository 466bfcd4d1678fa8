#include "eval_params.hpp"

#include <cmath>
#include <optional>

#include "grainfit/config/json_reader.hpp"
#include "grainfit/scene/scene.hpp"

namespace grainfit::python {
namespace {

using config::ObjectReader;
using config::Range;

/// A value that is one number for every group or an object {group: number}; absent groups (and
/// an absent key) get nullopt.
std::vector<std::optional<double>> per_group(ObjectReader& r, const nlohmann::json& doc, const char* key,
                                             Range allowed, const calibrate::CalibrationConfig& c) {
  std::vector<std::optional<double>> out(c.groups.size());
  if (!r.has(key)) return out;
  if (doc.at(key).is_object()) {
    ObjectReader g = r.object(key);
    for (std::size_t k = 0; k < c.groups.size(); ++k) out[k] = g.optional_number(c.groups[k].name, allowed);
  } else {
    const double v = r.number(key, allowed);
    for (auto& o : out) o = v;
  }
  return out;
}

}  // namespace

Result<std::vector<GroupParams>> read_eval_params(const std::string& text, const std::string& name,
                                                  const calibrate::CalibrationConfig& c) {
  auto json = config::parse_json_text(text, name);
  if (!json.ok()) return json.status();
  const nlohmann::json& doc = json.value();
  ObjectReader r(doc, name);
  const double eta_r = r.number("eta_r", Range::closed(0, 1e3));
  const double phi_c = r.number("phi_c_deg", Range::closed_open(0, 90));
  const auto knob = per_group(r, doc, "knob", Range::closed(-1, 1), c);
  const auto sigmaA_max = per_group(r, doc, "sigmaA_max_kPa", Range::open_closed(0, kMaxStress_kPa), c);
  const auto comp_min = per_group(r, doc, "phi_c_comp_min_deg", Range::closed_open(0, 90), c);
  const auto sigmaA = per_group(r, doc, "sigmaA_kPa", Range::closed(0, kMaxStress_kPa), c);
  const auto comp = per_group(r, doc, "phi_c_comp_deg", Range::closed_open(0, 90), c);
  if (Status s = r.finish(); !s) return s;
  const bool by_knob = doc.contains("knob") || doc.contains("sigmaA_max_kPa") || doc.contains("phi_c_comp_min_deg");
  const bool by_preparation = doc.contains("sigmaA_kPa") || doc.contains("phi_c_comp_deg");
  if (by_knob && by_preparation)
    return Status::Invalid(name + ": give the preparation either as 'knob' (with 'sigmaA_max_kPa', "
                           "'phi_c_comp_min_deg') or as 'sigmaA_kPa' / 'phi_c_comp_deg', not both");
  std::vector<GroupParams> out(c.groups.size());
  for (std::size_t g = 0; g < c.groups.size(); ++g) {
    GroupParams& p = out[g];
    p.params.eta_r = eta_r;
    p.params.phi_c_deg = phi_c;
    // The calibration's knob before its reachable scan: σA,max at the fit's bound (the scan
    // moves it to where n0 peaks), φc,comp,min at the fit's lower bound.
    p.knob.sigmaA_max_kPa = sigmaA_max[g].value_or(c.sigmaA_kPa.hi);
    p.knob.phi_c_comp_min_deg = comp_min[g].value_or(c.phi_c_comp_deg.lo);
    p.params.knob = knob[g].value_or(0.0);
    if (!by_preparation) continue;
    const std::string& group = c.groups[g].name;
    const bool adhesion = sigmaA[g] && *sigmaA[g] > 0;
    const bool lubrication = comp[g] && *comp[g] < phi_c;
    if (comp[g] && *comp[g] > phi_c)
      return Status::Invalid(name + ": key 'phi_c_comp_deg' of group '" + group + "' = " + std::to_string(*comp[g]) +
                             " is above phi_c_deg = " + std::to_string(phi_c) + "; lubrication lowers the friction");
    if (adhesion && lubrication)
      return Status::Invalid(name + ": group '" + group + "' has both adhesion (sigmaA_kPa > 0) and lubrication "
                             "(phi_c_comp_deg < phi_c_deg); a preparation uses one of them");
    // The knob that gives exactly this preparation (knob_to_preparation): k = 1 at σA,max = σA,
    // k = −1 at φc,comp,min = φc,comp.
    if (adhesion) {
      p.knob.sigmaA_max_kPa = *sigmaA[g];
      p.params.knob = 1;
    } else if (lubrication) {
      p.knob.phi_c_comp_min_deg = *comp[g];
      p.params.knob = -1;
    } else {
      p.params.knob = 0;
    }
  }
  return out;
}

}  // namespace grainfit::python
