#pragma once
// The loose starting cloud (§3.3 step 1): non-overlapping spheres placed at random in a cubic
// periodic cell, sizes drawn from a radius range or a gradation table. Seeded: the same
// options give the same cloud on every run and thread count.
#include <cstdint>
#include <vector>

#include "grainfit/cell.hpp"
#include "grainfit/particles.hpp"
#include "grainfit/status.hpp"

namespace grainfit {

/// One point of a gradation curve: diameter and percentage finer by mass.
struct GradationPoint {
  double diameter_m = 0;
  double finer_pct = 0;
};

struct SampleOptions {
  std::size_t n_particles = 1000;
  /// m, radii uniform in [min, max] (the paper's §3 uses 0.014-0.026) unless a gradation is given.
  double radius_min_m = 0.014;
  double radius_max_m = 0.026;
  /// Gradation (diameter vs % finer by mass, increasing); when non-empty it replaces the range.
  std::vector<GradationPoint> gradation;
  /// % by mass removed from the fine and coarse ends of the gradation (the paper drops 3 % each).
  double truncate_fine_pct = 0;
  double truncate_coarse_pct = 0;
  /// Multiplies gradation diameters (a length scale for upscaled particles).
  double length_scale = 1.0;
  double density_kg_m3 = 2650;
  /// Solid fraction of the cloud (the YADE twin starts at 0.25).
  double cloud_solid_fraction = 0.25;
  std::uint64_t seed = 1;

  Status validate() const;
};

struct Sample {
  Particles particles;
  PeriodicCell cell;
};

/// Draws the radii (deterministic for a seed), largest first.
Result<std::vector<double>> draw_radii(const SampleOptions& options);

/// Random sequential placement of the radii in a cube of the requested solid fraction;
/// particles are then ordered by spatial bin for memory locality.
Result<Sample> make_cloud(const SampleOptions& options);

/// Small deterministic generator (splitmix64), the same on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

}  // namespace grainfit
