// Issue 16: what a demanding user still tripped over, around the output folder and the files the
// commands write and read, with the real binaries:
//  - a calibration's output folder is locked (flock on <output>/.lock, holding the pid): a
//    second calibrate on it exits 2 at once, naming the folder and the other process id; a lock
//    file left by a run that ended does not block;
//  - dem leaves no temporary file when its final rename fails;
//  - dem's progress lines are plain lines (no '\r') when stderr is not a terminal;
//  - dem's own curves.csv reads as a calibration curve (its porosity column included);
//  - history.h5 records the grainfit version, commit, build type and flags;
//  - `dem --threads abc` says "not a number".
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include "run_command.hpp"

#include <fcntl.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "grainfit/build_info.hpp"
#include "grainfit/calibrate/curves.hpp"
#include "grainfit/hdf5/hdf5_io.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kSource = GRAINFIT_SOURCE_DIR;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string quoted(const fs::path& p) {
  std::string q = "'";
  q += p.string();
  q += "'";
  return q;
}

class OutputFolders : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("grainfit_output_folders_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// A tiny drained scene (seconds), output "out" in the test's folder.
  fs::path scene() const {
    json j = json::parse(read_text(kSource / "experiments" / "scenes" / "case2_drained.json"));
    j["sample"]["n_particles"] = 120;
    j["preparation"]["uf_tolerance"] = 1e-2;
    j["preparation"]["stress_tolerance"] = 1e-2;
    j["path"]["inertia_number"] = 1e-2;
    j["path"]["eps_a_max_pct"] = 2;
    j["output"] = "out";
    std::ofstream(dir_ / "scene.json") << j.dump(2);
    return dir_ / "scene.json";
  }
  /// The Table 2 twin's loose-only config with its curves, output "out".
  fs::path twin() const {
    const fs::path twin_dir = kSource / "data" / "table2-twin";
    for (const auto& e : fs::directory_iterator(twin_dir))
      if (e.path().extension() == ".csv") fs::copy_file(e.path(), dir_ / e.path().filename());
    json j = json::parse(read_text(twin_dir / "sand_loose_only.json"));
    j["output"] = "out";
    j["sample"]["n_particles"] = 150;
    std::ofstream(dir_ / "sand.json") << j.dump(2);
    return dir_ / "sand.json";
  }
  static grainfit::testing::CommandOutcome dem(const fs::path& scene, const std::string& args) {
    return grainfit::testing::run_command("timeout 300 " + quoted(GRAINFIT_DEM_BINARY) + " run " + quoted(scene) + " " +
                                          args + " 2>&1");
  }
  fs::path dir_;
};

TEST_F(OutputFolders, SecondCalibrationOnALockedFolderExitsTwoAtOnceNamingFolderAndPid) {
  const fs::path sand = twin();
  // Another calibration holds the folder: this process takes the lock the way calibrate does.
  fs::create_directories(dir_ / "out");
  const int fd = ::open((dir_ / "out" / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string pid = std::to_string(::getpid());
  ASSERT_EQ(::write(fd, pid.data(), pid.size()), static_cast<ssize_t>(pid.size()));
  const auto t0 = std::chrono::steady_clock::now();
  const auto o = grainfit::testing::run_command("timeout 60 " + quoted(GRAINFIT_CALIBRATE_BINARY) + " " + quoted(sand) + " 2>&1");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ::close(fd);
  EXPECT_EQ(o.status, 2) << o.output;
  EXPECT_LT(seconds, 30) << "refused only after running: " << o.output;
  EXPECT_NE(o.output.find("calibrate: "), std::string::npos) << o.output;
  EXPECT_NE(o.output.find((dir_ / "out").lexically_normal().string()), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("in use by another calibration (process id " + pid), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("->"), std::string::npos) << "it started: " << o.output;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "evaluations")) << o.output;
}

TEST_F(OutputFolders, LockFileOfARunThatEndedDoesNotBlock) {
  const fs::path sand = twin();
  fs::create_directories(dir_ / "out");
  std::ofstream(dir_ / "out" / ".lock") << "999999999\n";  // left by a killed run: nobody holds it
  // It starts (the header line), then is stopped by timeout: only the start matters here.
  const auto o = grainfit::testing::run_command("timeout 3 " + quoted(GRAINFIT_CALIBRATE_BINARY) + " " + quoted(sand) + " 2>&1");
  EXPECT_NE(o.output.find("->"), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("in use"), std::string::npos) << o.output;
  EXPECT_EQ(read_text(dir_ / "out" / ".lock").find("999999999"), std::string::npos) << "the lock holds the new pid";
}

TEST_F(OutputFolders, DemRunWritesProvenancePlainProgressAndACurveCalibrateReads) {
  // Not --quiet, stderr into a pipe: progress lines must be plain lines.
  const auto o = dem(scene(), "");
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("[compaction]"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("prepared: "), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find('\r'), std::string::npos) << "carriage returns in a log:\n" << o.output;
  for (const auto& e : fs::directory_iterator(dir_ / "out"))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();

  // history.h5 says which code made it.
  auto meta = grainfit::load_attributes((dir_ / "out" / "history.h5").string(), "/metadata");
  ASSERT_TRUE(meta.ok()) << meta.status().message();
  const grainfit::BuildInfo b = grainfit::build_info();
  EXPECT_EQ(meta.value().text.at("grainfit_version"), b.version);
  EXPECT_EQ(meta.value().text.at("grainfit_commit"), b.commit);
  EXPECT_FALSE(meta.value().text.at("grainfit_commit").empty());
  EXPECT_EQ(meta.value().text.at("build_type"), b.build_type);
  EXPECT_EQ(meta.value().text.at("build_flags"), b.flags);
  EXPECT_FALSE(meta.value().text.at("compiler").empty());

  // dem's own curves.csv is a calibration curve: drained, logarithmic strains, n0 from it.
  auto curve = grainfit::calibrate::load_curve((dir_ / "out" / "curves.csv").string());
  ASSERT_TRUE(curve.ok()) << curve.status().message();
  const auto& c = curve.value();
  EXPECT_EQ(c.kind, "drained");
  EXPECT_EQ(c.strain_measure, grainfit::calibrate::StrainMeasure::kLog);
  EXPECT_DOUBLE_EQ(c.Pc_kPa, 80);
  ASSERT_TRUE(c.n0.has_value());
  EXPECT_GT(*c.n0, 0.3);
  EXPECT_LT(*c.n0, 0.5);
  EXPECT_GE(c.eps_a_pct.size(), 10u);
  EXPECT_EQ(c.eps_v_pct.size(), c.eps_a_pct.size());
}

TEST_F(OutputFolders, DemLeavesNoTemporaryFileWhenTheRenameFails) {
  // history.h5 is a folder with a file in it: the rename of the finished temporary fails.
  fs::create_directories(dir_ / "out" / "history.h5");
  std::ofstream(dir_ / "out" / "history.h5" / "keep") << "x";
  const auto o = dem(scene(), "--quiet");
  EXPECT_EQ(o.status, 1) << o.output;
  EXPECT_NE(o.output.find("cannot rename"), std::string::npos) << o.output;
  for (const auto& e : fs::directory_iterator(dir_ / "out"))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
}

TEST_F(OutputFolders, DemThreadsThatAreNotANumberSaySo) {
  const fs::path s = scene();
  const auto abc = dem(s, "--threads abc --quiet");
  EXPECT_EQ(abc.status, 2) << abc.output;
  EXPECT_NE(abc.output.find("'abc' is not a number"), std::string::npos) << abc.output;
  EXPECT_EQ(abc.output.find("not in range"), std::string::npos) << abc.output;
  const auto big = dem(s, "--threads 5000 --quiet");
  EXPECT_EQ(big.status, 2) << big.output;
  EXPECT_NE(big.output.find("'5000' is out of range"), std::string::npos) << big.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

}  // namespace
