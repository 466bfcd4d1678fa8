// The `dem` command on bad scenes: exit status 2, a message naming the key, value and allowed
// range, and no output files. And one tiny good scene end to end.
#include <gtest/gtest.h>

#include "run_command.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;

namespace {

using Outcome = grainfit::testing::CommandOutcome;

Outcome run_dem(const fs::path& scene) {
  const std::string cmd = std::string(GRAINFIT_DEM_BINARY) + " run " + scene.string() + " --quiet 2>&1";
  return grainfit::testing::run_command(cmd);
}

class DemCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("grainfit_dem_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& text) {
    const fs::path p = dir_ / "scene.json";
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir_;
};

const char* kGood = R"({
  "sample": { "n_particles": 120, "radius_range_m": [0.014, 0.026], "seed": 3 },
  "material": { "Ec_kPa": 3e5, "alpha_s": 0.8, "phi_c_deg": 30, "alpha_r": 1.25, "eta_r": 0.1 },
  "Pc_kPa": 80,
  "preparation": { "uf_tolerance": 1e-2, "stress_tolerance": 1e-2 },
  "path": { "kind": "drained", "inertia_number": 1e-2, "eps_a_max_pct": 2 },
  "output": "out"
})";

std::string with(const std::string& from, const std::string& to) {
  std::string s = kGood;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

struct BadScene {
  const char* name;
  std::string text;
  const char* expect;  // a fragment the message must contain
};

TEST_F(DemCli, BadScenesExitTwoWithAClearMessageAndNoOutput) {
  const BadScene cases[] = {
      {"unknown key", with("\"seed\": 3", "\"sed\": 3"), "did you mean 'seed'"},
      {"wrong type", with("\"n_particles\": 120", "\"n_particles\": \"many\""), "sample.n_particles"},
      {"negative radius", with("[0.014, 0.026]", "[-0.01, 0.026]"), "radius_range_m"},
      {"phi_c 90", with("\"phi_c_deg\": 30", "\"phi_c_deg\": 90"), "[0, 90)"},
      {"negative eta_r", with("\"eta_r\": 0.1", "\"eta_r\": -0.1"), "eta_r"},
      {"missing key", with("\"Pc_kPa\": 80,", ""), "Pc_kPa"},
      {"bad path kind", with("\"drained\"", "\"sideways\""), "path.kind"},
      {"cell too small", with("\"n_particles\": 120", "\"n_particles\": 8"), "too small"},
      {"syntax", with("\"Pc_kPa\": 80,", "\"Pc_kPa\": 80,,"), "line"},
  };
  for (const BadScene& c : cases) {
    const Outcome o = run_dem(write(c.text));
    EXPECT_EQ(o.status, 2) << c.name << ": " << o.output;
    EXPECT_NE(o.output.find(c.expect), std::string::npos) << c.name << ": " << o.output;
    EXPECT_NE(o.output.find("scene.json"), std::string::npos) << c.name << ": message names the file: " << o.output;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << c.name;
  }
  EXPECT_EQ(run_dem(dir_ / "missing.json").status, 2);
}

TEST_F(DemCli, SmallDrainedSceneWritesHistoryCsvAndPng) {
  const Outcome o = run_dem(write(kGood));
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("phi_p"), std::string::npos) << o.output;
  for (const char* f : {"history.h5", "curves.csv", "curves.png"}) {
    EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
    EXPECT_GT(fs::file_size(dir_ / "out" / f), 100u) << f;
  }
  for (const auto& e : fs::directory_iterator(dir_ / "out"))  // temporaries are named <file>.<pid>.<n>.tmp
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  // The cell's strains are logarithmic, and the curves say so for whoever compares them with a lab.
  std::ifstream csv(dir_ / "out" / "curves.csv");
  const std::string text((std::istreambuf_iterator<char>(csv)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\n# strain: log (axial and volumetric strains are logarithmic: eps_a = -ln(H/H0), "
                      "eps_v = -ln(V/V0))\neps_a_pct,"),
            std::string::npos)
      << text.substr(0, 400);
}

TEST_F(DemCli, SaysWhenAThreadRequestIsNotUsed) {
  // 120 spheres have far fewer pair rows than threads need to pay: the run stays on one thread
  // and says so, instead of silently ignoring --threads.
  const std::string cmd = std::string(GRAINFIT_DEM_BINARY) + " run " + write(kGood).string() + " --quiet --threads 2 2>&1";
  const Outcome o = grainfit::testing::run_command(cmd);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("threads: 2 requested; 0 % of the"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("below 4096 pair-table rows"), std::string::npos) << o.output;
  // One thread asked for, one used: nothing to say.
  fs::remove_all(dir_ / "out");
  const Outcome one = run_dem(write(kGood));
  EXPECT_EQ(one.output.find("threads:"), std::string::npos) << one.output;
}

TEST_F(DemCli, PathStartsFromASavedPacking) {
  // Prepare once (no path), then run an undrained path from the stored /packing.
  std::string prep = kGood;
  const auto at = prep.find("  \"path\"");
  const auto end = prep.find('\n', at);
  prep.erase(at, end - at + 1);
  ASSERT_EQ(run_dem(write(prep)).status, 0);
  ASSERT_TRUE(fs::exists(dir_ / "out" / "history.h5"));
  fs::rename(dir_ / "out", dir_ / "prepared");
  std::string from = with("\"preparation\": { \"uf_tolerance\": 1e-2, \"stress_tolerance\": 1e-2 },",
                          "\"packing_file\": \"prepared/history.h5\",");
  const auto k = from.find("\"drained\"");
  from.replace(k, 9, "\"undrained\"");
  const Outcome o = run_dem(write(from));
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("undrained"), std::string::npos) << o.output;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "curves.csv"));
  // A packing file that is not HDF5 is bad input.
  std::ofstream(dir_ / "prepared" / "bogus.h5") << "not hdf5";
  std::string bogus = from;
  bogus.replace(bogus.find("prepared/history.h5"), 19, "prepared/bogus.h5");
  fs::remove_all(dir_ / "out");
  EXPECT_EQ(run_dem(write(bogus)).status, 2);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // sample.n_particles beside a packing of another size is a mistake, not a silent choice.
  std::string other = from;
  other.replace(other.find("\"n_particles\": 120"), 18, "\"n_particles\": 100");
  const Outcome o2 = run_dem(write(other));
  EXPECT_EQ(o2.status, 2) << o2.output;
  EXPECT_NE(o2.output.find("key 'sample.n_particles' = 100 but 'packing_file'"), std::string::npos) << o2.output;
  EXPECT_NE(o2.output.find("holds 120 spheres"), std::string::npos) << o2.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // Without the key the packing is used as it is.
  std::string none = from;
  none.replace(none.find("\"n_particles\": 120, "), 20, "");
  const Outcome o3 = run_dem(write(none));
  EXPECT_EQ(o3.status, 0) << o3.output;
}

}  // namespace
