// The evaluation request as an MPI message: it rebuilds the very request (same cache key, every
// double to the bit), and a corrupt or foreign one is an error, not a crash.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "grainfit/calibrate/eval_message.hpp"

namespace grainfit::calibrate {
namespace {

CalibrationConfig twin() {
  auto c = load_calibration_config(std::string(GRAINFIT_SOURCE_DIR) + "/data/table2-twin/sand.json");
  EXPECT_TRUE(c.ok()) << c.status().message();
  return std::move(c).value();
}

TEST(EvalMessage, RequestRoundTripsToTheBit) {
  const CalibrationConfig config = twin();
  EvalRequest r;
  r.params = {0.1 + 0.2, -1.0 / 3.0, 25.000000000000004};
  r.test = &config.tests[2];
  r.knob = DensityKnob{123.456789, 5.5, -0.0, 1.0 / 7.0};
  r.seed = (1ull << 63) + 5;
  r.prepare_only = true;
  r.n_particles = 777;
  r.stage = "phi_c";
  r.group = "dense";
  ASSERT_TRUE(can_send(r, config));
  auto back = request_from_text(request_to_text(r, config), config);
  ASSERT_TRUE(back.ok()) << back.status().message();
  const EvalRequest& b = back.value();
  EXPECT_EQ(b.test, r.test);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(b.params.eta_r), std::bit_cast<std::uint64_t>(r.params.eta_r));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(b.params.knob), std::bit_cast<std::uint64_t>(r.params.knob));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(b.params.phi_c_deg), std::bit_cast<std::uint64_t>(r.params.phi_c_deg));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(b.knob.lo), std::bit_cast<std::uint64_t>(-0.0));
  EXPECT_EQ(b.knob.sigmaA_max_kPa, r.knob.sigmaA_max_kPa);
  EXPECT_EQ(b.knob.hi, r.knob.hi);
  EXPECT_EQ(b.seed, r.seed);
  EXPECT_TRUE(b.prepare_only);
  EXPECT_EQ(b.n_particles, 777u);
  EXPECT_EQ(b.stage, "phi_c");
  EXPECT_EQ(b.group, "dense");
  Evaluator e(config, "/nonexistent");
  EXPECT_EQ(e.key_of(b), e.key_of(r));
}

TEST(EvalMessage, ForeignOrCorruptRequestsAreErrors) {
  const CalibrationConfig config = twin();
  LabTest elsewhere = config.tests[0];
  EvalRequest r;
  r.test = &elsewhere;
  EXPECT_FALSE(can_send(r, config));
  r.test = &config.tests[0];
  std::string text = request_to_text(r, config);
  EXPECT_FALSE(request_from_text(text.substr(0, text.size() / 2), config).ok());
  const std::string at = "\"test\":0";
  ASSERT_NE(text.find(at), std::string::npos) << text;
  text.replace(text.find(at), at.size(), "\"test\":99");
  auto bad = request_from_text(text, config);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("test 99"), std::string::npos) << bad.status().message();
  // A worker answers an unreadable request with a failed result, never a crash.
  Evaluator e(config, "/nonexistent");
  auto result = eval_from_json_text(e.compute("not json"));
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_FALSE(result.value().ok);
  EXPECT_NE(result.value().error.find("corrupt evaluation request"), std::string::npos);
}

}  // namespace
}  // namespace grainfit::calibrate
