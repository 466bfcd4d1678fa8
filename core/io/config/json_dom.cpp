#include "grainfit/config/json_reader.hpp"

// The strict DOM builder and the file checks: UTF-8, a byte order mark, duplicate keys,
// non-finite numbers and nesting depth are caught while the text is parsed, with line and column.
#include "grainfit/config/utf8.hpp"
#include "json_text.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

namespace grainfit::config {

using nlohmann::json;
using namespace detail;

namespace {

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

}  // namespace grainfit::config
