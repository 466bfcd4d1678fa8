// Fuzzes grainfit::config: parse_json_text (UTF-8 check, strict SAX DOM builder) and then every
// ObjectReader getter on every key of every object, the way the scene and sand.json parsers use
// them (typed getters, ranges, arrays, nested objects and arrays of objects, has/fail, finish with
// its "did you mean" suggestions), plus the scene section readers on the top level.
#include <cstdlib>
#include <string>

#include "fuzz_util.hpp"
#include "grainfit/config/json_reader.hpp"
#include "grainfit/scene/scene.hpp"

namespace {

using grainfit::config::ObjectReader;
using grainfit::config::Range;
using nlohmann::json;

const std::string kFile = "fuzz.json";

void check(const grainfit::Status& s) {
  if (!s.ok() && s.message().empty()) std::abort();  // every error must say what is wrong
}

/// Every getter on `key`, each on a fresh reader (a reader stops at its first error).
void read_key_every_way(const json& object, const std::string& path, const std::string& key) {
  const std::vector<std::string> choices = {"drained", "undrained", "constant_q"};
  auto fresh = [&] { return ObjectReader(object, kFile, path); };
  { auto r = fresh(); (void)r.number(key, Range::closed_open(0, 90)); check(r.status()); }
  { auto r = fresh(); (void)r.number_or(key, 1, Range::above(0)); check(r.status()); }
  { auto r = fresh(); (void)r.optional_number(key, Range::any()); check(r.status()); }
  { auto r = fresh(); (void)r.integer(key, 2, 5'000'000); check(r.status()); }
  { auto r = fresh(); (void)r.integer_or(key, 0, std::numeric_limits<std::int64_t>::min(),
                                          std::numeric_limits<std::int64_t>::max()); check(r.status()); }
  { auto r = fresh(); (void)r.boolean(key); check(r.status()); }
  { auto r = fresh(); (void)r.boolean_or(key, true); check(r.status()); }
  { auto r = fresh(); (void)r.string(key); check(r.status()); }
  { auto r = fresh(); (void)r.string_or(key, "out"); check(r.status()); }
  { auto r = fresh(); (void)r.choice(key, choices); check(r.status()); }
  { auto r = fresh(); (void)r.choice_or(key, "drained", choices); check(r.status()); }
  { auto r = fresh(); (void)r.numbers(key, 3, Range::open(0, 1)); check(r.status()); }
  { auto r = fresh(); (void)r.number_list(key, Range::at_least(0), 2); check(r.status()); }
  { auto r = fresh(); (void)r.interval(key, Range::above(0)); check(r.status()); }
  { auto r = fresh(); (void)r.string_list(key, 1); check(r.status()); }
  { auto r = fresh(); (void)r.objects(key, 1); check(r.status()); }
  { auto r = fresh(); (void)r.object(key); check(r.status()); }
  { auto r = fresh(); (void)r.optional_object(key); check(r.status()); }
  { auto r = fresh(); (void)r.has(key); r.fail(key, "is rejected by the fuzzer"); check(r.status()); }
  // A missing required key, with a misspelling of it among the present keys.
  { auto r = fresh(); (void)r.number(key + "_x", Range::any()); check(r.status()); }
}

/// Reads an object the way the parsers do: one reader, getters picked by the value's type,
/// children opened through it, then finish().
void walk(ObjectReader& r, const json& object, int depth) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    const std::string& key = it.key();
    const json& v = it.value();
    if (depth < 4) read_key_every_way(object, r.path(), key);
    switch (v.type()) {
      case json::value_t::object:
        if (depth < 16) {
          ObjectReader child = r.object(key);
          walk(child, v, depth + 1);
          check(child.finish());
        }
        break;
      case json::value_t::array:
        if (!v.empty() && v.front().is_object()) {
          if (depth < 16) {
            std::vector<ObjectReader> children = r.objects(key);
            for (std::size_t i = 0; i < children.size(); ++i) walk(children[i], v.at(i), depth + 1);
          }
        } else if (!v.empty() && v.front().is_string()) {
          (void)r.string_list(key);
        } else {
          (void)r.number_list(key, Range::any(), 0);
        }
        break;
      case json::value_t::string: (void)r.string(key); break;
      case json::value_t::boolean: (void)r.boolean(key); break;
      case json::value_t::number_integer:
      case json::value_t::number_unsigned:
        (void)r.integer(key, std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max());
        break;
      case json::value_t::number_float: (void)r.number(key, Range::any()); break;
      default: (void)r.has(key); break;
    }
  }
  check(r.status());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = grainfit::fuzz::as_text(data, size);
  auto parsed = grainfit::config::parse_json_text(text, kFile);
  check(parsed.status());
  grainfit::fuzz::explain("parse_json_text", parsed.status().message());
  if (!parsed.ok()) return 0;
  const json& doc = parsed.value();
  if (!doc.is_object()) std::abort();  // the documented contract

  {
    ObjectReader r(doc, kFile);
    walk(r, doc, 0);
    check(r.finish());
    grainfit::fuzz::explain("walk", r.status().message());
  }
  // The scene parser's section readers, each on its own reader (they expect their own object).
  {
    ObjectReader r(doc, kFile);
    (void)grainfit::read_sample(r);
    check(r.status());
  }
  {
    ObjectReader r(doc, kFile);
    (void)grainfit::read_material(r);
    (void)grainfit::read_numerics(r);
    (void)grainfit::read_preparation(r, 1e5);
    check(r.finish());
  }
  // Suggestions among the keys themselves (short ones, as the library only compares a key with
  // the parsers' own key names).
  std::vector<std::string> keys;
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (it.key().size() <= 64) keys.push_back(it.key());
  for (const auto& k : keys) (void)grainfit::config::closest_match(k, keys);
  return 0;
}
