#pragma once
// The parameters of one calibration evaluation as Python gives them (a dict, read as JSON with
// the same strict reader as the config files): the shared contact parameters and, per density
// group, the preparation as a knob or as σA / φc,comp directly.
#include <string>
#include <vector>

#include "grainfit/calibrate/config.hpp"
#include "grainfit/calibrate/evaluator.hpp"

namespace grainfit::python {

/// What one group's tests run with: Params (its knob k) and the knob's scale.
struct GroupParams {
  calibrate::Params params;
  calibrate::DensityKnob knob;
};

/// Reads `text` (a JSON object) for the groups of `config`; messages name `name` and the key:
///   eta_r, phi_c_deg                      the contact parameters (ηr ≥ 0, φc in degrees)
///   knob: k | {group: k}                  k ∈ [−1, 1]; > 0 adhesion, < 0 lubrication, 0 plain
///   sigmaA_max_kPa: v | {group: v}        σA at k = 1 (default: the config's fit.sigmaA_kPa upper end)
///   phi_c_comp_min_deg: v | {group: v}    φc,comp at k = −1 (default: fit.phi_c_comp_deg lower end)
/// or, instead of the knob, the preparation itself:
///   sigmaA_kPa: v | {group: v}            adhesion during compaction
///   phi_c_comp_deg: v | {group: v}        lubricated friction during compaction (≤ φc)
/// One GroupParams per config.groups entry, in order.
Result<std::vector<GroupParams>> read_eval_params(const std::string& text, const std::string& name,
                                                  const calibrate::CalibrationConfig& config);

}  // namespace grainfit::python
