// Fuzzes load_curve_csv (the grainfit curve CSV: '#' metadata, header, numbers), then checks the
// documented guarantees of an accepted curve and resamples it as the calibration does.
#include <cmath>
#include <cstdlib>

#include "fuzz_util.hpp"
#include "grainfit/calibrate/curves.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace grainfit::calibrate;
  const std::string path = grainfit::fuzz::write_file("curve.csv", grainfit::fuzz::as_text(data, size));
  (void)is_stdb_file(path);
  auto curve = load_curve_csv(path);
  grainfit::fuzz::explain("load_curve_csv", curve.status().message());
  if (!curve.ok()) {
    if (curve.status().message().empty()) std::abort();
    return 0;
  }
  const Curve& c = curve.value();
  const std::size_t n = c.size();
  if (n < 3 || c.q_kPa.size() != n || (!c.eps_v_pct.empty() && c.eps_v_pct.size() != n) ||
      (!c.p_kPa.empty() && c.p_kPa.size() != n) || (c.kind != "drained" && c.kind != "undrained") ||
      !(c.Pc_kPa > 0) || !std::isfinite(c.Pc_kPa))
    std::abort();
  for (std::size_t i = 1; i < n; ++i)
    if (!(c.eps_a_pct[i] > c.eps_a_pct[i - 1])) std::abort();  // strictly increasing, as documented
  std::vector<double> grid;
  const double lo = c.eps_a_pct.front(), hi = c.eps_a_pct.back();
  for (int k = 0; k <= 32; ++k) grid.push_back(lo + (hi - lo) * k / 32.0);
  grid.push_back(std::nan(""));
  (void)resample(c.eps_a_pct, c.q_kPa, grid);
  if (!c.eps_v_pct.empty()) (void)resample(c.eps_a_pct, c.eps_v_pct, grid);
  return 0;
}
