// Preparation and loading paths on small samples: compaction reaches Pc at equilibrium, the
// drained servo holds σ3, the undrained path keeps εv = 0, the constant-q path holds q.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "grainfit/paths.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

constexpr double kPc = 80e3;

Simulation prepared(std::uint64_t seed, double sigmaA = 0, PreparationResult* out = nullptr, std::size_t n = 250) {
  SampleOptions so;
  so.n_particles = n;
  so.seed = seed;
  auto cloud = make_cloud(so);
  EXPECT_TRUE(cloud.ok());
  auto sim_or = Simulation::create(cloud.value().particles, cloud.value().cell, testing::case2_model());
  EXPECT_TRUE(sim_or.ok());
  Simulation sim = std::move(sim_or).value();
  CompactionOptions co;
  co.Pc_Pa = kPc;
  co.sigmaA_Pa = sigmaA;
  auto prep = prepare_sample(sim, co);
  EXPECT_TRUE(prep.ok()) << prep.status().message();
  if (out && prep.ok()) *out = prep.value();
  return sim;
}

// A drained path at Pc to εa = 5 % at inertia number I.
PathOptions drained_to_5_pct(double inertia) {
  PathOptions o;
  o.kind = PathKind::kDrained;
  o.Pc_Pa = kPc;
  o.inertia_number = inertia;
  o.eps_a_max = 0.05;
  return o;
}

TEST(Preparation, CompactionReachesPcAtEquilibrium) {
  PreparationResult prep;
  Simulation sim = prepared(1, 0, &prep);
  const Measurements m = sim.measure();
  for (double s : {m.stress_Pa.xx, m.stress_Pa.yy, m.stress_Pa.zz}) EXPECT_NEAR(s, kPc, 1e-3 * kPc * 1.5);
  EXPECT_LT(m.unbalanced_force, 1e-3);
  EXPECT_GT(prep.compaction_steps, 0u);
  EXPECT_GE(prep.release_steps, 2000u);
  EXPECT_FALSE(prep.history.empty());
  EXPECT_NEAR(prep.porosity, m.porosity, 1e-12);
}

TEST(Preparation, AdhesionGivesALooserSample) {
  PreparationResult plain, sticky;
  prepared(2, 0, &plain);
  prepared(2, 0.5 * kPc, &sticky);
  EXPECT_GT(sticky.porosity_after_compaction, plain.porosity_after_compaction);
  EXPECT_GT(sticky.porosity, plain.porosity);
}

TEST(Paths, DrainedServoHoldsLateralStress) {
  Simulation sim = prepared(3);
  PathOptions o = drained_to_5_pct(1e-3);
  auto r = run_path(sim, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const auto& h = r.value().history;
  ASSERT_GT(h.size(), 40u);
  for (const HistoryRow& row : h) EXPECT_NEAR(row.sigma3_Pa, kPc, 0.01 * kPc) << "eps_a " << row.eps_a;
  EXPECT_GT(r.value().summary.phi_peak_deg, 15.0);
  // The servo's health is a result: the largest record error, within the 1 % asserted above.
  double largest = 0;
  for (const HistoryRow& row : h) largest = std::max(largest, row.servo_error);
  EXPECT_EQ(r.value().summary.max_servo_error, largest);
  EXPECT_GT(largest, 0.0);
  EXPECT_LT(largest, 0.01);
  EXPECT_NEAR(h.back().eps_a, 0.05, 2e-3);
}

// A servo that cannot strain the sample laterally fast enough loses control of σ3; the path
// must stop with an error naming the cause rather than return a curve the servo made. Here the
// lateral rate is capped at 1e-3 of the axial one, so the sample is sheared almost without
// lateral strain and σ3 climbs far above Pc within a few per cent of axial strain.
TEST(Paths, DrainedPathReportsLostConfinement) {
  Simulation sim = prepared(3);
  PathOptions o = drained_to_5_pct(1e-2);
  o.lateral_rate_factor = 1e-3;
  o.lateral_cap_inertia_number = 0;  // no floor under the cap: the servo is slow at every I
  auto r = run_path(sim, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kNotConverged);
  EXPECT_NE(r.status().message().find("lost its confinement"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("lateral servo"), std::string::npos);
}

// The same healthy run as above, held to a tolerance below its own error: the path ends with
// an error naming the tolerance instead of returning the curve.
TEST(Paths, ServoErrorAboveToleranceEndsThePath) {
  Simulation sim = prepared(3);
  PathOptions o = drained_to_5_pct(1e-3);
  o.drained.max_confinement_error = 1e-6;
  auto r = run_path(sim, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kNotConverged);
  EXPECT_NE(r.status().message().find("tolerance 0.0001 %"), std::string::npos) << r.status().message();
}

// A cap that scaled with the axial rate alone shrank with I (at I = 1e-4, N = 2,000, two of three
// loose samples collapsed faster than it and lost their confinement); the floor keeps it.
TEST(Paths, LateralCapDoesNotShrinkWithInertia) {
  SampleOptions so;
  so.n_particles = 50;
  auto cloud = make_cloud(so);
  ASSERT_TRUE(cloud.ok());
  const Particles& particles = cloud.value().particles;
  PathOptions o;
  o.Pc_Pa = kPc;
  const double floor = strain_rate_for_inertia(particles, o.lateral_cap_inertia_number, kPc);
  for (double inertia : {1e-5, 1e-4, 1e-3, 1e-2}) {
    const double axial = strain_rate_for_inertia(particles, inertia, kPc);
    EXPECT_DOUBLE_EQ(lateral_rate_cap(particles, o, axial), floor) << "I " << inertia;
  }
  const double fast = strain_rate_for_inertia(particles, 0.1, kPc);  // above the floor: 5× the axial rate
  EXPECT_DOUBLE_EQ(lateral_rate_cap(particles, o, fast), o.lateral_rate_factor * fast);
  o.lateral_cap_inertia_number = 0;  // no floor: the old cap
  EXPECT_DOUBLE_EQ(lateral_rate_cap(particles, o, 1e-3), o.lateral_rate_factor * 1e-3);
}

TEST(Paths, UndrainedKeepsVolume) {
  Simulation sim = prepared(4);
  PathOptions o;
  o.kind = PathKind::kUndrained;
  o.Pc_Pa = kPc;
  o.inertia_number = 1e-3;
  o.eps_a_max = 0.03;
  auto r = run_path(sim, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const HistoryRow& row : r.value().history) EXPECT_LT(std::abs(row.eps_v), 1e-6);
  EXPECT_NE(r.value().history.back().p_Pa, kPc);  // the effective stress moves
  // Reported: round-off only (the three rates cancel exactly), and no stress axis to hold.
  EXPECT_LT(r.value().summary.max_isochoric_error, 1e-12);
  EXPECT_EQ(r.value().summary.max_servo_error, 0.0);
}

TEST(Paths, ConstantQHoldsDeviatorUntilFailure) {
  // 500 spheres: at 250 the stress itself fluctuates by about 2 % about the servo's target.
  Simulation sim = prepared(5, 0, nullptr, 500);
  PathOptions o;
  o.kind = PathKind::kConstantQ;
  o.Pc_Pa = kPc;
  o.inertia_number = 1e-3;
  o.constant_q.q_target_Pa = 0.5 * kPc;
  o.eps_a_max = 0.5;
  o.constant_q.unloading_rate_factor = 20;
  auto r = run_path(sim, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PathResult& res = r.value();
  EXPECT_TRUE(res.summary.failed);
  int plateau = 0;
  for (const HistoryRow& row : res.history) {
    if (row.stage != 1 || row.eps_a > res.summary.failure_eps_a) continue;
    EXPECT_NEAR(row.q_Pa, o.constant_q.q_target_Pa, 0.02 * o.constant_q.q_target_Pa) << "eps_a " << row.eps_a << " p " << row.p_Pa;
    ++plateau;
  }
  EXPECT_GT(plateau, 3);
  EXPECT_LT(res.summary.failure_p_Pa, kPc);  // p decreased to failure along the plateau
}

}  // namespace
}  // namespace grainfit
