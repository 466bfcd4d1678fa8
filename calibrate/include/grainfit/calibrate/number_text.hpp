#pragma once
// Numbers in messages, summaries and keys: one printf-style formatter for the whole calibrate
// library. The default, four significant digits, is what messages and the summary print; the
// evaluation cache asks for "%.17g" (a double's exact round trip).
#include <cmath>
#include <cstdio>
#include <string>

namespace grainfit::calibrate {

/// `v` printed with `format` (one double conversion, e.g. "%.4g", "%.3f"). Non-finite values
/// print as `non_finite` when it is given ("-" in the summary's tables), else as printf does.
inline std::string number_text(double v, const char* format = "%.4g", const char* non_finite = nullptr) {
  if (non_finite && !std::isfinite(v)) return non_finite;
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

}  // namespace grainfit::calibrate
