// Tick placement and tick labels. Steps are restricted to 1, 2 or 5 times a power of ten, the
// values a reader can interpolate between without effort; positions are computed as integer
// multiples of the step (never by repeated addition) so that 0.1 + 0.2 drift cannot creep in.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "grainfit/plot/png_plot.hpp"

namespace grainfit::plot {
namespace {

// Tolerance, in units of the step, for deciding that a value sits on a tick or on zero.
constexpr double kOnTick = 1e-9;
constexpr int kMaxTargetCount = 1000;

std::string printf_string(const char* format, int precision, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, precision, value);
  return buffer;
}

// The next 1-2-5 step below step: 5 -> 2 -> 1 -> 0.5.
double smaller_step(double step) {
  const double magnitude = std::pow(10.0, std::floor(std::log10(step) + kOnTick));
  const double factor = std::round(step / magnitude);
  return factor >= 5.0 ? 2.0 * magnitude : factor >= 2.0 ? magnitude : 0.5 * magnitude;
}

}  // namespace

double nice_step(double span, int target_count) {
  span = std::fabs(span);
  if (!std::isfinite(span) || span == 0.0) return 0.0;
  const double raw = span / std::clamp(target_count, 1, kMaxTargetCount);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double normalized = raw / magnitude;  // in [1, 10)
  // Choose the candidate nearest on a log scale: the cut points are geometric means.
  double factor = 10.0;
  if (normalized < std::sqrt(2.0))
    factor = 1.0;
  else if (normalized < std::sqrt(10.0))
    factor = 2.0;
  else if (normalized < std::sqrt(50.0))
    factor = 5.0;
  return factor * magnitude;
}

std::vector<double> nice_ticks(double lo, double hi, int target_count) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {};
  if (lo > hi) std::swap(lo, hi);
  if (lo == hi) return {lo};
  double step = nice_step(hi - lo, target_count);
  if (!(step > 0.0) || !std::isfinite(step)) return {};  // e.g. a span that overflows
  // The nearest step may leave a single tick in a short interval (8.3 wide, step 5); an axis
  // needs two to be read, so go down the 1-2-5 ladder until there are.
  for (int attempt = 0;; ++attempt) {
    const double first = std::ceil(lo / step - kOnTick);
    const double last = std::floor(hi / step + kOnTick);
    if (last > first || attempt == 3) {
      std::vector<double> ticks;
      for (double k = first; k <= last; k += 1.0) {
        const double t = k * step;
        ticks.push_back(std::fabs(t) < step * kOnTick ? 0.0 : t);
      }
      return ticks;
    }
    step = smaller_step(step);
  }
}

std::vector<double> decade_ticks(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo <= 0.0 || hi <= 0.0) return {};
  if (lo > hi) std::swap(lo, hi);
  const double first = std::ceil(std::log10(lo) - kOnTick);
  const double last = std::floor(std::log10(hi) + kOnTick);
  std::vector<double> ticks;
  for (double e = first; e <= last; e += 1.0) ticks.push_back(std::pow(10.0, e));
  return ticks;
}

std::string format_tick(double value, double step) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  step = std::fabs(step);
  if (!(step > 0.0) || !std::isfinite(step)) step = std::fabs(value) > 0 ? std::fabs(value) : 1.0;
  if (std::fabs(value) < step * 1e-6) return "0";  // no "-0" and no "1e-17" for a zero tick

  // Exponent notation once plain digits would get long: a 100000 step or one below 0.0001.
  if (step >= 1e5 || step < 1e-4) {
    int exponent = static_cast<int>(std::floor(std::log10(std::fabs(value)) + kOnTick));
    const int step_exponent = static_cast<int>(std::floor(std::log10(step) + kOnTick));
    const int decimals = std::clamp(exponent - step_exponent, 0, 6);
    double mantissa = value / std::pow(10.0, exponent);
    const double rounding = std::pow(10.0, decimals);
    mantissa = std::round(mantissa * rounding) / rounding;
    if (std::fabs(mantissa) >= 10.0) {  // 9.96e5 rounded up to 10.0e5
      mantissa /= 10.0;
      ++exponent;
    }
    std::string digits = printf_string("%.*f", decimals, mantissa);
    if (digits.find('.') != std::string::npos) {  // "2.50" -> "2.5", "2.0" -> "2"
      while (digits.back() == '0') digits.pop_back();
      if (digits.back() == '.') digits.pop_back();
    }
    return digits + "e" + std::to_string(exponent);
  }
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - kOnTick)));
  return printf_string("%.*f", decimals, value);
}

}  // namespace grainfit::plot
