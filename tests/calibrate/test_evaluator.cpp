// The evaluator: a diverging DEM run is a recorded, failed evaluation (never a crash), stored
// in the cache like any other and scored as infinitely bad; cache keys see every setting.
#include <gtest/gtest.h>

#include <filesystem>

#include "grainfit/calibrate/evaluator.hpp"
#include "grainfit/calibrate/metrics.hpp"

namespace grainfit::calibrate {
namespace {

namespace fs = std::filesystem;

CalibrationConfig small_config() {
  auto c = load_calibration_config(std::string(GRAINFIT_SOURCE_DIR) + "/data/table2-twin/sand.json");
  EXPECT_TRUE(c.ok()) << c.status().message();
  CalibrationConfig config = std::move(c).value();
  config.fidelity.n_particles = 120;
  config.fidelity.inertia_number = 1e-2;
  return config;
}

TEST(Evaluator, DivergingRunIsAFailedResultThatIsCached) {
  CalibrationConfig config = small_config();
  config.fidelity.dt_safety = 6.0;  // far beyond the eq. 20 bound: the run blows up
  const fs::path cache = fs::temp_directory_path() / ("grainfit_eval_" + std::to_string(::getpid()));
  fs::remove_all(cache);
  Evaluator e(config, cache.string());
  EvalRequest r;
  r.params = {0.2, 0.0, 30.0};
  r.test = &config.tests[0];
  r.stage = "test";
  const EvalResult bad = e.run({r})[0];
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("diverged"), std::string::npos) << bad.error;
  EXPECT_TRUE(std::isinf(residuals(bad, config.tests[0], config).objective));
  EXPECT_TRUE(fs::exists(cache / (bad.key + ".json")));
  // Asked again, it comes from the cache and is not rerun.
  Evaluator again(config, cache.string());
  const EvalResult cached = again.run({r})[0];
  EXPECT_TRUE(cached.from_cache);
  EXPECT_FALSE(cached.ok);
  EXPECT_EQ(again.new_evaluations(), 0);
  fs::remove_all(cache);
}

TEST(Evaluator, CacheKeyChangesWithEverySetting) {
  CalibrationConfig config = small_config();
  Evaluator e(config, "/nonexistent");
  EvalRequest r;
  r.params = {0.2, 0.1, 30.0};
  r.test = &config.tests[0];
  r.knob = DensityKnob{200.0, 5.0};
  const std::string base = e.key_of(r);
  EvalRequest other = r;
  other.params.knob = 0.1000001;
  EXPECT_NE(e.key_of(other), base);
  other = r;
  other.seed = 2;
  EXPECT_NE(e.key_of(other), base);
  CalibrationConfig finer = config;
  finer.fidelity.inertia_number = 1e-3;
  Evaluator f(finer, "/nonexistent");
  EXPECT_NE(f.key_of(r), base);
  CalibrationConfig slow = config;
  slow.fidelity.compaction_strain_rate_per_s = 0.1;
  Evaluator g(slow, "/nonexistent");
  EXPECT_NE(g.key_of(r), base);
  EXPECT_EQ(e.key_of(r), base);  // and is stable
  // A run is keyed by the preparation it makes, not by the knob that names it: σA = 20 kPa is
  // k = 0.1 of 200 kPa or k = 0.2 of 100 kPa.
  other = r;
  other.knob.sigmaA_max_kPa = 100.0;
  other.params.knob = 0.2;
  EXPECT_EQ(e.key_of(other), base);
  other = r;
  other.prepare_only = true;
  EXPECT_NE(e.key_of(other), base);
  // The shear's inertia number does not reach the preparation: a preparation-only run keeps its
  // key (and its cached result) when only fidelity.inertia_number changes; its other settings
  // still count.
  EXPECT_EQ(f.key_of(other), e.key_of(other));
  EXPECT_NE(g.key_of(other), e.key_of(other));
}

// fidelity.compaction_strain_rate_per_s reaches the preparation: at 0.1 /s (the YADE twin's
// rate) compaction from the cloud's solid fraction 0.25 needs a log strain of about 0.3 per
// axis, i.e. about 3 s of simulated time, against a few tenths of a second at the default
// rates (I = 1e-2, then 1e-3 at Pc = 200 kPa: 2.2 /s, then 0.22 /s). The step counts differ
// accordingly; a factor 3 leaves a wide margin.
TEST(Evaluator, CompactionRateReachesThePreparation) {
  CalibrationConfig fast = small_config();
  CalibrationConfig slow = fast;
  slow.fidelity.compaction_strain_rate_per_s = 0.1;
  EvalRequest r;
  r.params = {0.2, 0.0, 30.0};
  r.stage = "test";
  const fs::path cache = fs::temp_directory_path() / ("grainfit_rate_" + std::to_string(::getpid()));
  fs::remove_all(cache);
  Evaluator ef(fast, (cache / "fast").string()), es(slow, (cache / "slow").string());
  r.test = &fast.tests[0];
  const EvalResult a = ef.run({r})[0];
  r.test = &slow.tests[0];
  const EvalResult b = es.run({r})[0];
  ASSERT_TRUE(a.ok) << a.error;
  ASSERT_TRUE(b.ok) << b.error;
  EXPECT_GT(b.steps, 3 * a.steps) << "default " << a.steps << " steps, 0.1 /s " << b.steps << " steps";
  fs::remove_all(cache);
}

// A shear whose preparation this evaluator made for an earlier run (here the preparation-only
// run at its point, as the density stages ask) starts from a copy of that sample
// (prepared_cache.hpp). Its result must be the one a fresh evaluator computes, bit for bit: the
// copy carries the whole state. Lubricated (k = −0.5: φc,comp 17.5° during compaction, φc after),
// so the copy also carries the model's switch back to φc.
TEST(Evaluator, ShearFromAReusedPreparationIsTheFreshRunBitForBit) {
  CalibrationConfig config = small_config();
  config.fidelity.seeds_per_point = 1;
  const fs::path cache = fs::temp_directory_path() / ("grainfit_reuse_" + std::to_string(::getpid()));
  fs::remove_all(cache);
  EvalRequest shear;
  shear.params = {0.2, -0.5, 30.0};
  shear.test = &config.tests[0];
  shear.knob = DensityKnob{200.0, 5.0};
  shear.stage = "test";
  EvalRequest prep = shear;
  prep.prepare_only = true;
  Evaluator reusing(config, (cache / "reusing").string());
  const EvalResult p = reusing.run({prep})[0];
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(reusing.reused_preparations(), 0);
  const EvalResult again = reusing.run({shear})[0];
  EXPECT_EQ(reusing.reused_preparations(), 1);
  Evaluator fresh(config, (cache / "fresh").string());
  const EvalResult first = fresh.run({shear})[0];
  EXPECT_EQ(fresh.reused_preparations(), 0);
  ASSERT_TRUE(again.ok) << again.error;
  ASSERT_TRUE(first.ok) << first.error;
  EXPECT_EQ(again.n0, p.n0);
  EXPECT_EQ(again.n0, first.n0);
  EXPECT_EQ(again.n_after_compaction, first.n_after_compaction);
  EXPECT_EQ(again.steps, first.steps);
  EXPECT_EQ(again.phi_peak_deg, first.phi_peak_deg);
  EXPECT_EQ(again.q_peak_kPa, first.q_peak_kPa);
  EXPECT_EQ(again.eps_a_pct, first.eps_a_pct);
  EXPECT_EQ(again.q_kPa, first.q_kPa);
  EXPECT_EQ(again.eps_v_pct, first.eps_v_pct);
  EXPECT_EQ(again.p_kPa, first.p_kPa);
  EXPECT_GT(again.q_kPa.size(), 10u);
  fs::remove_all(cache);
}

TEST(Evaluator, KnobMapsToAdhesionOrLubrication) {
  DensityKnob k{200.0, 5.0};
  EXPECT_DOUBLE_EQ(knob_to_preparation(k, {0.2, 0.5, 30}).sigmaA_kPa, 100.0);
  EXPECT_DOUBLE_EQ(knob_to_preparation(k, {0.2, 0.5, 30}).phi_c_comp_deg, 30.0);
  EXPECT_DOUBLE_EQ(knob_to_preparation(k, {0.2, -1.0, 30}).phi_c_comp_deg, 5.0);
  EXPECT_DOUBLE_EQ(knob_to_preparation(k, {0.2, -0.5, 30}).phi_c_comp_deg, 17.5);
  EXPECT_DOUBLE_EQ(knob_to_preparation(k, {0.2, 0.0, 30}).sigmaA_kPa, 0.0);
}

}  // namespace
}  // namespace grainfit::calibrate
