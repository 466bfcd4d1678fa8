#pragma once
// An evaluation request as a message, for the MPI pool: rank 0 sends it, a worker rebuilds the
// request against its own copy of the same config (every rank parses the same sand.json) and
// returns the result as to_json_text(EvalResult). Doubles travel as their bit patterns, so the
// worker runs exactly the parameters rank 0 asked for.
#include <string>

#include "grainfit/calibrate/evaluator.hpp"

namespace grainfit::calibrate {

/// False when the request's test is not one of config.tests (it cannot be named by index).
bool can_send(const EvalRequest& r, const CalibrationConfig& config);
std::string request_to_text(const EvalRequest& r, const CalibrationConfig& config);
/// The request's test points into `config.tests`.
Result<EvalRequest> request_from_text(const std::string& text, const CalibrationConfig& config);

}  // namespace grainfit::calibrate
