#include "grainfit/neighbors.hpp"


#include <algorithm>
#include <cmath>
#include <sstream>

#include "grainfit/team_barrier.hpp"
#include "grainfit/worker_team.hpp"
#include "neighbor_scan.hpp"
#include "team_region.hpp"

namespace grainfit {
namespace {

struct Candidate {
  std::uint32_t j;
  std::array<std::int8_t, 4> image;
};

// Below this many particles the search runs on one thread (a rebuild then takes tens of µs).
constexpr std::size_t kMinParticlesForThreads = 2048;

// |d|² as GCC contracted norm2 here where the target has FMA: z·z + (x·x + y·y); without FMA
// (portable build) nothing was fused, and nothing is.
inline double norm2_as_before(const Vec3& d) {
#ifdef __FMA__
  return std::fma(d.z, d.z, std::fma(d.x, d.x, d.y * d.y));
#else
  return norm2(d);
#endif
}

// Distinct neighbour offsets of a bin along one axis with nb bins (periodic).
std::vector<int> bin_offsets(int nb) {
  if (nb == 1) return {0};
  if (nb == 2) return {0, 1};
  return {-1, 0, 1};
}

}  // namespace

Status NeighborList::rebuild(Particles& particles, const PeriodicCell& cell, double skin_m,
                             PairTable& pairs, bool threaded, WorkerTeam* workers) {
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

  for (auto& x : particles.position) x = cell.wrap(x);  // most are inside: no call (cell.hpp)

  // Bin the particles (counting sort, deterministic).
  int nb[3];
  for (int k = 0; k < 3; ++k) nb[k] = std::max(1, static_cast<int>(std::floor(cell.length[k] / max_range_)));
  const std::size_t nbins = static_cast<std::size_t>(nb[0]) * nb[1] * nb[2];
  bin_of_.resize(n);
  bin_start_.assign(nbins + 1, 0);
  for (std::size_t p = 0; p < n; ++p) {
    int b[3];
    for (int k = 0; k < 3; ++k)
      b[k] = std::min(nb[k] - 1, static_cast<int>(particles.position[p][k] / cell.length[k] * nb[k]));
    bin_of_[p] = static_cast<std::uint32_t>((b[2] * nb[1] + b[1]) * nb[0] + b[0]);
    ++bin_start_[bin_of_[p] + 1];
  }
  for (std::size_t b = 0; b < nbins; ++b) bin_start_[b + 1] += bin_start_[b];
  bin_particles_.resize(n);
  {
    std::vector<std::uint32_t> fill(bin_start_.begin(), bin_start_.end() - 1);
    for (std::size_t p = 0; p < n; ++p) bin_particles_[fill[bin_of_[p]]++] = static_cast<std::uint32_t>(p);
  }
  // The scan reads the candidates in bin order, as structure of arrays.
  binned_x_.resize(n);
  binned_y_.resize(n);
  binned_z_.resize(n);
  binned_r_.resize(n);
  for (std::size_t e = 0; e < n; ++e) {
    const Vec3& xq = particles.position[bin_particles_[e]];
    binned_x_[e] = xq.x;
    binned_y_[e] = xq.y;
    binned_z_[e] = xq.z;
    binned_r_[e] = particles.radius[bin_particles_[e]];
  }
  const neighbor_scan::Binned binned{binned_x_.data(), binned_y_.data(), binned_z_.data(), binned_r_.data(),
                                     bin_particles_.data()};
  const std::vector<int> off[3] = {bin_offsets(nb[0]), bin_offsets(nb[1]), bin_offsets(nb[2])};
  std::uint32_t max_bin = 0;
  for (std::size_t b = 0; b < nbins; ++b) max_bin = std::max(max_bin, bin_start_[b + 1] - bin_start_[b]);

  // Pairs i < j within R_i + R_j + skin, rows sorted by (i, j): each thread searches a
  // contiguous range of i, in order, and the ranges are joined in order, so the table does not
  // depend on the thread count.
  const bool team = threaded && n >= kMinParticlesForThreads;
  const Vec3* x = particles.position.data();
  const double* radius = particles.radius.data();
  const std::uint32_t* bin_of = bin_of_.data();
  const std::uint32_t* bin_start = bin_start_.data();
  std::vector<std::size_t> first_row;
  TeamBarrier barrier;  // the threads may be an OpenMP region's or a WorkerTeam's
  run_on_team(team, workers, [&](int thread, int threads) {
    const std::size_t nt = static_cast<std::size_t>(threads);
    const std::size_t t = static_cast<std::size_t>(thread);
    if (t == 0) {
      if (found_.size() < nt) found_.resize(nt);
      first_row.assign(nt + 1, 0);
    }
    barrier.arrive_and_wait(threads);
    Found& out = found_[t];
    out.i.clear();
    out.j.clear();
    out.image.clear();
    std::vector<Candidate> cand;
    std::vector<std::uint32_t> near(max_bin * 27 + 8);  // candidates past the axis test, per i (+ 8: scan's slack)
    for (std::size_t p = n * t / nt; p < n * (t + 1) / nt; ++p) {
      const Vec3 xi = x[p];
      const double ri = radius[p];
      const std::uint32_t bp = bin_of[p];
      const int bx = static_cast<int>(bp % nb[0]);
      const int by = static_cast<int>((bp / nb[0]) % nb[1]);
      const int bz = static_cast<int>(bp / (static_cast<std::size_t>(nb[0]) * nb[1]));
      const neighbor_scan::Probe probe{static_cast<std::uint32_t>(p), xi.x, xi.y, xi.z, ri, skin_m,
                                       cell.length.x, cell.length.y, cell.length.z};
      cand.clear();
      std::size_t n_near = 0;
      for (int oz : off[2]) {
        const int z = (bz + oz + nb[2]) % nb[2];
        for (int oy : off[1]) {
          const int y = (by + oy + nb[1]) % nb[1];
          // The row's x bins bx − 1, bx, bx + 1 (periodic) as runs of consecutive bins: one run
          // inside the row, two where it wraps, the whole row when it has three bins or fewer.
          const std::size_t row = (static_cast<std::size_t>(z) * nb[1] + y) * nb[0];
          auto run = [&](std::size_t b0, std::size_t b1) {  // bins [b0, b1) of the row
            n_near = neighbor_scan::scan(binned, probe, bin_start[row + b0], bin_start[row + b1], near.data(), n_near);
          };
          const std::size_t nx = static_cast<std::size_t>(nb[0]);
          if (nx <= 3) {
            run(0, nx);
          } else if (bx == 0) {
            run(0, 2);
            run(nx - 1, nx);
          } else if (static_cast<std::size_t>(bx) == nx - 1) {
            run(0, 1);
            run(nx - 2, nx);
          } else {
            run(static_cast<std::size_t>(bx) - 1, static_cast<std::size_t>(bx) + 2);
          }
        }
      }
      for (std::size_t e = 0; e < n_near; ++e) {
        const std::uint32_t q = near[e];
        const Vec3 raw = x[q] - xi;
        // The centres are in the cell, so the shift is −1, 0 or 1; the image is its opposite
        // (NaN: 0), which lround((d − raw)/L) gave before, without three calls and divisions.
        Vec3 shift;
        const Vec3 d = cell.minimum_image(raw, shift);
        const double range = ri + radius[q] + skin_m;
        if (norm2_as_before(d) >= range * range) continue;
        Candidate c{q, {0, 0, 0, 0}};
        for (int k = 0; k < 3; ++k) c.image[k] = static_cast<std::int8_t>(shift[k] > 0.5 ? -1 : shift[k] < -0.5 ? 1 : 0);
        cand.push_back(c);
      }
      std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) { return a.j < b.j; });
      for (const Candidate& c : cand) {
        out.i.push_back(static_cast<std::uint32_t>(p));
        out.j.push_back(c.j);
        out.image.push_back(c.image);
      }
    }
    first_row[t + 1] = out.i.size();
    barrier.arrive_and_wait(threads);
    if (t == 0) {
      for (std::size_t u = 0; u < nt; ++u) first_row[u + 1] += first_row[u];
      // Every row's fields are written below (identity here, then history carried or reset), so
      // the table is resized without clearing it first.
      next_.resize(first_row[nt]);
    }
    barrier.arrive_and_wait(threads);
    const std::size_t r0 = first_row[t];
    std::copy(out.i.begin(), out.i.end(), next_.i.begin() + static_cast<std::ptrdiff_t>(r0));
    std::copy(out.j.begin(), out.j.end(), next_.j.begin() + static_cast<std::ptrdiff_t>(r0));
    std::copy(out.image.begin(), out.image.end(), next_.image.begin() + static_cast<std::ptrdiff_t>(r0));

    // Carry the history of persisting pairs (both tables sorted by (i, j)): this thread's rows
    // from the first old row not below its first row.
    const std::size_t r1 = first_row[t + 1];
    const std::size_t old_rows = pairs.size();
    const auto key = [](const PairTable& tab, std::size_t r) {
      return (static_cast<std::uint64_t>(tab.i[r]) << 32) | tab.j[r];
    };
    std::size_t o = 0;
    if (r0 < r1) {
      std::size_t lo = 0, hi = old_rows;
      const std::uint64_t k0 = key(next_, r0);
      while (lo < hi) {  // first old row with key >= k0
        const std::size_t mid = lo + (hi - lo) / 2;
        if (key(pairs, mid) < k0) lo = mid + 1;
        else hi = mid;
      }
      o = lo;
    }
    for (std::size_t r = r0; r < r1; ++r) {
      const std::uint64_t kr = key(next_, r);
      // A touching pair that left the list is farther than the skin: the contact is gone.
      while (o < old_rows && key(pairs, o) < kr) ++o;
      if (o < old_rows && key(pairs, o) == kr) {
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
  });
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
