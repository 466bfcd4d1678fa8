// Curves in general: load_curve, which picks the reader by the file's format, the checks every
// loaded curve passes whichever reader made it, and resampling onto a grid.
#include "grainfit/calibrate/curves.hpp"

#include <algorithm>
#include <limits>

#include "text_table.hpp"

namespace grainfit::calibrate {

namespace detail {
namespace {

constexpr std::size_t kMinPoints = 3;

}  // namespace

Status check_strictly_increasing(const std::string& file, const std::vector<double>& x,
                                 const std::vector<std::size_t>& lines, std::size_t column,
                                 std::string_view name, const std::vector<std::string>& texts) {
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (!(x[i] > x[i - 1]))
      return Status::Invalid(at_cell(file, lines[i], column, name) + ": " + texts[i] + " is not greater than " +
                             texts[i - 1] + " on line " + std::to_string(lines[i - 1]) +
                             "; axial strain must increase strictly");
  }
  return Status::Ok();
}

Status check_enough_points(const std::string& file, std::size_t n, const std::string& what) {
  if (n >= kMinPoints) return Status::Ok();
  return Status::Invalid(file + ": " + what + " has " + std::to_string(n) + (n == 1 ? " point" : " points") +
                         "; a curve needs at least " + std::to_string(kMinPoints));
}

void derive_e0_n0(Curve& c) {
  // Porosity and void ratio describe the same state: n = e / (1 + e), e = n / (1 - n).
  if (c.e0 && !c.n0) c.n0 = *c.e0 / (1.0 + *c.e0);
  if (c.n0 && !c.e0) c.e0 = *c.n0 / (1.0 - *c.n0);
}

}  // namespace detail

using namespace detail;

Result<Curve> load_curve(const std::string& path, const std::string& test_id) {
  if (is_stdb_file(path)) {
    if (test_id.empty()) {
      auto m = load_stdb(path);
      if (!m.ok()) return m.status();
      return Status::Invalid(path + ": a Sand Triaxial Test Database file holds several tests; say which with a "
                                    "test_id; " + available_tests_text(m.value()));
    }
    auto curve = load_stdb_test(path, test_id);
    if (!curve.ok()) return curve;
    if (Status st = check_plausible(curve.value()); !st) return st;
    return curve;
  }
  auto curve = load_curve_csv(path);
  if (!curve.ok()) return curve;
  if (!test_id.empty() && test_id != curve.value().test_id)
    return Status::Invalid(path + ": test_id '" + test_id +
                           "' was asked for, but this grainfit CSV holds one curve, '" +
                           curve.value().test_id + "'");
  if (Status st = check_plausible(curve.value()); !st) return st;
  return curve;
}

std::vector<double> resample(const std::vector<double>& x, const std::vector<double>& y,
                             const std::vector<double>& grid) {
  std::vector<double> out(grid.size(), std::numeric_limits<double>::quiet_NaN());
  if (x.empty() || x.size() != y.size()) return out;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const double g = grid[k];
    if (!(g >= x.front() && g <= x.back())) continue;  // also skips a NaN grid value
    const auto upper = std::upper_bound(x.begin(), x.end(), g);
    if (upper == x.end()) {  // g == x.back()
      out[k] = y.back();
      continue;
    }
    const std::size_t j = static_cast<std::size_t>(upper - x.begin());  // >= 1 since g >= x.front()
    const double t = (g - x[j - 1]) / (x[j] - x[j - 1]);
    out[k] = y[j - 1] + t * (y[j] - y[j - 1]);
  }
  return out;
}

}  // namespace grainfit::calibrate
