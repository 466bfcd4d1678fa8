// fidelity.seeds_per_point: derived seeds, the mean of a point's runs, and the evaluator that
// expands a request into its runs (each cached on its own) and returns their mean.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <unistd.h>

#include "grainfit/calibrate/evaluator.hpp"
#include "grainfit/calibrate/seed_mean.hpp"

namespace grainfit::calibrate {
namespace {

namespace fs = std::filesystem;

EvalResult run_with(double n0, std::vector<double> eps, std::vector<double> q) {
  EvalResult r;
  r.ok = true;
  r.key = "k";
  r.n0 = n0;
  r.phi_peak_deg = 10 * n0;
  r.wall_s = 1;
  r.steps = 10;
  r.eps_a_pct = eps;
  r.q_kPa = q;
  r.eps_v_pct = std::vector<double>(eps.size(), 1.0);
  r.p_kPa = std::vector<double>(eps.size(), 100.0);
  return r;
}

TEST(SeedMean, DerivedSeedsStartAtTheAskedSeedAndStayClearOfTheStagesSeeds) {
  EXPECT_EQ(sub_seed(7, 0), 7u);
  EXPECT_EQ(sub_seed(7, 1), 7u + (1ull << 32));
  EXPECT_EQ(sub_seed(7, 2), 7u + (2ull << 32));
  // The stages use sample.seed + 0..20: no derived seed of one is another's plain seed.
  for (std::uint64_t s = 1; s <= 21; ++s)
    for (int j = 1; j < 8; ++j)
      for (std::uint64_t t = 1; t <= 21; ++t) EXPECT_NE(sub_seed(s, j), t);
}

TEST(SeedMean, AveragesMetricsAndCurvesOnTheFirstRunsGrid) {
  // The second run's grid is offset: its values are interpolated onto the first's.
  const EvalResult a = run_with(0.40, {0, 1, 2}, {0, 10, 20});
  const EvalResult b = run_with(0.44, {0, 0.5, 1.5, 2.5}, {0, 30, 30, 50});
  const EvalResult m = mean_of_seeds({a, b});
  EXPECT_TRUE(m.ok);
  EXPECT_DOUBLE_EQ(m.n0, 0.42);
  EXPECT_DOUBLE_EQ(m.phi_peak_deg, 4.2);
  ASSERT_EQ(m.eps_a_pct, a.eps_a_pct);
  ASSERT_EQ(m.q_kPa.size(), 3u);
  EXPECT_DOUBLE_EQ(m.q_kPa[0], 0);
  EXPECT_DOUBLE_EQ(m.q_kPa[1], (10 + 30) / 2.0);  // b at εa = 1: between 0.5 and 1.5, q = 30
  EXPECT_DOUBLE_EQ(m.q_kPa[2], (20 + 40) / 2.0);  // b at εa = 2: half-way from 30 to 50
  EXPECT_DOUBLE_EQ(m.wall_s, 2);
  EXPECT_EQ(m.steps, 20u);
  EXPECT_NE(m.key, a.key);
}

TEST(SeedMean, OneFailedRunFailsThePointWithItsError) {
  EvalResult a = run_with(0.40, {0, 1}, {0, 1});
  EvalResult b = a;
  b.ok = false;
  b.seed = 99;
  b.error = "diverged";
  const EvalResult m = mean_of_seeds({a, b});
  EXPECT_FALSE(m.ok);
  EXPECT_NE(m.error.find("diverged"), std::string::npos) << m.error;
  EXPECT_NE(m.error.find("99"), std::string::npos) << m.error;
}

TEST(SeedMean, EvaluatorRunsEachSeedOnceCachesEachAndReturnsTheirMean) {
  auto c = load_calibration_config(std::string(GRAINFIT_SOURCE_DIR) + "/data/table2-twin/sand.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  CalibrationConfig config = std::move(c).value();
  config.fidelity.n_particles = 120;
  config.fidelity.inertia_number = 1e-2;
  const fs::path cache = fs::temp_directory_path() / ("grainfit_seedmean_" + std::to_string(::getpid()));
  fs::remove_all(cache);
  EvalRequest r;
  r.params = {0.2, 0.0, 30.0};
  r.test = &config.tests[0];
  r.prepare_only = true;  // compaction only: cheap
  r.seed = 3;
  r.stage = "test";
  // The plain runs at the three seeds, one at a time.
  Evaluator single(config, cache.string());
  std::vector<EvalResult> plain;
  for (int j = 0; j < 3; ++j) {
    EvalRequest s = r;
    s.seed = sub_seed(r.seed, j);
    plain.push_back(single.run({s})[0]);
    ASSERT_TRUE(plain.back().ok) << plain.back().error;
  }
  EXPECT_NE(plain[0].n0, plain[1].n0);  // different samples
  config.fidelity.seeds_per_point = 3;
  fs::remove_all(cache);
  Evaluator e(config, cache.string());
  const EvalResult m = e.run({r})[0];
  ASSERT_TRUE(m.ok) << m.error;
  EXPECT_EQ(e.new_evaluations(), 3);
  ASSERT_EQ(e.all().size(), 3u);  // the report lists the three runs
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(e.all()[j].seed, sub_seed(3, j));
    EXPECT_TRUE(fs::exists(cache / (e.all()[j].key + ".json")));
  }
  EXPECT_EQ(m.seed, 3u);
  EXPECT_EQ(m.n0, (plain[0].n0 + plain[1].n0 + plain[2].n0) / 3);
  // Asked again: all three from the cache.
  Evaluator again(config, cache.string());
  EXPECT_EQ(again.run({r})[0].n0, m.n0);
  EXPECT_EQ(again.new_evaluations(), 0);
  fs::remove_all(cache);
}

TEST(SeedMean, ConfigRejectsSeedsPerPointOutsideItsRange) {
  const fs::path dir = fs::temp_directory_path() / ("grainfit_spp_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path twin = fs::path(GRAINFIT_SOURCE_DIR) / "data" / "table2-twin";
  for (const auto& e : fs::directory_iterator(twin))
    if (e.path().extension() == ".csv") fs::copy(e.path(), dir / e.path().filename(), fs::copy_options::overwrite_existing);
  std::ifstream in(twin / "sand.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "\"uncertainty_seeds\": 2";
  ASSERT_NE(text.find(key), std::string::npos);
  for (const char* bad : {"0", "65", "1.5"}) {
    std::string t = text;
    t.replace(t.find(key), key.size(), key + ", \"seeds_per_point\": " + bad);
    std::ofstream(dir / "sand.json") << t;
    auto c = load_calibration_config((dir / "sand.json").string());
    ASSERT_FALSE(c.ok()) << bad;
    EXPECT_NE(c.status().message().find("fidelity.seeds_per_point"), std::string::npos) << c.status().message();
  }
  std::string t = text;
  t.replace(t.find(key), key.size(), key + ", \"seeds_per_point\": 4");
  std::ofstream(dir / "sand.json") << t;
  auto c = load_calibration_config((dir / "sand.json").string());
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c.value().fidelity.seeds_per_point, 4);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace grainfit::calibrate
