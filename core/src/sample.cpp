#include "grainfit/sample.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace grainfit {
namespace {

Status bad(const std::string& what) { return Status::Invalid("sample: " + what); }

// Diameters by number from a mass gradation: within each segment of the curve the mass
// fraction ΔF is spread uniformly in diameter, so the number of particles goes as ΔF / d³.
std::vector<double> diameters_from_gradation(const SampleOptions& o, Random& rng) {
  std::vector<GradationPoint> g = o.gradation;
  const double lo = o.truncate_fine_pct, hi = 100.0 - o.truncate_coarse_pct;
  // Clip the curve to [lo, hi] % finer, interpolating the end diameters.
  std::vector<GradationPoint> c;
  for (std::size_t k = 0; k + 1 < g.size(); ++k) {
    const GradationPoint a = g[k], b = g[k + 1];
    if (b.finer_pct <= lo || a.finer_pct >= hi || b.finer_pct <= a.finer_pct) continue;
    auto at = [&](double f) {
      const double t = (f - a.finer_pct) / (b.finer_pct - a.finer_pct);
      return GradationPoint{a.diameter_m + t * (b.diameter_m - a.diameter_m), f};
    };
    const GradationPoint s = a.finer_pct < lo ? at(lo) : a;
    const GradationPoint e = b.finer_pct > hi ? at(hi) : b;
    if (c.empty() || c.back().diameter_m != s.diameter_m) c.push_back(s);
    c.push_back(e);
  }
  std::vector<double> weight(c.size() > 0 ? c.size() - 1 : 0);
  double total = 0;
  for (std::size_t k = 0; k + 1 < c.size(); ++k) {
    const double dm = 0.5 * (c[k].diameter_m + c[k + 1].diameter_m);
    weight[k] = (c[k + 1].finer_pct - c[k].finer_pct) / (dm * dm * dm);
    total += weight[k];
  }
  std::vector<double> d(o.n_particles);
  for (double& v : d) {
    double u = rng.uniform() * total;
    std::size_t k = 0;
    while (k + 1 < weight.size() && u >= weight[k]) u -= weight[k++];
    const double t = rng.uniform();
    v = o.length_scale * (c[k].diameter_m + t * (c[k + 1].diameter_m - c[k].diameter_m));
  }
  return d;
}

}  // namespace

Status SampleOptions::validate() const {
  if (n_particles < 2 || n_particles > 50'000'000)
    return bad("n_particles = " + std::to_string(n_particles) + " is out of range; allowed: [2, 5e7]");
  if (!(std::isfinite(density_kg_m3) && density_kg_m3 > 0)) return bad("density must be > 0 kg/m3");
  if (!(cloud_solid_fraction > 0 && cloud_solid_fraction <= 0.35))
    return bad("cloud_solid_fraction = " + std::to_string(cloud_solid_fraction) +
               " is out of range; allowed: (0, 0.35] (random placement jams above)");
  if (gradation.empty()) {
    if (!(std::isfinite(radius_min_m) && radius_min_m > 0))
      return bad("radius_min_m = " + std::to_string(radius_min_m) + " must be > 0");
    if (!(std::isfinite(radius_max_m) && radius_max_m >= radius_min_m))
      return bad("radius_max_m = " + std::to_string(radius_max_m) + " must be >= radius_min_m");
    return Status::Ok();
  }
  if (gradation.size() < 2) return bad("a gradation needs at least 2 points");
  for (std::size_t k = 0; k < gradation.size(); ++k) {
    const auto& p = gradation[k];
    if (!(p.diameter_m > 0 && std::isfinite(p.diameter_m)) || !(p.finer_pct >= 0 && p.finer_pct <= 100))
      return bad("gradation point " + std::to_string(k) + " needs diameter > 0 and 0 <= % finer <= 100");
    if (k > 0 && (p.diameter_m <= gradation[k - 1].diameter_m || p.finer_pct < gradation[k - 1].finer_pct))
      return bad("gradation point " + std::to_string(k) + ": diameters must increase and % finer must not decrease");
  }
  if (!(truncate_fine_pct >= 0 && truncate_coarse_pct >= 0 && truncate_fine_pct + truncate_coarse_pct < 90))
    return bad("truncation percentages must be >= 0 and sum to less than 90");
  if (!(length_scale > 0 && std::isfinite(length_scale))) return bad("length_scale must be > 0");
  if (gradation.front().finer_pct > truncate_fine_pct || gradation.back().finer_pct < 100 - truncate_coarse_pct)
    return bad("the gradation must span the kept range of % finer");
  return Status::Ok();
}

Result<std::vector<double>> draw_radii(const SampleOptions& o) {
  if (Status s = o.validate(); !s) return s;
  Random rng(o.seed);
  std::vector<double> r(o.n_particles);
  if (o.gradation.empty()) {
    for (double& v : r) v = o.radius_min_m + rng.uniform() * (o.radius_max_m - o.radius_min_m);
  } else {
    r = diameters_from_gradation(o, rng);
    for (double& v : r) v *= 0.5;
  }
  std::sort(r.begin(), r.end(), std::greater<>());
  return r;
}

Result<Sample> make_cloud(const SampleOptions& o) {
  auto radii_or = draw_radii(o);
  if (!radii_or.ok()) return radii_or.status();
  const std::vector<double>& radii = radii_or.value();
  double vs = 0;
  for (double r : radii) vs += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double L = std::cbrt(vs / o.cloud_solid_fraction);
  Sample out;
  out.cell.length = out.cell.reference_length = {L, L, L};

  // Hash grid of bin size 2·Rmax: overlaps need only the 27 neighbouring bins.
  const double rmax = radii.front();
  const int nb = std::max(1, static_cast<int>(L / (2.0 * rmax)));
  const double bin = L / nb;
  std::vector<std::vector<std::uint32_t>> grid(static_cast<std::size_t>(nb) * nb * nb);
  auto bin_of = [&](double c) { return std::min(nb - 1, static_cast<int>(c / bin)); };
  std::vector<Vec3> placed;
  placed.reserve(radii.size());
  Random rng(o.seed ^ 0x5EEDC10Dull);
  const int max_attempts = 20000;
  for (std::size_t k = 0; k < radii.size(); ++k) {
    const double r = radii[k];
    bool ok = false;
    for (int attempt = 0; attempt < max_attempts && !ok; ++attempt) {
      const Vec3 x{rng.uniform() * L, rng.uniform() * L, rng.uniform() * L};
      const int bx = bin_of(x.x), by = bin_of(x.y), bz = bin_of(x.z);
      ok = true;
      for (int dz = -1; dz <= 1 && ok; ++dz)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            const std::size_t b = (static_cast<std::size_t>((bz + dz + nb) % nb) * nb + (by + dy + nb) % nb) * nb +
                                  (bx + dx + nb) % nb;
            for (std::uint32_t q : grid[b]) {
              const Vec3 d = out.cell.minimum_image(placed[q] - x);
              const double s = r + radii[q];
              if (norm2(d) < s * s) { ok = false; break; }
            }
          }
      if (ok) {
        grid[(static_cast<std::size_t>(bz) * nb + by) * nb + bx].push_back(static_cast<std::uint32_t>(placed.size()));
        placed.push_back(x);
      }
    }
    if (!ok) {
      std::ostringstream s;
      s << "sample: could not place particle " << k << " of " << radii.size() << " without overlap at solid fraction "
        << o.cloud_solid_fraction << "; lower cloud_solid_fraction";
      return Status::Invalid(s.str());
    }
  }
  // Spatial order (by bin) so that neighbours sit close in memory.
  std::vector<std::uint32_t> order(placed.size());
  for (std::uint32_t k = 0; k < order.size(); ++k) order[k] = k;
  auto key = [&](std::uint32_t k) {
    return (static_cast<std::size_t>(bin_of(placed[k].z)) * nb + bin_of(placed[k].y)) * nb + bin_of(placed[k].x);
  };
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
  for (std::uint32_t k : order) out.particles.add(placed[k], radii[k], o.density_kg_m3);
  return out;
}

}  // namespace grainfit
