// `mpirun -np 3 calibrate --quick` (rank 0 and two workers, oversubscribed on any machine) gives
// the serial run's report: the same fitted parameters, the same evaluations in the same order
// with the same metrics, bit for bit (JSON numbers print every double exactly); only wall times
// and provenance differ. A job aborted mid-run (as when a rank dies) resumes serially from the
// cache, reruns nothing it had finished, and ends the same.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_command.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kTwin = fs::path(GRAINFIT_SOURCE_DIR) / "data" / "table2-twin";

grainfit::testing::CommandOutcome run(const std::string& args, const std::string& env = "") {
  return grainfit::testing::run_command(env + " " + GRAINFIT_CALIBRATE_BINARY + " " + args + " 2>&1");
}

// Root may run mpirun only when it says so (CI containers run as root); --oversubscribe lets 3
// ranks share fewer cores (rank 0 sleeps while it waits). Containers often forbid the
// cross-memory attach of Open MPI's shared-memory transport (ptrace), so it copies instead.
grainfit::testing::CommandOutcome mpirun(int np, const std::string& args, const std::string& env = "") {
  const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                          "OMPI_MCA_btl_vader_single_copy_mechanism=none " + env + " " +
                          std::string(GRAINFIT_MPIEXEC) + " --oversubscribe -np " + std::to_string(np) + " " +
                          GRAINFIT_CALIBRATE_BINARY + " " + args + " 2>&1";
  return grainfit::testing::run_command(cmd);
}

/// The parts of report.json that the calibration determines: everything but wall times and
/// provenance (build, commit, config path).
nlohmann::json determined(const fs::path& report) {
  std::ifstream in(report);
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(ss.str());
  j.erase("wall_time_s");
  j.erase("provenance");
  j.erase("config");
  for (auto& e : j["evaluations"]) e.erase("wall_s");
  return j;
}

// One tiny config and its serial run, shared by the tests (the serial run is the reference).
class MpiCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("grainfit_mpi_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const char* f : {"drained_200kPa.csv", "drained_200kPa_seed2.csv", "drained_100kPa.csv"}) fs::copy(kTwin / f, dir_ / f);
    std::ifstream in(kTwin / "sand.json");
    std::stringstream ss;
    ss << in.rdbuf();
    nlohmann::json j = nlohmann::json::parse(ss.str());
    // Small: one group, one calibration test (with its replicate) and one validation test.
    j["sample"]["n_particles"] = 150;
    j["groups"] = {{"loose", {{"preparation", "auto"}}}};
    j["tests"] = nlohmann::json::array({j["tests"][0], j["tests"][2]});
    j["output"] = "out";
    std::ofstream(dir_ / "sand.json") << j.dump(2);
    config_ = (dir_ / "sand.json").string();
    serial_ = run(config_ + " --quick --parallel 2" + out("serial"));
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  void SetUp() override { ASSERT_EQ(serial_.status, 0) << serial_.output; }
  static std::string out(const std::string& name) { return " --output " + (dir_ / name).string(); }
  static inline fs::path dir_;
  static inline std::string config_;
  static inline grainfit::testing::CommandOutcome serial_;
};

TEST_F(MpiCli, ThreeRanksGiveTheSerialReportBitForBit) {
  const auto mpi = mpirun(3, config_ + " --quick" + out("mpi"));
  ASSERT_EQ(mpi.status, 0) << mpi.output;
  EXPECT_NE(mpi.output.find("2 MPI workers"), std::string::npos) << mpi.output;
  const nlohmann::json a = determined(dir_ / "serial" / "report.json");
  const nlohmann::json b = determined(dir_ / "mpi" / "report.json");
  ASSERT_FALSE(a["evaluations"].empty());
  EXPECT_EQ(a["fitted"], b["fitted"]);
  EXPECT_EQ(a["evaluations"], b["evaluations"]);
  EXPECT_EQ(a["tests"], b["tests"]);
  EXPECT_EQ(a, b);  // and everything else the calibration decides
}

TEST_F(MpiCli, AbortedJobResumesSeriallyAndEndsTheSame) {
  const nlohmann::json expected = determined(dir_ / "serial" / "report.json");
  const std::size_t total = expected["evaluations"].size();
  ASSERT_GT(total, 8u);
  // Rank 0 calls MPI_Abort after 6 stored evaluations: the job dies as when a rank is killed.
  const auto aborted = mpirun(3, config_ + " --quick" + out("resumed"), "GRAINFIT_TEST_ABORT_AFTER=6");
  EXPECT_NE(aborted.status, 0) << aborted.output;
  EXPECT_FALSE(fs::exists(dir_ / "resumed" / "report.json"));
  std::size_t stored = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "resumed" / "evaluations"))
    if (e.path().extension() == ".json") ++stored;
  EXPECT_EQ(stored, 6u);
  const auto resumed = run(config_ + " --quick --parallel 1" + out("resumed"));
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(determined(dir_ / "resumed" / "report.json"), expected);
  // It reran only what the aborted job had not finished: the summary counts the 6 as cached.
  EXPECT_NE(resumed.output.find("6 from the cache"), std::string::npos) << resumed.output;
}

}  // namespace
