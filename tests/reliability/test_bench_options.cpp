// bench_step, the benchmark the README's speed figures come from, refuses what it cannot run
// instead of timing its defaults: a value out of range or an unknown option names itself and
// exits with status 2 before any packing is prepared; --help lists the options and exits 0.
#include <gtest/gtest.h>

#include <string>

#include "run_command.hpp"

namespace {

using grainfit::testing::run_command;

const std::string kBench = GRAINFIT_BENCH_BINARY;

TEST(BenchOptions, ARangeBreachNamesTheOptionAndItsRange) {
  const auto r = run_command(kBench + " --n 2000,50 2>&1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("100 to 1000000"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("prepared"), std::string::npos) << r.output;  // nothing was run
}

TEST(BenchOptions, AnUnknownOptionOrExchangeIsRefused) {
  const auto unknown = run_command(kBench + " --step 1000 2>&1");
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("--step"), std::string::npos) << unknown.output;
  const auto exchange = run_command(kBench + " --exchange fast 2>&1");
  EXPECT_EQ(exchange.status, 2) << exchange.output;
  EXPECT_NE(exchange.output.find("--exchange"), std::string::npos) << exchange.output;
  const auto missing = run_command(kBench + " --hash 2>&1");  // a value is required
  EXPECT_EQ(missing.status, 2) << missing.output;
}

TEST(BenchOptions, HelpListsTheOptions) {
  const auto r = run_command(kBench + " --help 2>&1");
  EXPECT_EQ(r.status, 0) << r.output;
  for (const char* key : {"--n", "--threads", "--steps", "--repeats", "--hash", "--adaptive", "--exchange"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key;
}

}  // namespace
