#include "grainfit/calibrate/eval_message.hpp"

#include <bit>
#include <cstdint>
#include <nlohmann/json.hpp>

namespace grainfit::calibrate {
namespace {

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }
double from_bits(const nlohmann::json& j) { return std::bit_cast<double>(j.get<std::uint64_t>()); }

}  // namespace

bool can_send(const EvalRequest& r, const CalibrationConfig& config) {
  if (!r.test || config.tests.empty()) return false;
  const LabTest* first = config.tests.data();
  return r.test >= first && r.test < first + config.tests.size();
}

std::string request_to_text(const EvalRequest& r, const CalibrationConfig& config) {
  nlohmann::json j;
  j["test"] = static_cast<std::uint64_t>(r.test - config.tests.data());
  j["params"] = {bits(r.params.eta_r), bits(r.params.knob), bits(r.params.phi_c_deg)};
  j["knob"] = {bits(r.knob.sigmaA_max_kPa), bits(r.knob.phi_c_comp_min_deg), bits(r.knob.lo), bits(r.knob.hi)};
  j["seed"] = r.seed;
  j["prepare_only"] = r.prepare_only;
  j["n_particles"] = r.n_particles;
  j["stage"] = r.stage;
  j["group"] = r.group;
  return j.dump();
}

Result<EvalRequest> request_from_text(const std::string& text, const CalibrationConfig& config) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    EvalRequest r;
    const auto t = j.at("test").get<std::uint64_t>();
    if (t >= config.tests.size())
      return Status::Error(ErrorCode::kInvalidArgument, "evaluation request names test " + std::to_string(t) + " of " +
                                                            std::to_string(config.tests.size()));
    r.test = &config.tests[t];
    const auto& p = j.at("params");
    r.params = {from_bits(p.at(0)), from_bits(p.at(1)), from_bits(p.at(2))};
    const auto& k = j.at("knob");
    r.knob = {from_bits(k.at(0)), from_bits(k.at(1)), from_bits(k.at(2)), from_bits(k.at(3))};
    r.seed = j.at("seed").get<std::uint64_t>();
    r.prepare_only = j.at("prepare_only").get<bool>();
    r.n_particles = j.at("n_particles").get<std::size_t>();
    r.stage = j.at("stage").get<std::string>();
    r.group = j.at("group").get<std::string>();
    return r;
  } catch (const std::exception& e) {
    return Status::Error(ErrorCode::kInvalidArgument, std::string("corrupt evaluation request: ") + e.what());
  }
}

}  // namespace grainfit::calibrate
