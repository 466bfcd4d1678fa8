#pragma once
// O(N) broad phase: particles binned in cells of at least the largest interaction range, a
// Verlet list of all pairs within R1 + R2 + skin, rebuilt when the configuration has moved by
// more than the skin can absorb. Contact history survives rebuilds (merge by (i, j)).
#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/particles.hpp"
#include "grainfit/status.hpp"

namespace grainfit {

class WorkerTeam;

class NeighborList {
 public:
  /// Rebuilds `pairs` for the current positions with the given skin (m), carrying the history
  /// of pairs that persist. Wraps positions into the cell. Fails if the cell is too small for
  /// the minimum image to be unique (any edge below 2·(2·Rmax + skin)). `threaded`: search
  /// and merge on a team, `workers` if given, else an OpenMP region (the table is the same
  /// either way).
  Status rebuild(Particles& particles, const PeriodicCell& cell, double skin_m, PairTable& pairs,
                 bool threaded = true, WorkerTeam* workers = nullptr);

  /// True when some pair may have come within range unseen: twice the largest non-affine
  /// displacement since the build (from the integrator, m²) plus the affine change of the
  /// interaction range exceeds the skin.
  bool needs_rebuild(double max_displacement2, const PeriodicCell& cell) const;

  const std::vector<Vec3>& position_at_build() const { return position_at_build_; }
  const Vec3& length_at_build() const { return length_at_build_; }
  double skin() const { return skin_; }
  std::size_t rebuild_count() const { return rebuilds_; }
  /// Smallest edge the cell may have for this particle set and skin (m).
  static double minimum_cell_length(double max_radius, double skin_m) { return 2.0 * (2.0 * max_radius + skin_m); }

 private:
  std::vector<Vec3> position_at_build_;
  Vec3 length_at_build_{1, 1, 1};
  double skin_ = 0;
  double max_range_ = 0;  // 2·Rmax + skin
  std::size_t rebuilds_ = 0;
  // Scratch, kept to avoid reallocations.
  std::vector<std::uint32_t> bin_start_, bin_particles_, bin_of_;
  std::vector<double> binned_x_, binned_y_, binned_z_, binned_r_;  // m, in bin_particles_ order
  /// Rows found per thread (its contiguous range of particles i), before they are joined. One
  /// cache line each: the threads push to their own vectors, and two threads' vector ends in
  /// one line made that line move between the cores at every push (at N = 10,000 the slower of
  /// two threads searched for 1.7–2.0 ms, now 1.3–1.4 ms).
  struct alignas(64) Found {
    std::vector<std::uint32_t> i, j;
    std::vector<std::array<std::int8_t, 4>> image;
  };
  std::vector<Found> found_;
  PairTable next_;
};

}  // namespace grainfit
