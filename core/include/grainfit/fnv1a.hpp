#pragma once
// FNV-1a, 64-bit (Fowler, Noll, Vo): the one hash of bytes in the project. The state hash
// (state_hash.hpp) runs it over a simulation's state; the calibration over its cache keys'
// text and over its input files for the report's provenance.
#include <cstddef>
#include <cstdint>

namespace grainfit {

inline constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ull;

/// FNV-1a of `bytes` bytes at `data`, continuing from `h` (kFnv1aOffset for a fresh hash), so
/// that a stream can be hashed piece by piece.
inline std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = kFnv1aOffset) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < bytes; ++k) h = (h ^ p[k]) * 0x100000001b3ull;  // FNV-1a's 64-bit prime
  return h;
}

}  // namespace grainfit
