#pragma once
// Hashes that say whether two runs are the same bits: FNV-1a (64-bit) over bytes, and over the
// state a trajectory carries from step to step. Two builds or thread counts whose state hashes
// agree after the same steps ran bit-identical trajectories (tests/core/test_determinism,
// bench_step --hash 1, the README's recorded hashes). A cache key or a file's provenance uses the
// same FNV-1a over its text.
#include <cstddef>
#include <cstdint>

namespace grainfit {

class Simulation;

inline constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ull;

/// FNV-1a of `bytes` bytes at `data`, continuing from `h` (kFnv1aOffset for a fresh hash), so
/// that a stream can be hashed piece by piece.
std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = kFnv1aOffset);

/// FNV-1a of the bytes of the positions, velocities and spins, the pairs' shear forces Fs and
/// rolling moments Mr, and the cell's lengths, in that order.
std::uint64_t state_hash(const Simulation& s);

}  // namespace grainfit
