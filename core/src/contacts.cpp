#include "grainfit/contacts.hpp"

#include <atomic>

namespace grainfit {

void PairTable::clear() { resize(0); }

void PairTable::resize(std::size_t n) {
  i.resize(n);
  j.resize(n);
  image.resize(n);
  flags.resize(n);
  shear_force.resize(n);
  rolling_moment.resize(n);
  twisting_moment.resize(n);
  force_on_j.resize(n);
  torque.resize(2 * n);
}

std::size_t PairTable::touching_count() const {
  std::size_t c = 0;
  for (auto f : flags) c += (f & kTouching) ? 1 : 0;
  return c;
}

void PairTable::clear_adhesion() {
  for (auto& f : flags) f = static_cast<std::uint8_t>(f & ~kAdhesive);
}

void PairTable::build_gather_index(std::size_t n_particles) {
  particle_offset.assign(n_particles + 1, 0);
  for (std::size_t r = 0; r < size(); ++r) {
    ++particle_offset[i[r] + 1];
    ++particle_offset[j[r] + 1];
  }
  for (std::size_t k = 0; k < n_particles; ++k) particle_offset[k + 1] += particle_offset[k];
  entry.resize(2 * size());
  std::vector<std::uint32_t> fill(particle_offset.begin(), particle_offset.end() - 1);
  for (std::size_t r = 0; r < size(); ++r) {  // row order: each particle's list comes out sorted
    const auto row = static_cast<std::uint32_t>(r);
    entry[fill[i[r]]++] = row << 1;
    entry[fill[j[r]]++] = (row << 1) | 1u;
  }
  static std::atomic<std::uint64_t> builds{0};
  gather_version = ++builds;
}

}  // namespace grainfit
