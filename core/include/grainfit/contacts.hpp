#pragma once
// The flat pair table: every pair closer than R1 + R2 + skin (a Verlet list) together with the
// contact history of those that touch. One row per unordered pair (i < j), rows sorted by
// (i, j), so history is carried across a rebuild by one merge walk and the row order, hence
// every summation order, depends only on the configuration, never on the thread count.
#include <array>
#include <cstdint>
#include <vector>

#include "grainfit/vec3.hpp"

namespace grainfit {

enum PairFlags : std::uint8_t {
  kTouching = 1u << 0,  ///< the pair is a contact (it has history)
  kAdhesive = 1u << 1,  ///< the contact resists tension (eqs. 6-8)
};

struct PairTable {
  // Identity, fixed between rebuilds.
  std::vector<std::uint32_t> i, j;
  /// Periodic image of j seen from i, in cell lengths: branch = x_j − x_i + image·L.
  std::vector<std::array<std::int8_t, 4>> image;

  // History (eqs. 2-3, appendix), meaningful while kTouching is set.
  std::vector<std::uint8_t> flags;
  std::vector<Vec3> shear_force;          ///< N
  std::vector<Vec3> rolling_moment;       ///< N·m, on j
  std::vector<double> twisting_moment;    ///< N·m, on j, along the normal

  // Per-step results, written by the force pass (zero for pairs that do not touch).
  std::vector<Vec3> force_on_j;  ///< N (i receives the opposite)
  /// N·m, two per row: [2r] acts on i, [2r + 1] on j (indexed directly by a gather entry).
  /// Written for the integrator's gather only: by the pass without a ForceWorkspace for every
  /// contact, by the pass with one only for the rows of particles it leaves to the gather
  /// (ForceWorkspace::summed); the particles' resultants (Particles::torque) are the result to
  /// read. Skipping the other rows saves two 24-byte stores per contact and step (issue 12).
  std::vector<Vec3> torque;

  // Gather index: for particle k, rows [offset[k], offset[k+1]) of `entry` hold
  // (row << 1 | side) in increasing row order, side 1 when k is j.
  std::vector<std::uint32_t> particle_offset;
  std::vector<std::uint32_t> entry;
  /// Changes at every build_gather_index() (unique within the process; a copy keeps it): what
  /// is derived from the rows' identity can be kept until it changes (ForceWorkspace).
  std::uint64_t gather_version = 0;

  std::size_t size() const { return i.size(); }
  /// Branch vector of row r (m), from i's centre to j's periodic image: x_j − x_i + image·L.
  /// image·L is exact (image ∈ {−1, 0, 1}), so the result does not depend on whether the
  /// compiler fuses the sum into an FMA.
  Vec3 branch(std::size_t r, const Vec3* position, const Vec3& cell_length) const {
    const auto& im = image[r];
    return position[j[r]] - position[i[r]] + Vec3{im[0] * cell_length.x, im[1] * cell_length.y, im[2] * cell_length.z};
  }
  /// Drops row r's history and per-step results: the pair is not, or no longer, a contact.
  void reset_row(std::size_t r) {
    flags[r] = 0;
    shear_force[r] = {};
    rolling_moment[r] = {};
    twisting_moment[r] = 0;
    force_on_j[r] = {};
    torque[2 * r] = {};
    torque[2 * r + 1] = {};
  }
  void clear();
  void resize(std::size_t n);
  std::size_t touching_count() const;
  /// Eq. 7-8 switch-off for all contacts at once (end of compaction, §3.3 step 3).
  void clear_adhesion();
  /// Builds the gather index for `n_particles`.
  void build_gather_index(std::size_t n_particles);
};

}  // namespace grainfit
