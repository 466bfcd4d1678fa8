#pragma once
// `fidelity.seeds_per_point`: one point of a stage measured on m samples instead of one, so that
// its metrics carry 1/sqrt(m) of one sample's scatter. The evaluator expands a request at seed s
// into m runs at the seeds below, caches each as its own evaluation, and returns their mean.
#include <cstdint>
#include <vector>

#include "grainfit/calibrate/evaluator.hpp"

namespace grainfit::calibrate {

/// The seed of run j (0 ≤ j < m) of a point asked at seed s: s itself for j = 0 (so m = 1 is
/// the plain run, and a calibration with m > 1 reuses the cache of one with m = 1), else
/// s + j·2^32 (mod 2^64). The stages ask for s = sample.seed + 0..uncertainty_seeds (≤ 20
/// apart), so the derived seeds never meet a seed the stages use themselves.
std::uint64_t sub_seed(std::uint64_t seed, int j);

/// The mean of a point's runs (at least one), labelled as the first: metrics averaged; the
/// curves averaged point by point on the first run's strain grid, the others interpolated
/// linearly in εa (held at their ends beyond them); ok only if every run is; the first failed
/// run's error otherwise; wall time and steps summed; from the cache only if every run was.
EvalResult mean_of_seeds(const std::vector<EvalResult>& runs);

}  // namespace grainfit::calibrate
