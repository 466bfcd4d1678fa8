#pragma once
// Strict reading of JSON configuration files (scene files, sand.json).
//
// Every key is validated once, where it is read, and every message tells the user what to fix:
// the file, the full key path, the offending value and what is allowed, e.g.
//   scene.json: key 'material.phi_c_deg' = 95 is out of range; allowed: [0, 90)
//
// Parsing code reads linearly: an ObjectReader keeps the first error and turns every later call
// into a no-op that returns a neutral value, so the caller checks status() (or finish()) once at
// the end instead of after every getter. Keys carry their unit in their name (Pc_kPa,
// phi_c_deg); the reader itself is unit-agnostic.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "grainfit/status.hpp"

namespace grainfit::config {

/// Why `path` cannot be opened, in words ("no such file", "a symbolic link loop", "a part of the
/// path above it is a file, not a folder", "permission denied", ...), from the system's own
/// answer (stat's errno), so that a loop or a file used as a folder is not reported as missing.
std::string unreadable_reason(const std::string& path);

/// Reads and parses a JSON file whose top level must be an object. Rejects, with the file name in
/// the message: a missing file or a directory (ErrorCode::kIo); an empty file, invalid UTF-8 (byte
/// offset, line, column), a syntax error (line, column), a duplicate key, a number too large for
/// a double, and a top level that is not an object (ErrorCode::kInvalidArgument).
Result<nlohmann::json> read_json_file(const std::string& path);

/// The same checks on text already in memory; `file` names it in messages.
Result<nlohmann::json> parse_json_text(std::string_view text, const std::string& file);

/// Allowed values of a number: an interval whose ends may each be open, closed or unbounded.
/// Values must always be finite, whatever the interval.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range any() { return {}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }            // [lo, hi]
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }               // (lo, hi)
  static Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }       // [lo, hi)
  static Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }       // (lo, hi]
  static Range at_least(double lo) { return closed(lo, std::numeric_limits<double>::infinity()); }
  static Range above(double lo) { return open(lo, std::numeric_limits<double>::infinity()); }
  static Range at_most(double hi) { return closed(-std::numeric_limits<double>::infinity(), hi); }

  bool contains(double v) const;
  /// "[0, 90)", "> 0", ">= 0", "<= 1", or "any finite number".
  std::string describe() const;
};

/// Typed, validated access to one JSON object of a file. Children (nested objects, elements of
/// arrays of objects) share the parent's error state and extend its key path, so a message names
/// e.g. 'validation_tests[1].Pc_kPa'.
///
/// The json the reader is built on must outlive it and every child reader.
class ObjectReader {
 public:
  /// `file` names the file in messages; `path` is the key path of `object` inside it ("" for the
  /// top level). A value that is not an object records an error at once.
  ObjectReader(const nlohmann::json& object, std::string file, std::string path = {});
  ObjectReader(nlohmann::json&&, std::string, std::string = {}) = delete;  // would dangle

  // --- numbers (double) ------------------------------------------------------------------------
  double number(std::string_view key, Range allowed);
  double number_or(std::string_view key, double fallback, Range allowed);
  std::optional<double> optional_number(std::string_view key, Range allowed);

  // --- integers: whole numbers only (2.5 is rejected, 2e3 is 2000), inclusive bounds ----------
  std::int64_t integer(std::string_view key, std::int64_t lo, std::int64_t hi);
  std::int64_t integer_or(std::string_view key, std::int64_t fallback, std::int64_t lo, std::int64_t hi);

  // --- booleans and strings --------------------------------------------------------------------
  bool boolean(std::string_view key);
  bool boolean_or(std::string_view key, bool fallback);
  std::string string(std::string_view key);
  std::string string_or(std::string_view key, std::string fallback);
  /// A string that must be one of `choices` (the message lists them and suggests the closest).
  std::string choice(std::string_view key, const std::vector<std::string>& choices);
  std::string choice_or(std::string_view key, std::string fallback, const std::vector<std::string>& choices);

  // --- arrays ------------------------------------------------------------------------------------
  /// Exactly `count` numbers, each in `allowed`.
  std::vector<double> numbers(std::string_view key, std::size_t count, Range allowed);
  /// At least `min_count` numbers, each in `allowed`.
  std::vector<double> number_list(std::string_view key, Range allowed, std::size_t min_count = 1);
  /// [min, max] with both ends in `allowed` and min < max, e.g. "radius_range_m": [0.014, 0.026].
  std::array<double, 2> interval(std::string_view key, Range allowed);
  /// At least `min_count` strings.
  std::vector<std::string> string_list(std::string_view key, std::size_t min_count = 1);
  /// An array of objects, one child reader per element (paths 'key[0]', 'key[1]', ...).
  std::vector<ObjectReader> objects(std::string_view key, std::size_t min_count = 0);

  // --- nested objects --------------------------------------------------------------------------
  /// A required nested object; if it is missing or not an object the error is recorded and the
  /// returned reader is inert (every call on it is a no-op).
  ObjectReader object(std::string_view key);
  std::optional<ObjectReader> optional_object(std::string_view key);

  /// Whether the key is present. It also declares the key as known, so a caller may read optional
  /// values of any shape with `if (r.has(k)) ...` without finish() calling it unknown.
  bool has(std::string_view key);

  /// Records a caller's own check (cross-field rules, files that do not exist...) in the same
  /// format: "<file>: key '<path>' = <value> <problem>". No-op if an error is already recorded.
  void fail(std::string_view key, std::string_view problem);

  /// The first error so far (ok if none).
  const Status& status() const;
  bool ok() const { return status().ok(); }

  /// Checks that every key present in this object and in every child opened from it was read (or
  /// declared with has()); an unknown key gets a "did you mean 'X'?" suggestion by edit distance.
  /// Returns the first error, recorded earlier or found now.
  Status finish();

  const std::string& file() const;
  /// Key path of this object ("" at the top level).
  const std::string& path() const { return path_; }
  /// Full key path of a key of this object, e.g. "sample.seed".
  std::string path_of(std::string_view key) const;

 private:
  struct Shared;
  ObjectReader(std::shared_ptr<Shared> shared, const nlohmann::json* object, std::string path);

  /// Declares `key`, then returns its value, or nullptr when the key is absent (recording a
  /// "missing" error if `required`) or when an error was recorded before.
  const nlohmann::json* lookup(std::string_view key, bool required, const std::string& expected);
  ObjectReader child(const nlohmann::json* object, std::string path);
  void record(std::string message);
  void wrong_type(const std::string& path, const nlohmann::json& value, const std::string& expected);
  void out_of_range(const std::string& path, const nlohmann::json& value, const std::string& allowed);
  bool check_number(const std::string& path, const nlohmann::json& value, const Range& allowed, double& out);
  std::optional<double> optional_number_impl(std::string_view key, const Range& allowed, bool required);
  std::optional<std::int64_t> optional_integer_impl(std::string_view key, std::int64_t lo, std::int64_t hi,
                                                    bool required);
  std::optional<bool> optional_boolean_impl(std::string_view key, bool required);
  std::optional<std::string> optional_string_impl(std::string_view key, bool required,
                                                  const std::vector<std::string>* choices);
  std::vector<double> read_numbers(std::string_view key, Range allowed, std::size_t min_count,
                                   std::size_t max_count, const std::string& expected);
  /// The array under `key` with at least `min_count` elements, or nullptr (the error recorded).
  const nlohmann::json* array_at_least(std::string_view key, std::size_t min_count, const std::string& expected);

  std::shared_ptr<Shared> shared_;
  const nlohmann::json* object_ = nullptr;  // nullptr: inert reader
  std::string path_;
};

/// Edit distance (insertions, deletions, substitutions, adjacent transpositions), used for
/// "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to `word` if it is close enough to be a plausible typo, else "".
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace grainfit::config
