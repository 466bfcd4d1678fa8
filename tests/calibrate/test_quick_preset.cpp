// The --quick preset lowers the fidelity and never raises it: a setting already below the
// preset's (uncertainty_seeds 0, fewer spheres) stays as the user wrote it.
#include <gtest/gtest.h>

#include <string>

#include "grainfit/calibrate/config.hpp"

namespace grainfit::calibrate {
namespace {

CalibrationConfig twin() {
  auto c = load_calibration_config(std::string(GRAINFIT_SOURCE_DIR) + "/data/table2-twin/sand.json");
  EXPECT_TRUE(c.ok()) << c.status().message();
  return c.value();
}

TEST(QuickPreset, LowersTheFidelity) {
  CalibrationConfig c = twin();
  ASSERT_EQ(c.fidelity.uncertainty_seeds, 2);
  apply_quick_preset(c);
  EXPECT_EQ(c.fidelity.uncertainty_seeds, 1);
  EXPECT_EQ(c.fidelity.n_particles, 300u);
  EXPECT_GE(c.fidelity.inertia_number, 1e-2);
}

TEST(QuickPreset, NeverRaisesASettingBelowIt) {
  CalibrationConfig c = twin();
  c.fidelity.uncertainty_seeds = 0;
  c.fidelity.n_particles = 200;
  apply_quick_preset(c);
  EXPECT_EQ(c.fidelity.uncertainty_seeds, 0);
  EXPECT_EQ(c.fidelity.n_particles, 200u);
}

}  // namespace
}  // namespace grainfit::calibrate
