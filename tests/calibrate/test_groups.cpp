// A calibration of a sand: tests in density groups. The config rejects what cannot be meant
// (a test naming an undeclared group, a declared group with no test, replicates at different
// pressures or in different strain measures, no calibration test) with a message naming the key;
// the groups carry their tests, reference pressure and density; the single-test form of earlier
// versions is one group.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "grainfit/calibrate/config.hpp"

namespace grainfit::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kTwin = fs::path(GRAINFIT_SOURCE_DIR) / "data" / "table2-twin";
const fs::path kKarlsruhe = fs::path(GRAINFIT_SOURCE_DIR) / "data" / "karlsruhe";

class Groups : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("grainfit_groups_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const auto& e : fs::directory_iterator(kTwin))
      if (e.path().extension() == ".csv") fs::copy(e.path(), dir_ / e.path().filename());
    config_ = read(kTwin / "sand.json");
    config_["output"] = "out";
  }
  void TearDown() override { fs::remove_all(dir_); }
  static json read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return json::parse(ss.str());
  }
  Result<CalibrationConfig> load(const json& j) {
    std::ofstream(dir_ / "sand.json") << j.dump(2);
    return load_calibration_config((dir_ / "sand.json").string());
  }
  void expect_error(const json& j, const std::string& key, const std::string& words) {
    const auto c = load(j);
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find(key), std::string::npos) << c.status().message();
    EXPECT_NE(c.status().message().find(words), std::string::npos) << c.status().message();
    EXPECT_FALSE(fs::exists(dir_ / "out"));
  }
  fs::path dir_;
  json config_;
};

TEST_F(Groups, ShippedTwinHasTwoGroupsWithTheirTests) {
  const auto c = load(config_);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c.value().groups.size(), 2u);
  const DensityGroup& dense = c.value().groups[0];  // groups come in key order
  const DensityGroup& loose = c.value().groups[1];
  EXPECT_EQ(dense.name, "dense");
  EXPECT_EQ(loose.name, "loose");
  EXPECT_EQ(loose.tests.size(), 4u);
  EXPECT_EQ(dense.tests.size(), 3u);
  EXPECT_EQ(c.value().calibration_tests().size(), 2u);
  EXPECT_DOUBLE_EQ(dense.reference_Pc_kPa, 200.0);
  // YADE twins: n0 is the density measure, and every file says its strains are logarithmic.
  EXPECT_EQ(c.value().density_measure, DensityMeasure::kPorosity);
  for (const LabTest& t : c.value().tests) EXPECT_EQ(t.strain_measure, StrainMeasure::kLog) << t.name;
  ASSERT_TRUE(dense.n0.has_value());
  EXPECT_NEAR(*dense.n0, (0.3987 + 0.3976 + 0.3924) / 3, 1e-9);
}

TEST_F(Groups, LegacySingleTestFormIsOneGroup) {
  json j = read(kTwin / "sand_loose_only.json");
  j["output"] = "out";
  const auto c = load(j);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c.value().groups.size(), 1u);
  EXPECT_EQ(c.value().groups[0].name, "default");
  EXPECT_EQ(c.value().tests.size(), 4u);
  EXPECT_TRUE(c.value().tests[0].calibration());
  EXPECT_FALSE(c.value().tests[1].calibration());
}

TEST_F(Groups, KarlsruheUsesRelativeDensityFromTheDatabase) {
  json j = read(kKarlsruhe / "sand.json");
  for (json& t : j["tests"]) t["file"] = (kKarlsruhe / t["file"].get<std::string>()).string();
  j["output"] = (dir_ / "out").string();
  const auto c = load(j);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c.value().density_measure, DensityMeasure::kRelativeDensity);
  ASSERT_EQ(c.value().groups.size(), 3u);
  // Dr_0 of the database's programme (TMD1-5: 15.3, 20.9, 20.9, 22.3, 25.0 %).
  ASSERT_EQ(c.value().groups[0].name, "loose");
  ASSERT_TRUE(c.value().groups[0].Dr_pct.has_value());
  EXPECT_NEAR(*c.value().groups[0].Dr_pct, (15.3 + 20.9 + 20.9 + 22.3 + 25.0) / 5, 1e-9);
  for (const LabTest& t : c.value().tests) {
    EXPECT_EQ(t.strain_measure, StrainMeasure::kEngineering) << t.name;
    EXPECT_FALSE(t.sigma3_kPa.empty()) << t.name;  // the measured sigma_r
  }
}

TEST_F(Groups, TestNamingAnUndeclaredGroupIsRejected) {
  json j = config_;
  j["tests"][2]["group"] = "medium";
  expect_error(j, "tests[2].group", "is not declared in 'groups' (declared: 'dense', 'loose')");
}

TEST_F(Groups, DeclaredGroupWithoutTestIsRejected) {
  json j = config_;
  j["groups"]["medium"] = {{"preparation", "auto"}};
  expect_error(j, "'groups'", "group 'medium' has no test");
}

TEST_F(Groups, ReplicatesAtDifferentPressuresAreRejected) {
  json j = config_;
  j["tests"][0]["files"] = {"drained_200kPa.csv", "drained_100kPa.csv"};
  expect_error(j, "tests[0].files", "replicates must share Pc within 5 %");
}

TEST_F(Groups, ReplicatesInDifferentStrainMeasuresAreRejected) {
  std::ifstream in(dir_ / "drained_200kPa_seed2.csv");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto at = text.find("# strain: log");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 13, "# strain: engineering");
  std::ofstream(dir_ / "drained_200kPa_seed2.csv") << text;
  expect_error(config_, "tests[0].files", "mixes strain measures");
}

TEST_F(Groups, UnknownPreparationKindIsRejected) {
  json j = config_;
  j["groups"]["dense"]["preparation"] = "tamping";
  expect_error(j, "groups.dense.preparation", "tamping");
}

TEST_F(Groups, AConfigWithoutCalibrationTestIsRejected) {
  json j = config_;
  for (json& t : j["tests"]) t["role"] = "validation";
  expect_error(j, "'tests'", "holds no test with role 'calibration'");
}

TEST_F(Groups, BothFormsAtOnceAreRejected) {
  json j = config_;
  j["calibration_test"] = {{"file", "drained_200kPa.csv"}};
  expect_error(j, "'tests'", "cannot be combined");
}

TEST_F(Groups, RelativeDensityNeedsADatabaseDensity) {
  json j = config_;
  j["density_measure"] = "relative_density";
  expect_error(j, "density_measure", "needs a relative density for every test");
}

}  // namespace
}  // namespace grainfit::calibrate
