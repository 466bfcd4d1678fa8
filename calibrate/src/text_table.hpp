#pragma once
// Private to grainfit_calibrate, not installed: what the two curve readers (curve_csv.cpp,
// stdb.cpp) and load_curve (curves.cpp) share: text and CSV-table helpers, and the checks every
// loaded curve passes.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "grainfit/calibrate/curves.hpp"
#include "grainfit/status.hpp"

namespace grainfit::calibrate::detail {

// ---- text_table.cpp ------------------------------------------------------------------------

std::string_view trim(std::string_view s);

/// "file: line 17"
std::string at_line(const std::string& file, std::size_t line);

/// "file: line 17, column 2 (q_kPa)"
std::string at_cell(const std::string& file, std::size_t line, std::size_t column, std::string_view name);

struct Line {
  std::size_t number;  // 1-based
  std::string text;    // without the line end
};

/// The file's lines, after checking that it exists, is a regular file, is not blank and is UTF-8
/// (its text reaches report.json, which must be valid UTF-8).
Result<std::vector<Line>> read_lines(const std::string& path);

/// Splits a CSV line. A quoted field may hold commas and doubled quotes ("a, ""b""");
/// unquoted fields are trimmed. Returns false, with `error`, for an unterminated quote or text
/// after a closing quote.
bool split_csv(std::string_view line, std::vector<std::string>& fields, std::string& error);

/// Why `text` is not a finite number ("" if it is one, with the value in `out`).
std::string number_problem(std::string_view text, double& out);

// ---- curves.cpp ----------------------------------------------------------------------------

inline constexpr double kMaxPressure_kPa = 1e9;  // confining pressures; far above any laboratory test

Status check_strictly_increasing(const std::string& file, const std::vector<double>& x,
                                 const std::vector<std::size_t>& lines, std::size_t column,
                                 std::string_view name, const std::vector<std::string>& texts);

Status check_enough_points(const std::string& file, std::size_t n, const std::string& what);

void derive_e0_n0(Curve& c);

// ---- stdb.cpp ------------------------------------------------------------------------------

std::string available_tests_text(const StdbMaterial& m);

}  // namespace grainfit::calibrate::detail
