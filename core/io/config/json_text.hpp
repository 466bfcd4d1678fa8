#pragma once
// Small text helpers shared by the JSON file checks (json_dom.cpp) and the reader
// (object_reader.cpp): how numbers, values, types and key paths are written in messages.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace grainfit::config::detail {

using nlohmann::json;


/// Shortest text that reads back as the same double ("0.1", not "0.10000000000000001").
inline std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  // Plain decimals for everyday magnitudes (100000, 0.001), exponents only beyond them.
  const double a = std::fabs(v);
  const auto format = (a == 0 || (a >= 1e-4 && a < 1e15)) ? std::chars_format::fixed : std::chars_format::general;
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, format);
  return std::string(buf, r.ptr);
}

/// The value as the user wrote it (near enough), shortened so a long array does not flood the
/// message.
inline std::string value_text(const json& v) {
  if (v.is_number_float() && !std::isfinite(v.get<double>())) return format_number(v.get<double>());
  std::string s = v.dump();
  constexpr std::size_t kMax = 60;
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

inline std::string type_phrase(const json& v) {
  switch (v.type()) {
    case json::value_t::null: return "is null";
    case json::value_t::boolean: return "is a boolean";
    case json::value_t::string: return "is a string";
    case json::value_t::array: return "is an array";
    case json::value_t::object: return "is an object";
    case json::value_t::binary: return "is binary data";
    case json::value_t::discarded: return "is not a value";
    default: return "is a number";
  }
}

inline std::string join_key(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
}

inline std::string join_index(const std::string& prefix, std::size_t i) {
  return prefix + "[" + std::to_string(i) + "]";
}

inline std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

inline std::string quoted_list(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "'" : ", '") + item + "'";
  return out;
}

}  // namespace grainfit::config::detail
