// `calibrate` end to end: bad configs stop with exit 2 and a message naming the key; the quick
// preset runs the whole pipeline on the Table 2 twin; a run killed with SIGKILL resumes from its
// stored evaluations, redoes none of them and ends with the same result.
#include <gtest/gtest.h>

#include "run_command.hpp"
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace {

const fs::path kTwin = fs::path(GRAINFIT_SOURCE_DIR) / "data" / "table2-twin";

using Outcome = grainfit::testing::CommandOutcome;

Outcome run(const std::string& args) {
  const std::string cmd = std::string(GRAINFIT_CALIBRATE_BINARY) + " " + args + " 2>&1";
  return grainfit::testing::run_command(cmd);
}

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("grainfit_calibrate_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const auto& e : fs::directory_iterator(kTwin))
      if (e.path().extension() == ".csv") fs::copy(e.path(), dir_ / e.path().filename());
    std::ifstream in(kTwin / "sand.json");
    std::stringstream ss;
    ss << in.rdbuf();
    config_ = nlohmann::json::parse(ss.str());
    config_["output"] = "out";
    config_["sample"]["n_particles"] = 150;  // tests: small N
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const nlohmann::json& j, const std::string& name = "sand.json") {
    std::ofstream(dir_ / name) << j.dump(2);
    return dir_ / name;
  }
  nlohmann::json report(const std::string& folder = "out-quick") {
    std::ifstream in(dir_ / folder / "report.json");
    std::stringstream ss;
    ss << in.rdbuf();
    return nlohmann::json::parse(ss.str());
  }
  fs::path dir_;
  nlohmann::json config_;
};

TEST_F(CalibrateCli, BadConfigsExitTwoNamingTheKey) {
  struct Case {
    const char* name;
    nlohmann::json::json_pointer at;
    nlohmann::json value;
    const char* expect;
  };
  const Case cases[] = {
      {"bounds min > max", nlohmann::json::json_pointer("/fit/eta_r"), {0.8, 0.2}, "fit.eta_r"},
      {"negative eta_r bound", nlohmann::json::json_pointer("/fit/eta_r"), {-0.1, 0.5}, "fit.eta_r"},
      {"phi_c 90", nlohmann::json::json_pointer("/fit/phi_c_deg"), {15, 90}, "phi_c_deg"},
      {"zero stiffness", nlohmann::json::json_pointer("/fixed/Ec_kPa"), 0, "Ec_kPa"},
      {"missing curve", nlohmann::json::json_pointer("/tests/0/files"), {"nope.csv"}, "nope.csv"},
      {"unknown group", nlohmann::json::json_pointer("/tests/1/group"), "medium", "is not declared in 'groups'"},
      {"misspelt key", nlohmann::json::json_pointer("/fidelity/inertia_numbr"), 1e-3, "did you mean 'inertia_number'"},
      {"window beyond data", nlohmann::json::json_pointer("/residuals/residual_from_pct"), 35, "residual_from_pct"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = config_;
    j[c.at] = c.value;
    const Outcome o = run(write(j).string());
    EXPECT_EQ(o.status, 2) << c.name << ": " << o.output;
    EXPECT_NE(o.output.find(c.expect), std::string::npos) << c.name << ": " << o.output;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << c.name;
  }
}

TEST_F(CalibrateCli, QuickPresetRunsEndToEndAndResumesFromItsCache) {
  const fs::path cfg = write(config_);
  const Outcome first = run(cfg.string() + " --quick");
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(first.output.find("eta_r"), std::string::npos);
  // Progress over the whole calibration, not only within a batch: runs against the budget,
  // elapsed time and an upper bound on what is left.
  EXPECT_NE(first.output.find("  progress: 1 of at most "), std::string::npos) << first.output;
  EXPECT_NE(first.output.find(" min elapsed, at most ~"), std::string::npos) << first.output;
  EXPECT_EQ(first.output.find('\r'), std::string::npos);  // plain lines when not on a terminal
  for (const char* f : {"report.json", "report.h5", "summary.txt", "calibration_drained_200kPa.png",
                        "validation_undrained_200kPa.png"})
    EXPECT_TRUE(fs::exists(dir_ / "out-quick" / f)) << f;
  const nlohmann::json a = report();
  // The automatic budget: 24 shear runs per calibration test plus the final runs (7 tests, and
  // one more seed on each calibration test at --quick).
  EXPECT_LE(a["distinct_evaluations"].get<int>(), 24 * 2 + 7 + 2);
  const double eta = a["fitted"]["eta_r"];
  EXPECT_GE(eta, 0.0);
  EXPECT_LE(eta, 1.0);
  EXPECT_EQ(a["tests"].size(), 7u);  // 2 calibration + 5 validation tests
  EXPECT_TRUE(fs::exists(dir_ / "out-quick" / "tests.png"));
  ASSERT_TRUE(a["identifiability"]["parameters"].is_array());
  EXPECT_EQ(a["identifiability"]["parameters"].size(), 4u);  // eta_r, phi_c, one knob per group
  for (const auto& p : a["identifiability"]["parameters"]) {
    EXPECT_TRUE(p.contains("determined")) << p;
    EXPECT_TRUE(p.contains("note")) << p;
  }
  EXPECT_TRUE(a["fitted"]["groups"].contains("dense"));
  // Provenance: the build and a hash of the config and of every curve file read.
  const nlohmann::json& prov = a["provenance"];
  for (const char* k : {"grainfit_version", "grainfit_commit", "build_type", "build_flags", "compiler"})
    EXPECT_TRUE(prov.contains(k)) << k;
  EXPECT_EQ(prov["config"]["fnv1a"].get<std::string>().size(), 16u);
  EXPECT_EQ(prov["curve_files"].size(), 8u);  // 7 tests, one with two replicate files
  // Again: everything from the cache, the same answer.
  const Outcome second = run(cfg.string() + " --quick");
  ASSERT_EQ(second.status, 0) << second.output;
  EXPECT_NE(second.output.find("(0 run now"), std::string::npos) << second.output;
  EXPECT_EQ(report()["fitted"], a["fitted"]);
}

TEST_F(CalibrateCli, KilledRunResumesWithoutRedoingAndEndsTheSame) {
  // Reference: an uninterrupted run in its own folder.
  nlohmann::json ref = config_;
  ref["output"] = "ref";
  ASSERT_EQ(run(write(ref, "ref.json").string() + " --quick").status, 0);
  const nlohmann::json expected = report("ref-quick");
  const fs::path cfg = write(config_);
  int kills = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      execl(GRAINFIT_CALIBRATE_BINARY, GRAINFIT_CALIBRATE_BINARY, cfg.c_str(), "--quick", static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300 + 250 * attempt));
    if (kill(pid, SIGKILL) == 0) ++kills;
    int status = 0;
    waitpid(pid, &status, 0);
  }
  EXPECT_GT(kills, 0);
  // Stored evaluations are whole JSON files (atomic rename): none is corrupt.
  const fs::path cache = dir_ / "out-quick" / "evaluations";
  std::size_t stored = 0;
  if (fs::exists(cache))
    for (const auto& e : fs::directory_iterator(cache))
      if (e.path().extension() == ".json") {
        std::ifstream in(e.path());
        std::stringstream ss;
        ss << in.rdbuf();
        // A named result: GCC warns on a discarded parse() even through a (void) cast.
        EXPECT_NO_THROW({
          const nlohmann::json doc = nlohmann::json::parse(ss.str());
          EXPECT_FALSE(doc.is_discarded());
        }) << e.path();
        ++stored;
      }
  const Outcome resumed = run(cfg.string() + " --quick");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  // Every stored evaluation is reused, and only the missing ones run.
  EXPECT_NE(resumed.output.find(std::to_string(stored) + " from the cache"), std::string::npos) << resumed.output;
  const int distinct = expected["distinct_evaluations"].get<int>() + expected["preparation_only_evaluations"].get<int>();
  EXPECT_NE(resumed.output.find("(" + std::to_string(distinct - static_cast<int>(stored)) + " run now"), std::string::npos)
      << resumed.output;
  EXPECT_EQ(report()["fitted"], expected["fitted"]);
}

}  // namespace
