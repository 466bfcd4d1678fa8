// The in-memory cache of prepared samples: lookup by key, the byte budget, oldest out first.
// (That a shear from a reused preparation is the fresh run bit for bit: test_evaluator.cpp.)
#include <gtest/gtest.h>

#include "grainfit/calibrate/prepared_cache.hpp"
#include "grainfit/sample.hpp"

namespace grainfit::calibrate {
namespace {

std::shared_ptr<const PreparedSample> sample_of(std::size_t n, double n0) {
  SampleOptions so;
  so.n_particles = n;
  auto cloud = make_cloud(so);
  EXPECT_TRUE(cloud.ok()) << cloud.status().message();
  auto sim = Simulation::create(cloud.value().particles, cloud.value().cell, ContactModel{}, SimulationOptions{});
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  return std::make_shared<const PreparedSample>(PreparedSample{std::move(sim).value(), n0, n0, 0});
}

TEST(PreparedCache, KeepsTheNewestWithinItsBudget) {
  const auto a = sample_of(50, 0.41), b = sample_of(50, 0.42), c = sample_of(50, 0.43);
  const std::size_t one = PreparedCache::estimated_bytes(a->sim);
  ASSERT_GT(one, 50 * 230u);  // the particles' share alone
  PreparedCache cache(2 * one + one / 2);  // room for two samples of this size
  EXPECT_EQ(cache.find("a"), nullptr);
  cache.insert("a", a);
  cache.insert("b", b);
  EXPECT_EQ(cache.find("a"), a);
  EXPECT_EQ(cache.find("b"), b);
  cache.insert("c", c);  // over the budget: the oldest goes
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_EQ(cache.find("a"), nullptr);
  EXPECT_EQ(cache.find("b"), b);
  EXPECT_EQ(cache.find("c"), c);
  cache.insert("c", a);  // a key already there keeps its sample
  EXPECT_EQ(cache.find("c"), c);
  EXPECT_EQ(cache.size(), 2u);
}

TEST(PreparedCache, ASampleLargerThanTheBudgetIsNotKept) {
  const auto big = sample_of(400, 0.4), small = sample_of(50, 0.4);
  PreparedCache cache(PreparedCache::estimated_bytes(small->sim) * 3);
  cache.insert("small", small);
  cache.insert("big", big);
  EXPECT_EQ(cache.find("big"), nullptr);
  EXPECT_EQ(cache.find("small"), small);  // and it did not push the others out
}

}  // namespace
}  // namespace grainfit::calibrate
