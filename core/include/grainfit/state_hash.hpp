#pragma once
// Whether two runs are the same bits: FNV-1a (fnv1a.hpp) over the state a trajectory carries
// from step to step. Two builds or thread counts whose state hashes agree after the same steps
// ran bit-identical trajectories (tests/core/test_determinism, bench_step --hash 1, the README's
// recorded hashes).
#include <cstdint>

#include "grainfit/fnv1a.hpp"

namespace grainfit {

class Simulation;

/// FNV-1a of the bytes of the positions, velocities and spins, the pairs' shear forces Fs and
/// rolling moments Mr, and the cell's lengths, in that order.
std::uint64_t state_hash(const Simulation& s);

}  // namespace grainfit
