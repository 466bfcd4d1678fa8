#include "grainfit/calibrate/number_text.hpp"
#include "grainfit/calibrate/density.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace grainfit::calibrate {
namespace {

double void_ratio(double n) { return n / (1 - n); }
double porosity(double e) { return e / (1 + e); }

}  // namespace

std::vector<EvalRequest> reachable_scan(const CalibrationConfig& c, const DensityGroup& g, const LabTest& at,
                                        const Params& p, std::uint64_t seed) {
  // The scan names each preparation through a knob whose σA,max is the largest σA scanned.
  const double pc = g.reference_Pc_kPa;
  const double sigma_top = std::min(c.sigmaA_kPa.hi, c.collapse_scan_max_ratio * pc);
  DensityKnob scan;
  scan.sigmaA_max_kPa = sigma_top;
  scan.phi_c_comp_min_deg = c.phi_c_comp_deg.lo;
  std::vector<double> knobs;
  const bool lubricate = g.preparation == PreparationKind::kAuto || g.preparation == PreparationKind::kLubrication;
  const bool adhere = g.preparation == PreparationKind::kAuto || g.preparation == PreparationKind::kAdhesion;
  if (lubricate) knobs.insert(knobs.end(), {-1.0, -0.5});
  knobs.push_back(0.0);
  if (adhere && sigma_top > 0)
    for (double ratio : {0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0})
      if (ratio * pc < sigma_top * (1 - 1e-9)) knobs.push_back(ratio * pc / sigma_top);
  if (adhere && sigma_top > 0) knobs.push_back(1.0);
  std::vector<EvalRequest> out;
  for (double k : knobs) {
    EvalRequest r;
    r.params = p;
    r.params.knob = k;
    r.test = &at;
    r.knob = scan;
    r.seed = seed;
    r.prepare_only = true;
    r.stage = "reachable";
    r.group = g.name;
    out.push_back(r);
  }
  return out;
}

ReachableDensity summarise_scan(const std::vector<EvalRequest>& scan, const std::vector<EvalResult>& results,
                                double phi_c_deg) {
  ReachableDensity r;
  r.phi_c_deg = phi_c_deg;
  if (!scan.empty()) r.Pc_kPa = scan.front().test->Pc_kPa;
  for (std::size_t k = 0; k < scan.size() && k < results.size(); ++k) {
    const PreparationSettings s = knob_to_preparation(scan[k].knob, scan[k].params);
    r.points.push_back({s.sigmaA_kPa, s.phi_c_comp_deg, results[k].n0, results[k].ok});
  }
  double best = -1;
  for (const ReachablePoint& p : r.points) {
    if (!p.ok) continue;
    if (!std::isfinite(r.n_min) || p.n0 < r.n_min) r.n_min = p.n0;
    if (p.n0 > best) best = p.n0, r.sigmaA_at_n_max_kPa = p.sigmaA_kPa;
    if (p.sigmaA_kPa > 0) r.n_at_largest_sigmaA = p.n0;
  }
  if (best > 0) r.n_max = best;
  // A collapse is a fall beyond the peak larger than the seed scatter of n0 (about 0.004 at
  // 2,000 spheres, experiments/README.md), not a wiggle.
  r.collapse = std::isfinite(r.n_at_largest_sigmaA) && r.n_max - r.n_at_largest_sigmaA > 0.005;
  return r;
}

DensityKnob knob_for_group(const CalibrationConfig& c, const DensityGroup& g, const ReachableDensity& r) {
  DensityKnob k;
  k.phi_c_comp_min_deg = c.phi_c_comp_deg.lo;
  k.sigmaA_max_kPa = r.sigmaA_at_n_max_kPa;
  switch (g.preparation) {
    case PreparationKind::kAuto: k.lo = -1, k.hi = k.sigmaA_max_kPa > 0 ? 1 : 0; break;
    case PreparationKind::kAdhesion: k.lo = 0, k.hi = k.sigmaA_max_kPa > 0 ? 1 : 0; break;
    case PreparationKind::kLubrication: k.lo = -1, k.hi = 0; break;
    case PreparationKind::kNone: k.lo = k.hi = 0; break;
  }
  return k;
}

double knob_of_point(const DensityKnob& knob, const ReachablePoint& p, double phi_c_deg) {
  if (p.sigmaA_kPa > 0) return knob.sigmaA_max_kPa > 0 ? p.sigmaA_kPa / knob.sigmaA_max_kPa : 0;
  const double lo = std::min(knob.phi_c_comp_min_deg, phi_c_deg);
  return phi_c_deg > lo ? -(phi_c_deg - p.phi_c_comp_deg) / (phi_c_deg - lo) : 0;
}

double density_target_n0(const CalibrationConfig& c, const DensityGroup& g, const ReachableDensity& r) {
  if (c.density_measure == DensityMeasure::kPorosity) {
    // The tests at the reference pressure, where the scan was made; the group mean otherwise.
    double sum = 0;
    int n = 0;
    for (std::size_t k : g.tests) {
      const LabTest& t = c.tests[k];
      if (t.n0 && std::abs(t.Pc_kPa - g.reference_Pc_kPa) <= 0.05 * g.reference_Pc_kPa) sum += *t.n0, ++n;
    }
    if (n) return sum / n;
    return g.n0 ? *g.n0 : std::nan("");
  }
  if (!g.Dr_pct || !std::isfinite(r.n_min) || !std::isfinite(r.n_max)) return std::nan("");
  const double e_max = void_ratio(r.n_max), e_min = void_ratio(r.n_min);
  return porosity(e_max - *g.Dr_pct / 100 * (e_max - e_min));
}

double model_relative_density_pct(const ReachableDensity& r, double n0) {
  if (!std::isfinite(r.n_min) || !std::isfinite(r.n_max) || !(r.n_max > r.n_min)) return std::nan("");
  const double e_max = void_ratio(r.n_max), e_min = void_ratio(r.n_min);
  return 100 * (e_max - void_ratio(n0)) / (e_max - e_min);
}

std::string reachability_problem(const CalibrationConfig& c, const DensityGroup& g, const ReachableDensity& r,
                                 double n0_target) {
  if (!std::isfinite(n0_target) || !std::isfinite(r.n_min)) return "";
  // Half the seed scatter of n0 either side counts as reached.
  const double slack = 0.002;
  const std::string range = "the preparations of group '" + g.name + "' reach n0 " + number_text(r.n_min, "%.4f") + " to " +
                            number_text(r.n_max, "%.4f") + " at Pc = " + number_text(r.Pc_kPa, "%.0f") + " kPa with the configured compaction protocol";
  if (n0_target > r.n_max + slack) {
    std::string how = "looser samples need ";
    if (c.fidelity.compaction_strain_rate_per_s == 0)
      how += "a slower compaction (fidelity.compaction_strain_rate_per_s, e.g. 0.1 /s, makes adhesive samples looser";
    else
      how += "another compaction rate (fidelity.compaction_strain_rate_per_s";
    how += r.collapse ? "; here sigma_A beyond " + number_text(r.sigmaA_at_n_max_kPa, "%.0f") +
                            " kPa collapses at the release, to n0 " + number_text(r.n_at_largest_sigmaA, "%.4f") + ")"
                      : "), or more adhesion (fit.sigmaA_kPa's upper bound, fit.sigmaA_max_over_Pc)";
    return "target n0 " + number_text(n0_target, "%.4f") + " is looser than " + range + "; " + how;
  }
  if (n0_target < r.n_min - slack)
    return "target n0 " + number_text(n0_target, "%.4f") + " is denser than " + range +
           "; denser samples need more lubrication (a lower fit.phi_c_comp_deg bound, down to 0 deg)";
  return "";
}

double knob_for_n0(const DensityKnob& knob, const ReachableDensity& r, double n0_target) {
  std::vector<std::pair<double, double>> pts;  // (k, n0) on the rising branch
  for (const ReachablePoint& p : r.points) {
    if (!p.ok || p.sigmaA_kPa > knob.sigmaA_max_kPa * (1 + 1e-9)) continue;
    const double k = knob_of_point(knob, p, r.phi_c_deg);
    if (k >= knob.lo - 1e-9 && k <= knob.hi + 1e-9) pts.emplace_back(k, p.n0);
  }
  if (pts.empty()) return std::clamp(0.0, knob.lo, knob.hi);
  std::sort(pts.begin(), pts.end());
  // Running maximum: the scan's seed noise must not make the inverse jump back and forth.
  for (std::size_t k = 1; k < pts.size(); ++k) pts[k].second = std::max(pts[k].second, pts[k - 1].second);
  if (n0_target <= pts.front().second) return pts.front().first;
  for (std::size_t k = 1; k < pts.size(); ++k)
    if (n0_target <= pts[k].second) {
      const auto [k0, n0] = pts[k - 1];
      const auto [k1, n1] = pts[k];
      return n1 > n0 ? k0 + (n0_target - n0) / (n1 - n0) * (k1 - k0) : k1;
    }
  return pts.back().first;
}

}  // namespace grainfit::calibrate
