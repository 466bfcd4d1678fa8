#include "grainfit/config/json_reader.hpp"

// Range and ObjectReader: typed, range-checked reads of a JSON object that collect every problem
// with its key path, and report keys nobody asked for (with a did-you-mean, suggestions.cpp).
#include "json_text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace grainfit::config {

using nlohmann::json;
using namespace detail;

// ---------------------------------------------------------------------------------------------
// Range

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  const bool above_lo = lo_open ? v > lo : v >= lo;
  const bool below_hi = hi_open ? v < hi : v <= hi;
  return above_lo && below_hi;
}

std::string Range::describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  // Appending (rather than "literal" + string) sidesteps GCC 12's false -Wrestrict warning.
  std::string text;
  if (has_lo && has_hi)
    return text.append(lo_open ? "(" : "[").append(format_number(lo)).append(", ").append(format_number(hi))
        .append(hi_open ? ")" : "]");
  if (has_lo) return text.append(lo_open ? "> " : ">= ").append(format_number(lo));
  if (has_hi) return text.append(hi_open ? "< " : "<= ").append(format_number(hi));
  return "any finite number";
}

namespace {
/// "in [0, 90)", "> 0", or "finite": what one number must be, to follow "a number" or "each".
std::string range_phrase(const Range& r) {
  const std::string d = r.describe();
  if (d == "any finite number") return "finite";
  return d.front() == '[' || d.front() == '(' ? "in " + d : d;
}

std::string number_expectation(const Range& r) {
  const std::string phrase = range_phrase(r);
  return phrase == "finite" ? "a finite number" : "a number " + phrase;
}

std::string integer_range_text(std::int64_t lo, std::int64_t hi) {
  constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  if (lo == kMin && hi == kMax) return "any integer";
  std::string text;
  if (hi == kMax) return text.append(">= ").append(std::to_string(lo));
  if (lo == kMin) return text.append("<= ").append(std::to_string(hi));
  return text.append("[").append(std::to_string(lo)).append(", ").append(std::to_string(hi)).append("]");
}

std::string integer_expectation(std::int64_t lo, std::int64_t hi) {
  const std::string r = integer_range_text(lo, hi);
  if (r == "any integer") return "an integer";
  return r.front() == '[' ? "an integer in " + r : "an integer " + r;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// ObjectReader

struct ObjectReader::Shared {
  /// An object a reader was opened on, with the keys the code asked for (read or declared).
  struct Opened {
    std::string path;
    const json* object;
    std::vector<std::string> known;
  };

  explicit Shared(std::string f) : file(std::move(f)) {}

  Opened* find(const json* object) {
    for (auto& o : opened)
      if (o.object == object) return &o;
    return nullptr;
  }
  void open(const json* object, const std::string& path) {
    if (!find(object)) opened.push_back({path, object, {}});
  }
  void declare(const json* object, std::string_view key) {
    Opened* o = find(object);
    if (o && std::find(o->known.begin(), o->known.end(), key) == o->known.end()) o->known.emplace_back(key);
  }

  std::string file;
  Status first_error;
  std::vector<Opened> opened;  // in the order they were opened
};

ObjectReader::ObjectReader(const json& object, std::string file, std::string path)
    : shared_(std::make_shared<Shared>(std::move(file))), path_(std::move(path)) {
  if (object.is_object()) {
    object_ = &object;
    shared_->open(object_, path_);
  } else if (path_.empty()) {
    record(shared_->file + ": the top level " + type_phrase(object) + " (" + value_text(object) +
           "); expected a JSON object");
  } else {
    wrong_type(path_, object, "an object");
  }
}

ObjectReader::ObjectReader(std::shared_ptr<Shared> shared, const json* object, std::string path)
    : shared_(std::move(shared)), object_(object), path_(std::move(path)) {
  if (object_) shared_->open(object_, path_);
}

ObjectReader ObjectReader::child(const json* object, std::string path) {
  return ObjectReader(shared_, ok() ? object : nullptr, std::move(path));
}

const Status& ObjectReader::status() const { return shared_->first_error; }
const std::string& ObjectReader::file() const { return shared_->file; }
std::string ObjectReader::path_of(std::string_view key) const { return join_key(path_, key); }

void ObjectReader::record(std::string message) {
  if (shared_->first_error.ok()) shared_->first_error = Status::Invalid(std::move(message));
}

void ObjectReader::wrong_type(const std::string& path, const json& value, const std::string& expected) {
  record(file() + ": key '" + path + "' = " + value_text(value) + " " + type_phrase(value) +
         "; expected: " + expected);
}

void ObjectReader::out_of_range(const std::string& path, const json& value, const std::string& allowed) {
  record(file() + ": key '" + path + "' = " + value_text(value) + " is out of range; allowed: " + allowed);
}

const json* ObjectReader::lookup(std::string_view key, bool required, const std::string& expected) {
  if (!object_) return nullptr;
  shared_->declare(object_, key);
  if (!ok()) return nullptr;
  const auto it = object_->find(std::string(key));
  if (it == object_->end()) {
    if (required) {
      // The first error is the only one reported, so a misspelt required key must be named here,
      // not left to finish().
      std::vector<std::string> undeclared;
      const auto* opened = shared_->find(object_);
      for (auto k = object_->begin(); k != object_->end(); ++k)
        if (std::find(opened->known.begin(), opened->known.end(), k.key()) == opened->known.end())
          undeclared.push_back(k.key());
      std::string message = file() + ": required key '" + path_of(key) + "' is missing; expected: " + expected;
      if (const std::string guess = closest_match(key, undeclared); !guess.empty())
        message += "; is '" + path_of(guess) + "' a misspelling of it?";
      record(std::move(message));
    }
    return nullptr;
  }
  return &*it;
}

bool ObjectReader::check_number(const std::string& path, const json& value, const Range& allowed, double& out) {
  if (!value.is_number()) {
    wrong_type(path, value, number_expectation(allowed));
    return false;
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) {
    record(file() + ": key '" + path + "' = " + value_text(value) + " is not a finite number; allowed: " +
           allowed.describe());
    return false;
  }
  if (!allowed.contains(v)) {
    out_of_range(path, value, allowed.describe());
    return false;
  }
  out = v;
  return true;
}

double ObjectReader::number(std::string_view key, Range allowed) {
  return optional_number_impl(key, allowed, true).value_or(0.0);
}

double ObjectReader::number_or(std::string_view key, double fallback, Range allowed) {
  return optional_number_impl(key, allowed, false).value_or(fallback);
}

std::optional<double> ObjectReader::optional_number(std::string_view key, Range allowed) {
  return optional_number_impl(key, allowed, false);
}

std::optional<double> ObjectReader::optional_number_impl(std::string_view key, const Range& allowed,
                                                         bool required) {
  const json* v = lookup(key, required, number_expectation(allowed));
  double out = 0.0;
  if (!v || !check_number(path_of(key), *v, allowed, out)) return std::nullopt;
  return out;
}

std::optional<std::int64_t> ObjectReader::optional_integer_impl(std::string_view key, std::int64_t lo,
                                                                std::int64_t hi, bool required) {
  const std::string expected = integer_expectation(lo, hi);
  const json* v = lookup(key, required, expected);
  if (!v) return std::nullopt;
  const std::string path = path_of(key);
  std::int64_t out = 0;
  if (v->is_number_unsigned()) {
    const auto u = v->get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      out_of_range(path, *v, integer_range_text(lo, hi));
      return std::nullopt;
    }
    out = static_cast<std::int64_t>(u);
  } else if (v->is_number_integer()) {
    out = v->get<std::int64_t>();
  } else if (v->is_number_float()) {
    // A whole number written as a float (2e3) is accepted; 2.5 is not an integer and 1e30 does not
    // fit one.
    const double d = v->get<double>();
    if (!std::isfinite(d) || d != std::trunc(d)) {
      record(file() + ": key '" + path + "' = " + value_text(*v) + " is not a whole number; expected: " +
             expected);
      return std::nullopt;
    }
    if (d < -9.2e18 || d > 9.2e18) {
      out_of_range(path, *v, integer_range_text(lo, hi));
      return std::nullopt;
    }
    out = static_cast<std::int64_t>(d);
  } else {
    wrong_type(path, *v, expected);
    return std::nullopt;
  }
  if (out < lo || out > hi) {
    out_of_range(path, *v, integer_range_text(lo, hi));
    return std::nullopt;
  }
  return out;
}

std::int64_t ObjectReader::integer(std::string_view key, std::int64_t lo, std::int64_t hi) {
  return optional_integer_impl(key, lo, hi, true).value_or(0);
}

std::int64_t ObjectReader::integer_or(std::string_view key, std::int64_t fallback, std::int64_t lo,
                                      std::int64_t hi) {
  return optional_integer_impl(key, lo, hi, false).value_or(fallback);
}

std::optional<bool> ObjectReader::optional_boolean_impl(std::string_view key, bool required) {
  const json* v = lookup(key, required, "true or false");
  if (!v) return std::nullopt;
  if (!v->is_boolean()) {
    wrong_type(path_of(key), *v, "true or false");
    return std::nullopt;
  }
  return v->get<bool>();
}

bool ObjectReader::boolean(std::string_view key) { return optional_boolean_impl(key, true).value_or(false); }

bool ObjectReader::boolean_or(std::string_view key, bool fallback) {
  return optional_boolean_impl(key, false).value_or(fallback);
}

std::optional<std::string> ObjectReader::optional_string_impl(std::string_view key, bool required,
                                                              const std::vector<std::string>* choices) {
  const std::string expected = choices ? "one of " + quoted_list(*choices) : "a string";
  const json* v = lookup(key, required, expected);
  if (!v) return std::nullopt;
  if (!v->is_string()) {
    wrong_type(path_of(key), *v, expected);
    return std::nullopt;
  }
  std::string s = v->get<std::string>();
  if (choices && std::find(choices->begin(), choices->end(), s) == choices->end()) {
    std::string message = file() + ": key '" + path_of(key) + "' = " + value_text(*v) +
                          " is not allowed; allowed: " + expected;
    if (const std::string guess = closest_match(s, *choices); !guess.empty())
      message += "; did you mean '" + guess + "'?";
    record(std::move(message));
    return std::nullopt;
  }
  return s;
}

std::string ObjectReader::string(std::string_view key) {
  return optional_string_impl(key, true, nullptr).value_or(std::string());
}

std::string ObjectReader::string_or(std::string_view key, std::string fallback) {
  return optional_string_impl(key, false, nullptr).value_or(std::move(fallback));
}

std::string ObjectReader::choice(std::string_view key, const std::vector<std::string>& choices) {
  return optional_string_impl(key, true, &choices).value_or(std::string());
}

std::string ObjectReader::choice_or(std::string_view key, std::string fallback,
                                    const std::vector<std::string>& choices) {
  return optional_string_impl(key, false, &choices).value_or(std::move(fallback));
}

std::vector<double> ObjectReader::read_numbers(std::string_view key, Range allowed, std::size_t min_count,
                                               std::size_t max_count, const std::string& expected) {
  const json* v = lookup(key, true, expected);
  if (!v) return {};
  const std::string path = path_of(key);
  if (!v->is_array()) {
    wrong_type(path, *v, expected);
    return {};
  }
  if (v->size() < min_count || v->size() > max_count) {
    record(file() + ": key '" + path + "' = " + value_text(*v) + " has " + std::to_string(v->size()) +
           (v->size() == 1 ? " element" : " elements") + "; expected: " + expected);
    return {};
  }
  std::vector<double> out;
  out.reserve(v->size());
  for (std::size_t i = 0; i < v->size(); ++i) {
    double x = 0.0;
    if (!check_number(join_index(path, i), (*v)[i], allowed, x)) return {};
    out.push_back(x);
  }
  return out;
}

std::vector<double> ObjectReader::numbers(std::string_view key, std::size_t count, Range allowed) {
  const std::string expected = "an array of " + std::to_string(count) + (count == 1 ? " number" : " numbers") +
                               ", each " + range_phrase(allowed);
  return read_numbers(key, allowed, count, count, expected);
}

std::vector<double> ObjectReader::number_list(std::string_view key, Range allowed, std::size_t min_count) {
  const std::string expected =
      "an array of at least " + std::to_string(min_count) + " numbers, each " + range_phrase(allowed);
  return read_numbers(key, allowed, min_count, std::numeric_limits<std::size_t>::max(), expected);
}

std::array<double, 2> ObjectReader::interval(std::string_view key, Range allowed) {
  const std::string expected = "[min, max] with min < max, each " + range_phrase(allowed);
  const auto v = read_numbers(key, allowed, 2, 2, expected);
  if (v.size() != 2) return {0.0, 0.0};
  if (!(v[0] < v[1])) {
    record(file() + ": key '" + path_of(key) + "' = " + value_text(*object_->find(std::string(key))) +
           " is not an increasing interval; expected: " + expected);
    return {0.0, 0.0};
  }
  return {v[0], v[1]};
}

const json* ObjectReader::array_at_least(std::string_view key, std::size_t min_count, const std::string& expected) {
  const json* v = lookup(key, true, expected);
  if (!v) return nullptr;
  if (!v->is_array()) {
    wrong_type(path_of(key), *v, expected);
    return nullptr;
  }
  if (v->size() < min_count) {
    record(file() + ": key '" + path_of(key) + "' = " + value_text(*v) + " has " + std::to_string(v->size()) +
           " elements; expected: " + expected);
    return nullptr;
  }
  return v;
}

std::vector<std::string> ObjectReader::string_list(std::string_view key, std::size_t min_count) {
  const std::string expected = "an array of at least " + std::to_string(min_count) + " strings";
  const json* v = array_at_least(key, min_count, expected);
  if (!v) return {};
  const std::string path = path_of(key);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v->size(); ++i) {
    if (!(*v)[i].is_string()) {
      wrong_type(join_index(path, i), (*v)[i], "a string");
      return {};
    }
    out.push_back((*v)[i].get<std::string>());
  }
  return out;
}

std::vector<ObjectReader> ObjectReader::objects(std::string_view key, std::size_t min_count) {
  const std::string expected = "an array of at least " + std::to_string(min_count) + " objects";
  const json* v = array_at_least(key, min_count, expected);
  if (!v) return {};
  const std::string path = path_of(key);
  std::vector<ObjectReader> out;
  for (std::size_t i = 0; i < v->size(); ++i) {
    if (!(*v)[i].is_object()) {
      wrong_type(join_index(path, i), (*v)[i], "an object");
      return {};
    }
    out.push_back(child(&(*v)[i], join_index(path, i)));
  }
  return out;
}

ObjectReader ObjectReader::object(std::string_view key) {
  const json* v = lookup(key, true, "an object");
  if (v && !v->is_object()) {
    wrong_type(path_of(key), *v, "an object");
    v = nullptr;
  }
  return child(v, path_of(key));
}

std::optional<ObjectReader> ObjectReader::optional_object(std::string_view key) {
  const json* v = lookup(key, false, "an object");
  if (!v) return std::nullopt;
  if (!v->is_object()) {
    wrong_type(path_of(key), *v, "an object");
    return std::nullopt;
  }
  return child(v, path_of(key));
}

bool ObjectReader::has(std::string_view key) {
  if (!object_) return false;
  shared_->declare(object_, key);
  return object_->contains(std::string(key));
}

void ObjectReader::fail(std::string_view key, std::string_view problem) {
  if (!ok()) return;
  std::string message = file() + ": key '" + path_of(key) + "'";
  if (object_) {
    shared_->declare(object_, key);
    if (const auto it = object_->find(std::string(key)); it != object_->end()) message += " = " + value_text(*it);
  }
  record(message + " " + std::string(problem));
}

Status ObjectReader::finish() {
  if (!ok()) return status();
  const auto in_subtree = [this](const std::string& p) {
    if (path_.empty() || p == path_) return true;
    return p.size() > path_.size() && p.starts_with(path_) && (p[path_.size()] == '.' || p[path_.size()] == '[');
  };
  for (const auto& o : shared_->opened) {
    if (!in_subtree(o.path)) continue;
    for (auto it = o.object->begin(); it != o.object->end(); ++it) {
      if (std::find(o.known.begin(), o.known.end(), it.key()) != o.known.end()) continue;
      std::string message = file() + ": unknown key '" + join_key(o.path, it.key()) + "'";
      if (const std::string guess = closest_match(it.key(), o.known); !guess.empty())
        message += "; did you mean '" + guess + "'?";
      message += o.known.empty() ? " (this object takes no keys)"
                                 : " (allowed here: " + quoted_list(o.known) + ")";
      record(std::move(message));
      return status();
    }
  }
  return status();
}

}  // namespace grainfit::config
