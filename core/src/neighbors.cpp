#include "grainfit/neighbors.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace grainfit {
namespace {

struct Candidate {
  std::uint32_t j;
  std::array<std::int8_t, 4> image;
};

// Distinct neighbour offsets of a bin along one axis with nb bins (periodic).
std::vector<int> bin_offsets(int nb) {
  if (nb == 1) return {0};
  if (nb == 2) return {0, 1};
  return {-1, 0, 1};
}

}  // namespace

Status NeighborList::rebuild(Particles& particles, const PeriodicCell& cell, double skin_m,
                             PairTable& pairs) {
  const std::size_t n = particles.size();
  const double rmax = particles.max_radius();
  skin_ = skin_m;
  max_range_ = 2.0 * rmax + skin_m;
  const double min_length = minimum_cell_length(rmax, skin_m);
  for (int k = 0; k < 3; ++k) {
    if (!(cell.length[k] >= min_length)) {
      std::ostringstream s;
      s << "periodic cell edge " << "xyz"[k] << " = " << cell.length[k]
        << " m is too small: it must be at least 2·(2·Rmax + skin) = " << min_length
        << " m for the minimum image to be unique (Rmax = " << rmax << " m, skin = " << skin_m
        << " m); use more particles or a larger cell";
      return Status::Invalid(s.str());
    }
  }

  for (auto& x : particles.position) x = cell.wrap(x);

  // Bin the particles (counting sort, deterministic).
  int nb[3];
  for (int k = 0; k < 3; ++k) nb[k] = std::max(1, static_cast<int>(std::floor(cell.length[k] / max_range_)));
  const std::size_t nbins = static_cast<std::size_t>(nb[0]) * nb[1] * nb[2];
  std::vector<std::uint32_t> bin_of(n);
  bin_start_.assign(nbins + 1, 0);
  for (std::size_t p = 0; p < n; ++p) {
    int b[3];
    for (int k = 0; k < 3; ++k)
      b[k] = std::min(nb[k] - 1, static_cast<int>(particles.position[p][k] / cell.length[k] * nb[k]));
    bin_of[p] = static_cast<std::uint32_t>((b[2] * nb[1] + b[1]) * nb[0] + b[0]);
    ++bin_start_[bin_of[p] + 1];
  }
  for (std::size_t b = 0; b < nbins; ++b) bin_start_[b + 1] += bin_start_[b];
  bin_particles_.resize(n);
  {
    std::vector<std::uint32_t> fill(bin_start_.begin(), bin_start_.end() - 1);
    for (std::size_t p = 0; p < n; ++p) bin_particles_[fill[bin_of[p]]++] = static_cast<std::uint32_t>(p);
  }
  const std::vector<int> off[3] = {bin_offsets(nb[0]), bin_offsets(nb[1]), bin_offsets(nb[2])};

  // Pairs i < j within R_i + R_j + skin, rows sorted by (i, j).
  next_.clear();
  std::vector<Candidate> cand;
  std::size_t rows = 0;
  std::vector<std::uint32_t> new_i, new_j;
  std::vector<std::array<std::int8_t, 4>> new_image;
  new_i.reserve(pairs.size() + n);
  new_j.reserve(pairs.size() + n);
  new_image.reserve(pairs.size() + n);
  for (std::size_t p = 0; p < n; ++p) {
    const Vec3 xi = particles.position[p];
    const double ri = particles.radius[p];
    const std::uint32_t bp = bin_of[p];
    const int bx = static_cast<int>(bp % nb[0]);
    const int by = static_cast<int>((bp / nb[0]) % nb[1]);
    const int bz = static_cast<int>(bp / (static_cast<std::size_t>(nb[0]) * nb[1]));
    cand.clear();
    for (int oz : off[2]) {
      const int z = (bz + oz + nb[2]) % nb[2];
      for (int oy : off[1]) {
        const int y = (by + oy + nb[1]) % nb[1];
        for (int ox : off[0]) {
          const int x = (bx + ox + nb[0]) % nb[0];
          const std::size_t b = (static_cast<std::size_t>(z) * nb[1] + y) * nb[0] + x;
          for (std::uint32_t s = bin_start_[b]; s < bin_start_[b + 1]; ++s) {
            const std::uint32_t q = bin_particles_[s];
            if (q <= p) continue;
            const Vec3 raw = particles.position[q] - xi;
            const Vec3 d = cell.minimum_image(raw);
            const double range = ri + particles.radius[q] + skin_m;
            if (norm2(d) >= range * range) continue;
            Candidate c{q, {0, 0, 0, 0}};
            for (int k = 0; k < 3; ++k)
              c.image[k] = static_cast<std::int8_t>(std::lround((d[k] - raw[k]) / cell.length[k]));
            cand.push_back(c);
          }
        }
      }
    }
    std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) { return a.j < b.j; });
    for (const Candidate& c : cand) {
      new_i.push_back(static_cast<std::uint32_t>(p));
      new_j.push_back(c.j);
      new_image.push_back(c.image);
    }
    rows += cand.size();
  }

  // Carry the history of persisting pairs (both tables sorted by (i, j)).
  next_.resize(rows);
  next_.i.swap(new_i);
  next_.j.swap(new_j);
  next_.image.swap(new_image);
  std::size_t o = 0;
  const std::size_t old_rows = pairs.size();
  for (std::size_t r = 0; r < rows; ++r) {
    const std::uint64_t key = (static_cast<std::uint64_t>(next_.i[r]) << 32) | next_.j[r];
    while (o < old_rows && ((static_cast<std::uint64_t>(pairs.i[o]) << 32) | pairs.j[o]) < key) {
      // A touching pair that left the list is farther than the skin: the contact is gone.
      ++o;
    }
    if (o < old_rows && ((static_cast<std::uint64_t>(pairs.i[o]) << 32) | pairs.j[o]) == key) {
      next_.flags[r] = pairs.flags[o];
      next_.shear_force[r] = pairs.shear_force[o];
      next_.rolling_moment[r] = pairs.rolling_moment[o];
      next_.twisting_moment[r] = pairs.twisting_moment[o];
      next_.force_on_j[r] = pairs.force_on_j[o];
      next_.torque[2 * r] = pairs.torque[2 * o];
      next_.torque[2 * r + 1] = pairs.torque[2 * o + 1];
      ++o;
    } else {
      next_.reset_row(r);
    }
  }
  next_.build_gather_index(n);
  std::swap(pairs, next_);

  position_at_build_ = particles.position;
  length_at_build_ = cell.length;
  ++rebuilds_;
  return Status::Ok();
}

bool NeighborList::needs_rebuild(double max_displacement2, const PeriodicCell& cell) const {
  double drift = 0;
  for (int k = 0; k < 3; ++k) drift = std::max(drift, std::abs(cell.length[k] / length_at_build_[k] - 1.0));
  return 2.0 * std::sqrt(max_displacement2) + drift * max_range_ >= skin_;
}

}  // namespace grainfit
