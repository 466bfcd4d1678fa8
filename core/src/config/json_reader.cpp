#include "grainfit/config/json_reader.hpp"

#include "grainfit/config/utf8.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

namespace grainfit::config {

using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------
// Small formatting helpers shared by the file checks and the reader.

/// Shortest text that reads back as the same double ("0.1", not "0.10000000000000001").
std::string format_number(double v) {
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
std::string value_text(const json& v) {
  if (v.is_number_float() && !std::isfinite(v.get<double>())) return format_number(v.get<double>());
  std::string s = v.dump();
  constexpr std::size_t kMax = 60;
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

std::string type_phrase(const json& v) {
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

std::string join_key(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
}

std::string join_index(const std::string& prefix, std::size_t i) {
  return prefix + "[" + std::to_string(i) + "]";
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string quoted_list(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "'" : ", '") + item + "'";
  return out;
}

// ---------------------------------------------------------------------------------------------
// Whole-file checks done before (UTF-8) and during (SAX) parsing.

/// Line (1-based) and column (1-based, in characters) of a byte offset.
struct TextPosition {
  std::size_t line = 1;
  std::size_t column = 1;
};

TextPosition position_of(std::string_view text, std::size_t offset) {
  TextPosition p;
  offset = std::min(offset, text.size());
  for (std::size_t i = 0; i < offset; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      ++p.line;
      p.column = 1;
    } else if ((c & 0xC0) != 0x80) {  // continuation bytes do not start a character
      ++p.column;
    }
  }
  return p;
}

/// Builds the DOM like nlohmann's own parser, and also rejects what that parser lets through
/// silently: a duplicate key (the later value would win unnoticed) and a non-finite number.
class StrictDomBuilder final : public json::json_sax_t {
 public:
  StrictDomBuilder(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  json& root() { return root_; }
  const std::string& error() const { return error_; }

  bool null() override { return put(nullptr); }
  bool boolean(bool v) override { return put(v); }
  bool number_integer(number_integer_t v) override { return put(v); }
  bool number_unsigned(number_unsigned_t v) override { return put(v); }
  bool number_float(number_float_t v, const string_t& literal) override {
    if (!std::isfinite(v)) {
      error_ = file_ + ": key '" + path_of_next_value() + "' = " + literal +
               " is not a finite number (too large for a double)";
      return false;
    }
    return put(v);
  }
  bool string(string_t& v) override { return put(std::move(v)); }
  bool binary(binary_t&) override { return false; }  // cannot occur in JSON text
  bool start_object(std::size_t) override { return open(json::object()); }
  bool key(string_t& k) override {
    keys_.back() = k;
    if (stack_.back()->contains(k)) {
      error_ = file_ + ": duplicate key '" + path_of_next_value() + "'; each key may appear once";
      return false;
    }
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    std::string what = ex.what();
    if (const auto end = what.find("] "); what.starts_with("[json.exception.") && end != std::string::npos)
      what = what.substr(end + 2);
    if (ex.id == 101) {  // nlohmann's syntax messages already give line and column
      error_ = file_ + ": " + what;
      return false;
    }
    const std::size_t start = position >= last_token.size() ? position - last_token.size() : 0;
    const TextPosition p = position_of(text_, start);
    error_ = file_ + ": line " + std::to_string(p.line) + ", column " + std::to_string(p.column) + ": ";
    error_ += ex.id == 406 ? "number " + last_token + " is too large for a double (limit about 1.8e308)" : what;
    return false;
  }

 private:
  bool put(json v) {
    if (stack_.empty()) {
      root_ = std::move(v);
    } else if (stack_.back()->is_array()) {
      stack_.back()->push_back(std::move(v));
    } else {
      (*stack_.back())[keys_.back()] = std::move(v);
    }
    return true;
  }
  json* last_put() {
    if (stack_.empty()) return &root_;
    if (stack_.back()->is_array()) return &stack_.back()->back();
    return &(*stack_.back())[keys_.back()];
  }
  bool open(json container) {
    // Settings files nest a few levels. A bound keeps the recursive parts of nlohmann (dump,
    // copy) off the stack limit, and dump(2), whose indentation grows with depth, linear in size:
    // a 200 kB file of '[' would otherwise dump to 10 GB.
    if (stack_.size() >= kMaxDepth) {
      error_ = file_ + ": key '" + path_of_next_value() + "' opens a level of nesting deeper than " +
               std::to_string(kMaxDepth) + "; settings files nest only a few levels";
      return false;
    }
    put(std::move(container));
    json* added = last_put();  // ancestors on the stack never move: only the top one grows
    stack_.push_back(added);
    keys_.emplace_back();
    return true;
  }
  bool close() {
    stack_.pop_back();
    keys_.pop_back();
    return true;
  }
  /// Key path of the value about to be stored, e.g. "sample.radius_range_m[1]".
  std::string path_of_next_value() const {
    std::string path;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      const json& c = *stack_[i];
      const bool top = i + 1 == stack_.size();
      if (c.is_object()) {
        path = join_key(path, keys_[i]);
      } else {
        path = join_index(path, top ? c.size() : c.size() - 1);
      }
    }
    return path;
  }

  static constexpr std::size_t kMaxDepth = 32;
  std::string_view text_;
  const std::string& file_;
  json root_;
  std::vector<json*> stack_;       // open containers, outermost first
  std::vector<std::string> keys_;  // for each open object, the key being filled
  std::string error_;
};

}  // namespace

std::string unreadable_reason(const std::string& path) {
  struct stat st{};
  if (::stat(path.c_str(), &st) == 0) return "cannot open for reading";
  switch (errno) {
    case ENOENT: return "no such file";
    case ELOOP: return "a symbolic link loop (too many levels of symbolic links)";
    case ENOTDIR: return "a part of the path above it is a file, not a folder";
    case EACCES: return "permission denied";
    case ENAMETOOLONG: return "the name is too long";
    default: return std::strerror(errno);
  }
}

namespace {

Result<std::string> read_text_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (!fs::exists(st)) return Status::Error(ErrorCode::kIo, path + ": cannot read: " + unreadable_reason(path));
  if (fs::is_directory(st))
    return Status::Error(ErrorCode::kIo, path + ": is a directory; expected a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(ErrorCode::kIo, path + ": cannot open for reading");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::Error(ErrorCode::kIo, path + ": read error");
  return text;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

Result<json> parse_json_text(std::string_view text, const std::string& file) {
  try {
    if (const auto bad = first_invalid_utf8(text)) {
      const TextPosition p = position_of(text, *bad);
      char byte[8];
      std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(text[*bad]));
      return Status::Invalid(file + ": invalid UTF-8 at byte offset " + std::to_string(*bad) + " (line " +
                             std::to_string(p.line) + ", column " + std::to_string(p.column) + "): byte " +
                             byte + " is not part of a valid UTF-8 character; save the file as UTF-8");
    }
    if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // a UTF-8 byte order mark
    if (text.find_first_not_of(" \t\r\n") == std::string_view::npos)
      return Status::Invalid(file + ": file is empty; expected a JSON object such as {\"key\": value}");

    StrictDomBuilder builder(text, file);
    if (!json::sax_parse(text, &builder) || !builder.error().empty())
      return Status::Invalid(builder.error().empty() ? file + ": invalid JSON" : builder.error());
    json& root = builder.root();
    if (!root.is_object())
      return Status::Invalid(file + ": the top level " + type_phrase(root) + " (" + value_text(root) +
                             "); expected a JSON object such as {\"key\": value}");
    return std::move(root);
  } catch (const std::exception& e) {  // nothing may escape the library (bad_alloc, ...)
    return Status::Invalid(file + ": cannot parse: " + e.what());
  }
}

Result<json> read_json_file(const std::string& path) {
  auto text = read_text_file(path);
  if (!text.ok()) return text.status();
  return parse_json_text(text.value(), path);
}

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

std::vector<std::string> ObjectReader::string_list(std::string_view key, std::size_t min_count) {
  const std::string expected = "an array of at least " + std::to_string(min_count) + " strings";
  const json* v = lookup(key, true, expected);
  if (!v) return {};
  const std::string path = path_of(key);
  if (!v->is_array()) {
    wrong_type(path, *v, expected);
    return {};
  }
  if (v->size() < min_count) {
    record(file() + ": key '" + path + "' = " + value_text(*v) + " has " + std::to_string(v->size()) +
           " elements; expected: " + expected);
    return {};
  }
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
  const json* v = lookup(key, true, expected);
  if (!v) return {};
  const std::string path = path_of(key);
  if (!v->is_array()) {
    wrong_type(path, *v, expected);
    return {};
  }
  if (v->size() < min_count) {
    record(file() + ": key '" + path + "' = " + value_text(*v) + " has " + std::to_string(v->size()) +
           " elements; expected: " + expected);
    return {};
  }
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

// ---------------------------------------------------------------------------------------------
// Suggestions

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Optimal string alignment: Levenshtein plus swaps of neighbours ("raduis" -> "radius").
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string w = lower(word);
  // A plausible typo changes about one character in three; case differences are free, and a key
  // written without its unit suffix ("Pc" for "Pc_kPa") counts as one edit.
  const std::size_t limit = std::max<std::size_t>(2, w.size() / 3);
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const auto& candidate : candidates) {
    const std::string c = lower(candidate);
    std::size_t d = edit_distance(w, c);
    if (!w.empty() && c.starts_with(w + "_")) d = std::min<std::size_t>(d, 1);
    if (d <= limit && d < std::max(w.size(), c.size()) && d < best_distance) {
      best = candidate;
      best_distance = d;
    }
  }
  return best;
}

}  // namespace grainfit::config
