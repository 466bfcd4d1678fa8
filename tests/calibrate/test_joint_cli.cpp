// `calibrate` on a sand: the Karlsruhe example (three density groups, fifteen laboratory tests)
// runs end to end at --quick; and a curve given in engineering strain (converted outside the
// code under test, by awk) fits to the same parameters as its logarithmic original, once the
// config's strain windows are converted the same way.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_command.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kData = fs::path(GRAINFIT_SOURCE_DIR) / "data";

json read_json(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return json::parse(ss.str());
}

class JointCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("grainfit_joint_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  grainfit::testing::CommandOutcome calibrate(const json& config, const std::string& name, const std::string& flags) {
    std::ofstream(dir_ / name) << config.dump(2);
    return grainfit::testing::run_command(std::string(GRAINFIT_CALIBRATE_BINARY) + " " + (dir_ / name).string() + " " +
                                          flags + " 2>&1");
  }
  fs::path dir_;
};

TEST_F(JointCli, KarlsruheQuickRunsEndToEnd) {
  json j = read_json(kData / "karlsruhe" / "sand.json");
  for (json& t : j["tests"]) t["file"] = (kData / "karlsruhe" / t["file"].get<std::string>()).string();
  j["output"] = (dir_ / "out").string();
  const auto o = calibrate(j, "sand.json", "--quick");
  ASSERT_EQ(o.status, 0) << o.output;
  const json r = read_json(dir_ / "out-quick" / "report.json");
  EXPECT_EQ(r["tests"].size(), 15u);
  EXPECT_EQ(r["fitted"]["groups"].size(), 3u);
  EXPECT_EQ(r["density_measure"], "relative_density");
  EXPECT_EQ(r["identifiability"]["parameters"].size(), 5u);  // eta_r, phi_c, three knobs
  for (const auto& g : r["fitted"]["groups"]) {
    EXPECT_TRUE(g["reachable"]["n0_min"].is_number()) << g;
    EXPECT_LT(g["reachable"]["n0_min"].get<double>(), g["reachable"]["n0_max"].get<double>()) << g;
    EXPECT_TRUE(g["Dr_lab_pct"].is_number()) << g;
  }
  for (const auto& t : r["tests"]) {
    EXPECT_EQ(t["strain_measure"], "engineering") << t;
    EXPECT_TRUE(t["ok"].get<bool>()) << t;
  }
  EXPECT_TRUE(r["medians"]["all"]["median_rms_q_over_q_peak"].is_number());
  EXPECT_TRUE(fs::exists(dir_ / "out-quick" / "tests.png"));
  EXPECT_NE(o.output.find("determined by these tests?"), std::string::npos) << o.output;
}

TEST_F(JointCli, EngineeringCopyFitsTheSameParameters) {
  const fs::path twin = kData / "table2-twin";
  fs::create_directories(dir_ / "log");
  fs::create_directories(dir_ / "eng");
  // eps_eng = 100 (1 - exp(-eps_log / 100)) for both strain columns; the metadata says so.
  for (const char* f : {"drained_200kPa.csv"}) {
    fs::copy(twin / f, dir_ / "log" / f);
    const std::string awk =
        "awk -F, 'BEGIN{OFS=\",\"} /^# strain:/{print \"# strain: engineering (converted from log by awk)\"; next} "
        "/^#/ || /^eps_a_pct/{print; next} {$1 = sprintf(\"%.6f\", 100*(1-exp(-$1/100))); "
        "$3 = sprintf(\"%.6f\", 100*(1-exp(-$3/100))); print}' " +
        (twin / f).string() + " > " + (dir_ / "eng" / f).string();
    ASSERT_EQ(std::system(awk.c_str()), 0);
  }
  json j = read_json(twin / "sand_loose_only.json");
  j.erase("validation_tests");
  j["calibration_test"] = {{"file", "drained_200kPa.csv"}};
  j.erase("reference");
  j["sample"]["n_particles"] = 150;
  j["optimiser"]["iterations"] = 1;
  j["fidelity"]["uncertainty_seeds"] = 1;
  j["output"] = "out";
  const double from_log = 25, top_log = 30;
  json e = j;
  e["residuals"]["residual_from_pct"] = 100 * (1 - std::exp(-from_log / 100));
  e["residuals"]["strain_range_pct"] = {0, 100 * (1 - std::exp(-top_log / 100))};
  const auto a = calibrate(j, "log/sand.json", "--quick");
  ASSERT_EQ(a.status, 0) << a.output;
  const auto b = calibrate(e, "eng/sand.json", "--quick");
  ASSERT_EQ(b.status, 0) << b.output;
  const json ra = read_json(dir_ / "log" / "out-quick" / "report.json");
  const json rb = read_json(dir_ / "eng" / "out-quick" / "report.json");
  EXPECT_EQ(rb["tests"][0]["strain_measure"], "engineering");
  // The same states compared: the targets agree to the resampling's precision, and so do the fits.
  EXPECT_NEAR(ra["stage1"]["target_phi_residual_deg"].get<double>(), rb["stage1"]["target_phi_residual_deg"].get<double>(), 0.05);
  EXPECT_NEAR(ra["fitted"]["eta_r"].get<double>(), rb["fitted"]["eta_r"].get<double>(), 0.01);
  EXPECT_NEAR(ra["fitted"]["phi_c_deg"].get<double>(), rb["fitted"]["phi_c_deg"].get<double>(), 0.5);
  EXPECT_NEAR(ra["fitted"]["groups"]["default"]["density_knob"].get<double>(),
              rb["fitted"]["groups"]["default"]["density_knob"].get<double>(), 0.05);
  EXPECT_NEAR(ra["tests"][0]["rms_q_over_q_peak"].get<double>(), rb["tests"][0]["rms_q_over_q_peak"].get<double>(), 0.01);
}

}  // namespace
