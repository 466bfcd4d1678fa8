// The one atomic-write helper every output goes through (dem's curves.csv and history.h5,
// calibrate's report files and evaluation cache): a reader sees the old file or the new one,
// never a part, and a failure leaves no temporary and says which file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <unistd.h>

#include "grainfit/scene/atomic_file.hpp"

namespace fs = std::filesystem;
using namespace grainfit;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("grainfit_atomic_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

bool has_temporary(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().string().find(".tmp") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(AtomicFile, WritesAndReplacesWholeFiles) {
  const fs::path d = fresh_dir("write");
  const fs::path f = d / "a.txt";
  ASSERT_TRUE(write_file_atomically(f, std::string("first\n")));
  EXPECT_EQ(read(f), "first\n");
  const std::string binary("x\0y\r\n", 5);  // bytes as given: NUL and CR kept
  ASSERT_TRUE(write_file_atomically(f, binary));
  EXPECT_EQ(read(f), binary);
  EXPECT_FALSE(has_temporary(d));
  fs::remove_all(d);
}

TEST(AtomicFile, AFailedRenameNamesTheFileKeepsTheTargetAndLeavesNoTemporary) {
  const fs::path d = fresh_dir("rename");
  const fs::path target = d / "report.json";
  fs::create_directories(target / "inside");  // a non-empty folder where the file should go: rename fails
  const Status s = write_file_atomically(target, std::string("{}"));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_NE(s.message().find("report.json"), std::string::npos) << s.message();
  EXPECT_TRUE(fs::is_directory(target / "inside"));
  EXPECT_FALSE(has_temporary(d));
  fs::remove_all(d);
}

TEST(AtomicFile, AnUnwritableFolderIsAnErrorNamingTheTemporary) {
  const Status s = write_file_atomically("/proc/grainfit_no_such_dir/x.txt", std::string("x"));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_NE(s.message().find("x.txt"), std::string::npos) << s.message();
}

TEST(AtomicFile, TemporaryNamesAreUniqueWithinAProcess) {
  std::set<std::string> names;
  for (int k = 0; k < 100; ++k) names.insert(temporary_name("out/cache/k.json"));
  EXPECT_EQ(names.size(), 100u);
  // Built by appending: GCC 12 warns (-Wrestrict, a false positive) on "." + std::string&&.
  std::string pid_tag = ".";
  pid_tag += std::to_string(::getpid());
  pid_tag += '.';
  EXPECT_NE(names.begin()->find(pid_tag), std::string::npos);
}
