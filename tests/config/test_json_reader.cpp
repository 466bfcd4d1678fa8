// The strict JSON reader: every message must name the file, the full key path, the value and what
// is allowed, so these tests check the messages as much as the values.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "grainfit/config/json_reader.hpp"

namespace grainfit::config {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string> kDrainage = {"drained", "undrained"};

json parse_ok(const std::string& text) {
  auto r = parse_json_text(text, "scene.json");
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? r.value() : json::object();
}

// ---------------------------------------------------------------------------------------------
// Table: a document, what the code reads from it, and what finish() must report.

struct ReaderCase {
  const char* name;
  const char* text;
  std::function<void(ObjectReader&)> read;
  std::vector<std::string> expected;  // substrings of the message; empty: must succeed
  std::vector<std::string> absent = {};
};

void PrintTo(const ReaderCase& c, std::ostream* os) { *os << c.name; }

class ReaderTable : public ::testing::TestWithParam<ReaderCase> {};

TEST_P(ReaderTable, Message) {
  const ReaderCase& c = GetParam();
  const json doc = parse_ok(c.text);
  ObjectReader r(doc, "scene.json");
  c.read(r);
  const Status s = r.finish();
  if (c.expected.empty()) {
    EXPECT_TRUE(s.ok()) << s.message();
    return;
  }
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(s.message().starts_with("scene.json: ")) << s.message();
  for (const auto& part : c.expected) EXPECT_NE(s.message().find(part), std::string::npos) << s.message();
  for (const auto& part : c.absent) EXPECT_EQ(s.message().find(part), std::string::npos) << s.message();
}

const ReaderCase kCases[] = {
    // unknown keys and suggestions
    {"unknown_key_suggestion", R"({"n_particle": 5})",
     [](ObjectReader& r) { r.integer_or("n_particles", 1, 1, 100); },
     {"unknown key 'n_particle'; did you mean 'n_particles'?", "allowed here: 'n_particles'"}},
    {"unknown_nested_key_suggestion", R"({"sample": {"sed": 1}})",
     [](ObjectReader& r) { r.object("sample").integer_or("seed", 1, 0, 100); },
     {"unknown key 'sample.sed'; did you mean 'seed'?"}},
    {"unknown_key_case_only", R"({"pc_kpa": 1})", [](ObjectReader& r) { r.number_or("Pc_kPa", 1, Range::above(0)); },
     {"unknown key 'pc_kpa'; did you mean 'Pc_kPa'?"}},
    {"unknown_key_without_unit", R"({"Pc": 100})", [](ObjectReader& r) { r.number_or("Pc_kPa", 1, Range::above(0)); },
     {"unknown key 'Pc'; did you mean 'Pc_kPa'?"}},
    {"unknown_key_transposition", R"({"raduis_m": 1})", [](ObjectReader& r) { r.number_or("radius_m", 1, Range::any()); },
     {"did you mean 'radius_m'?"}},
    {"unknown_key_no_close_match", R"({"zzz": 1})", [](ObjectReader& r) { r.number_or("Pc_kPa", 1, Range::any()); },
     {"unknown key 'zzz' (allowed here: 'Pc_kPa')"}, {"did you mean"}},
    {"unknown_key_in_empty_schema", R"({"a": 1})", [](ObjectReader&) {}, {"unknown key 'a' (this object takes no keys)"}},
    {"unread_child_object_is_unknown", R"({"sample": {"seed": 1}})", [](ObjectReader&) {}, {"unknown key 'sample'"}},
    {"unknown_key_in_array_element", R"({"tests": [{"file": "a.csv", "fil": "b"}]})",
     [](ObjectReader& r) {
       for (auto& t : r.objects("tests")) t.string("file");
     },
     {"unknown key 'tests[0].fil'; did you mean 'file'?"}},
    {"has_declares_the_key", R"({"extra": {"anything": [1, 2]}})", [](ObjectReader& r) { EXPECT_TRUE(r.has("extra")); },
     {}},

    // wrong types
    {"number_given_string", R"({"Pc_kPa": "200"})", [](ObjectReader& r) { r.number("Pc_kPa", Range::above(0)); },
     {"key 'Pc_kPa' = \"200\" is a string; expected: a number > 0"}},
    {"number_given_bool", R"({"x": true})", [](ObjectReader& r) { r.number("x", Range::closed(0, 1)); },
     {"key 'x' = true is a boolean; expected: a number in [0, 1]"}},
    {"number_given_null", R"({"x": null})", [](ObjectReader& r) { r.number_or("x", 0, Range::any()); },
     {"key 'x' = null is null; expected: a finite number"}},
    {"bool_given_number", R"({"flag": 1})", [](ObjectReader& r) { r.boolean("flag"); },
     {"key 'flag' = 1 is a number; expected: true or false"}},
    {"string_given_number", R"({"output": 3})", [](ObjectReader& r) { r.string("output"); },
     {"key 'output' = 3 is a number; expected: a string"}},
    {"object_given_number", R"({"sample": 3})", [](ObjectReader& r) { r.object("sample").number("x", Range::any()); },
     {"key 'sample' = 3 is a number; expected: an object"}},
    {"optional_object_given_array", R"({"sample": []})", [](ObjectReader& r) { r.optional_object("sample"); },
     {"key 'sample' = [] is an array; expected: an object"}},
    {"array_given_number", R"({"r": 5})", [](ObjectReader& r) { r.numbers("r", 2, Range::above(0)); },
     {"key 'r' = 5 is a number; expected: an array of 2 numbers, each > 0"}},
    {"array_element_given_string", R"({"r": [1, "2"]})", [](ObjectReader& r) { r.number_list("r", Range::any()); },
     {"key 'r[1]' = \"2\" is a string; expected: a finite number"}},
    {"objects_element_not_object", R"({"tests": [1]})", [](ObjectReader& r) { r.objects("tests"); },
     {"key 'tests[0]' = 1 is a number; expected: an object"}},
    {"string_list_element_not_string", R"({"files": ["a", 2]})", [](ObjectReader& r) { r.string_list("files"); },
     {"key 'files[1]' = 2 is a number; expected: a string"}},

    // ranges: each end, open and closed
    {"closed_low_end_accepts", R"({"x": 0})", [](ObjectReader& r) { EXPECT_EQ(r.number("x", Range::closed(0, 1)), 0); }, {}},
    {"closed_high_end_accepts", R"({"x": 1})", [](ObjectReader& r) { EXPECT_EQ(r.number("x", Range::closed(0, 1)), 1); }, {}},
    {"closed_below_low_end", R"({"x": -0.1})", [](ObjectReader& r) { r.number("x", Range::closed(0, 1)); },
     {"key 'x' = -0.1 is out of range; allowed: [0, 1]"}},
    {"closed_above_high_end", R"({"x": 1.5})", [](ObjectReader& r) { r.number("x", Range::closed(0, 1)); },
     {"key 'x' = 1.5 is out of range; allowed: [0, 1]"}},
    {"open_high_end_rejects_bound", R"({"material": {"phi_c_deg": 90}})",
     [](ObjectReader& r) { r.object("material").number("phi_c_deg", Range::closed_open(0, 90)); },
     {"key 'material.phi_c_deg' = 90 is out of range; allowed: [0, 90)"}},
    {"open_high_end_accepts_below", R"({"phi_c_deg": 89.999})",
     [](ObjectReader& r) { EXPECT_EQ(r.number("phi_c_deg", Range::closed_open(0, 90)), 89.999); }, {}},
    {"open_low_end_rejects_bound", R"({"Pc_kPa": 0})", [](ObjectReader& r) { r.number("Pc_kPa", Range::above(0)); },
     {"key 'Pc_kPa' = 0 is out of range; allowed: > 0"}},
    {"open_open_interval", R"({"x": 1})", [](ObjectReader& r) { r.number("x", Range::open(0, 1)); },
     {"allowed: (0, 1)"}},
    {"open_closed_interval", R"({"x": 0})", [](ObjectReader& r) { r.number("x", Range::open_closed(0, 1)); },
     {"allowed: (0, 1]"}},
    {"at_least", R"({"x": -1})", [](ObjectReader& r) { r.number("x", Range::at_least(0)); }, {"allowed: >= 0"}},
    {"at_most", R"({"x": 2e5})", [](ObjectReader& r) { r.number("x", Range::at_most(1e5)); },
     {"key 'x' = 200000.0 is out of range; allowed: <= 100000"}},

    // integers
    {"integer_rejects_fraction", R"({"seed": 2.5})", [](ObjectReader& r) { r.integer("seed", 0, 1000); },
     {"key 'seed' = 2.5 is not a whole number; expected: an integer in [0, 1000]"}},
    {"integer_rejects_huge_float", R"({"n": 1e30})", [](ObjectReader& r) { r.integer("n", 1, 1000000); },
     {"key 'n' = 1e+30 is out of range; allowed: [1, 1000000]"}},
    {"integer_rejects_huge_unsigned", R"({"n": 18446744073709551615})",
     [](ObjectReader& r) { r.integer("n", 0, std::numeric_limits<std::int64_t>::max()); },
     {"key 'n' = 18446744073709551615 is out of range; allowed: >= 0"}},
    {"integer_below_range", R"({"n_particles": 0})", [](ObjectReader& r) { r.integer("n_particles", 1, 1000000); },
     {"key 'n_particles' = 0 is out of range; allowed: [1, 1000000]"}},
    {"integer_above_range", R"({"n_particles": 1000001})", [](ObjectReader& r) { r.integer("n_particles", 1, 1000000); },
     {"allowed: [1, 1000000]"}},
    {"integer_accepts_whole_float", R"({"n": 2e3})", [](ObjectReader& r) { EXPECT_EQ(r.integer("n", 1, 10000), 2000); }, {}},
    {"integer_accepts_negative", R"({"n": -3})", [](ObjectReader& r) { EXPECT_EQ(r.integer("n", -5, 5), -3); }, {}},
    {"integer_given_string", R"({"n": "3"})", [](ObjectReader& r) { r.integer("n", 0, 5); },
     {"key 'n' = \"3\" is a string; expected: an integer in [0, 5]"}},

    // missing required keys
    {"missing_required", R"({})", [](ObjectReader& r) { r.number("Pc_kPa", Range::above(0)); },
     {"required key 'Pc_kPa' is missing; expected: a number > 0"}},
    {"missing_required_nested", R"({"sample": {}})", [](ObjectReader& r) { r.object("sample").integer("seed", 0, 9); },
     {"required key 'sample.seed' is missing; expected: an integer in [0, 9]"}},
    {"missing_required_names_the_typo", R"({"sample": {"n_particle": 2000}})",
     [](ObjectReader& r) { r.object("sample").integer("n_particles", 1, 100000); },
     {"required key 'sample.n_particles' is missing; expected: an integer in [1, 100000]; is 'sample.n_particle' a "
      "misspelling of it?"}},
    {"missing_required_object", R"({})", [](ObjectReader& r) { r.object("sample").integer("seed", 0, 9); },
     {"required key 'sample' is missing; expected: an object"}},
    {"optional_missing_is_fine", R"({})",
     [](ObjectReader& r) {
       EXPECT_EQ(r.number_or("x", 7, Range::any()), 7);
       EXPECT_FALSE(r.optional_number("y", Range::any()).has_value());
       EXPECT_EQ(r.integer_or("n", 3, 0, 5), 3);
       EXPECT_TRUE(r.boolean_or("b", true));
       EXPECT_EQ(r.string_or("s", "dflt"), "dflt");
       EXPECT_EQ(r.choice_or("kind", "drained", kDrainage), "drained");
       EXPECT_FALSE(r.optional_object("o").has_value());
       EXPECT_FALSE(r.has("z"));
     },
     {}},

    // nested paths in messages
    {"nested_array_element_path", R"({"sample": {"radius_range_m": [0.014, -1]}})",
     [](ObjectReader& r) { r.object("sample").interval("radius_range_m", Range::above(0)); },
     {"key 'sample.radius_range_m[1]' = -1 is out of range; allowed: > 0"}},
    {"array_of_objects_path", R"({"validation_tests": [{"Pc_kPa": 100}, {"Pc_kPa": -5}]})",
     [](ObjectReader& r) {
       for (auto& t : r.objects("validation_tests")) t.number("Pc_kPa", Range::above(0));
     },
     {"key 'validation_tests[1].Pc_kPa' = -5 is out of range; allowed: > 0"}},
    {"deep_path", R"({"a": {"b": {"c": [{"d": "x"}]}}})",
     [](ObjectReader& r) {
       for (auto& o : r.object("a").object("b").objects("c")) o.number("d", Range::any());
     },
     {"key 'a.b.c[0].d' = \"x\" is a string"}},

    // arrays: length and order
    {"interval_too_short", R"({"r": [0.01]})", [](ObjectReader& r) { r.interval("r", Range::above(0)); },
     {"key 'r' = [0.01] has 1 element; expected: [min, max] with min < max, each > 0"}},
    {"interval_too_long", R"({"r": [1, 2, 3]})", [](ObjectReader& r) { r.interval("r", Range::any()); },
     {"has 3 elements"}},
    {"interval_decreasing", R"({"sample": {"radius_range_m": [0.026, 0.014]}})",
     [](ObjectReader& r) { r.object("sample").interval("radius_range_m", Range::above(0)); },
     {"key 'sample.radius_range_m' = [0.026,0.014] is not an increasing interval; expected: [min, max] with min < max"}},
    {"interval_equal_ends", R"({"r": [2, 2]})", [](ObjectReader& r) { r.interval("r", Range::any()); },
     {"is not an increasing interval"}},
    {"fixed_count_mismatch", R"({"v": [1, 2]})", [](ObjectReader& r) { r.numbers("v", 3, Range::closed(0, 5)); },
     {"key 'v' = [1,2] has 2 elements; expected: an array of 3 numbers, each in [0, 5]"}},
    {"list_too_short", R"({"grid": []})", [](ObjectReader& r) { r.number_list("grid", Range::at_least(0), 2); },
     {"key 'grid' = [] has 0 elements; expected: an array of at least 2 numbers, each >= 0"}},
    {"objects_too_few", R"({"tests": []})", [](ObjectReader& r) { r.objects("tests", 1); },
     {"key 'tests' = [] has 0 elements; expected: an array of at least 1 objects"}},

    // choices
    {"choice_suggestion", R"({"kind": "drianed"})", [](ObjectReader& r) { r.choice("kind", kDrainage); },
     {"key 'kind' = \"drianed\" is not allowed; allowed: one of 'drained', 'undrained'; did you mean 'drained'?"}},
    {"choice_no_suggestion", R"({"kind": "xyz"})", [](ObjectReader& r) { r.choice("kind", kDrainage); },
     {"is not allowed; allowed: one of 'drained', 'undrained'"}, {"did you mean"}},

    // caller checks and the first-error rule
    {"fail_names_key_and_value", R"({"a": 3})", [](ObjectReader& r) { r.fail("a", "must be even"); },
     {"scene.json: key 'a' = 3 must be even"}},
    {"fail_on_absent_key", R"({})", [](ObjectReader& r) { r.fail("file", "is needed when 'kind' is set"); },
     {"scene.json: key 'file' is needed when 'kind' is set"}},
    {"first_error_is_kept", R"({"a": "x", "b": -1, "c": 1})",
     [](ObjectReader& r) {
       EXPECT_EQ(r.number("a", Range::any()), 0.0);
       EXPECT_EQ(r.number("b", Range::at_least(0)), 0.0);  // a no-op now
       EXPECT_EQ(r.integer_or("c", 9, 0, 5), 9);          // returns the fallback, reads nothing
       r.fail("c", "later problem");
     },
     {"key 'a' = \"x\" is a string"}, {"'b'", "later problem"}},
    {"finish_after_error_does_not_report_unknown", R"({"a": "x", "zzz": 1})",
     [](ObjectReader& r) { r.number("a", Range::any()); }, {"key 'a'"}, {"zzz"}},
};

INSTANTIATE_TEST_SUITE_P(Cases, ReaderTable, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return std::string(info.param.name); });

// ---------------------------------------------------------------------------------------------
// The full message, exactly as the user sees it.

TEST(ObjectReader, ExactOutOfRangeMessage) {
  const json doc = parse_ok(R"({"material": {"phi_c_deg": 95}})");
  ObjectReader r(doc, "scene.json");
  r.object("material").number("phi_c_deg", Range::closed_open(0, 90));
  EXPECT_EQ(r.finish().message(), "scene.json: key 'material.phi_c_deg' = 95 is out of range; allowed: [0, 90)");
}

TEST(ObjectReader, ReadsATypicalConfig) {
  const json doc = parse_ok(R"({
    "sample": {"n_particles": 2000, "radius_range_m": [0.014, 0.026], "density_kg_m3": 2650, "seed": 1},
    "fixed": {"Ec_kPa": 2e5, "alpha_s": 0.2},
    "validation_tests": [{"file": "a.csv", "Pc_kPa": 100}, {"file": "b.csv", "Pc_kPa": 400}],
    "kind": "undrained", "verbose": true, "tags": ["x", "y"], "grid": [0, 0.5, 1]
  })");
  ObjectReader r(doc, "sand.json");
  ObjectReader sample = r.object("sample");
  EXPECT_EQ(sample.path(), "sample");
  EXPECT_EQ(sample.path_of("seed"), "sample.seed");
  EXPECT_EQ(sample.integer("n_particles", 1, 1000000), 2000);
  const auto radii = sample.interval("radius_range_m", Range::above(0));
  EXPECT_DOUBLE_EQ(radii[0], 0.014);
  EXPECT_DOUBLE_EQ(radii[1], 0.026);
  EXPECT_DOUBLE_EQ(sample.number("density_kg_m3", Range::above(0)), 2650);
  EXPECT_EQ(sample.integer("seed", 0, 1 << 30), 1);
  ObjectReader fixed = r.object("fixed");
  EXPECT_DOUBLE_EQ(fixed.number("Ec_kPa", Range::above(0)), 2e5);
  EXPECT_DOUBLE_EQ(fixed.optional_number("alpha_s", Range::at_least(0)).value(), 0.2);
  const auto tests = r.objects("validation_tests", 1);
  ASSERT_EQ(tests.size(), 2u);
  EXPECT_EQ(tests[1].path(), "validation_tests[1]");
  std::vector<std::string> files;
  for (auto t : tests) {
    files.push_back(t.string("file"));
    t.number("Pc_kPa", Range::above(0));
  }
  EXPECT_EQ(files, (std::vector<std::string>{"a.csv", "b.csv"}));
  EXPECT_EQ(r.choice("kind", kDrainage), "undrained");
  EXPECT_TRUE(r.boolean("verbose"));
  EXPECT_EQ(r.string_list("tags"), (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(r.number_list("grid", Range::closed(0, 1), 2), (std::vector<double>{0, 0.5, 1}));
  const Status s = r.finish();
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(r.file(), "sand.json");
}

TEST(ObjectReader, ReopeningAnObjectSharesItsKeys) {
  // Reading a child object in two places must not make the keys read in the first look unknown.
  const json doc = parse_ok(R"({"sample": {"a": 1, "b": 2}})");
  ObjectReader r(doc, "scene.json");
  r.object("sample").number("a", Range::any());
  r.object("sample").number("b", Range::any());
  EXPECT_TRUE(r.finish().ok()) << r.status().message();
}

TEST(ObjectReader, ChildFinishChecksOnlyItsSubtree) {
  const json doc = parse_ok(R"({"sample": {"a": 1}, "other": {"zzz": 1}})");
  ObjectReader r(doc, "scene.json");
  ObjectReader sample = r.object("sample");
  sample.number("a", Range::any());
  r.object("other");
  EXPECT_TRUE(sample.finish().ok());
  const Status s = r.finish();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("unknown key 'other.zzz'"), std::string::npos) << s.message();
}

TEST(ObjectReader, ChildErrorReachesTheParent) {
  const json doc = parse_ok(R"({"sample": {"seed": -1}})");
  ObjectReader r(doc, "scene.json");
  r.object("sample").integer("seed", 0, 10);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sample.seed"), std::string::npos);
}

TEST(ObjectReader, RejectsNonFiniteNumbersBuiltInCode) {
  // JSON text cannot hold inf, but a json value built in code can; it must still be refused.
  json doc = json::object();
  doc["x"] = std::numeric_limits<double>::infinity();
  ObjectReader r(doc, "scene.json");
  r.number("x", Range::any());
  EXPECT_NE(r.status().message().find("key 'x' = inf is not a finite number"), std::string::npos)
      << r.status().message();
}

TEST(ObjectReader, TopLevelMustBeAnObject) {
  const json doc = json::array({1, 2});
  ObjectReader r(doc, "scene.json");
  EXPECT_EQ(r.number_or("x", 5, Range::any()), 5);
  const Status s = r.finish();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("scene.json: the top level is an array"), std::string::npos) << s.message();
}

TEST(RangeText, Describe) {
  EXPECT_EQ(Range::closed_open(0, 90).describe(), "[0, 90)");
  EXPECT_EQ(Range::closed(0.014, 0.026).describe(), "[0.014, 0.026]");
  EXPECT_EQ(Range::above(0).describe(), "> 0");
  EXPECT_EQ(Range::at_least(1e-3).describe(), ">= 0.001");
  EXPECT_EQ(Range::at_most(1).describe(), "<= 1");
  EXPECT_EQ(Range::any().describe(), "any finite number");
  EXPECT_FALSE(Range::any().contains(std::numeric_limits<double>::quiet_NaN()));
}

TEST(Suggestions, EditDistanceAndClosestMatch) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("raduis", "radius"), 1u);  // one transposition
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  const std::vector<std::string> keys = {"n_particles", "radius_range_m", "seed", "density_kg_m3"};
  EXPECT_EQ(closest_match("n_particle", keys), "n_particles");
  EXPECT_EQ(closest_match("sede", keys), "seed");
  EXPECT_EQ(closest_match("density", keys), "density_kg_m3");  // unit suffix left out
  EXPECT_EQ(closest_match("temperature", keys), "");
  EXPECT_EQ(closest_match("x", {"y"}), "");
}

// ---------------------------------------------------------------------------------------------
// Whole files

class JsonFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("grainfit_json_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }
  fs::path dir_;
};

TEST_F(JsonFile, ReadsAValidFile) {
  const std::string path = write("scene.json", "\xEF\xBB\xBF{\"name\": \"caf\xC3\xA9 \xF0\x9F\x98\x80\", \"x\": [1, 2.5]}\n");
  auto r = read_json_file(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value()["x"][1].get<double>(), 2.5);
}

TEST_F(JsonFile, MissingFile) {
  const std::string path = (dir_ / "nope.json").string();
  auto r = read_json_file(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_EQ(r.status().message(), path + ": cannot read: no such file");
}

TEST_F(JsonFile, Directory) {
  auto r = read_json_file(dir_.string());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_NE(r.status().message().find("is a directory"), std::string::npos) << r.status().message();
}

TEST_F(JsonFile, EmptyAndBlankFiles) {
  for (const char* bytes : {"", "  \n\t\r\n", "\xEF\xBB\xBF"}) {
    const std::string path = write("empty.json", bytes);
    auto r = read_json_file(path);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().find(path + ": file is empty"), 0u) << r.status().message();
  }
}

TEST_F(JsonFile, Latin1ByteReportsOffsetLineAndColumn) {
  // "café" saved as Latin-1: the é is the single byte 0xE9.
  const std::string path = write("latin1.json", "{\n  \"name\": \"caf\xE9\"\n}\n");
  auto r = read_json_file(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), path +
                                      ": invalid UTF-8 at byte offset 16 (line 2, column 15): byte 0xE9 is not part "
                                      "of a valid UTF-8 character; save the file as UTF-8");
}

TEST(Utf8, MalformedSequencesAreRejected) {
  struct Case {
    const char* name;
    std::string bytes;
    const char* where;
  };
  const Case cases[] = {
      {"lone continuation", "{\"a\": \"\x80\"}", "byte offset 7 "},
      {"overlong slash", "{\"a\": \"\xC0\xAF\"}", "byte offset 7 "},
      {"truncated at end", "{\"a\": 1} \xE2\x82", "byte offset 9 "},
      {"bad continuation", "{\"a\": \"\xE2\x28\xA1\"}", "byte offset 7 "},
      {"surrogate", "{\"a\": \"\xED\xA0\x80\"}", "byte offset 7 "},
      {"above U+10FFFF", "{\"a\": \"\xF4\x90\x80\x80\"}", "byte offset 7 "},
      {"0xFF", "{\"a\": \"\xFF\"}", "byte offset 7 "},
      {"after multibyte on line 2", "{\"a\":\n\"\xC3\xA9\xFF\"}", "(line 2, column 3)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    auto r = parse_json_text(c.bytes, "s.json");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("invalid UTF-8"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(c.where), std::string::npos) << r.status().message();
  }
}

TEST(ParseJsonText, SyntaxErrorsGiveLineAndColumn) {
  struct Case {
    const char* name;
    const char* text;
    const char* where;
  };
  const Case cases[] = {
      {"missing value", "{\n  \"a\": 1,\n  \"b\": }\n", "line 3, column 8"},
      {"trailing comma", "{\n  \"a\": 1,\n}", "line 3, column 1"},
      {"missing comma", "{\"a\": 1\n \"b\": 2}", "line 2, column 4"},  // nlohmann points at the token's end,
      {"unquoted key", "{a: 1}", "line 1, column 2"},
      {"comment", "{\n // no comments in JSON\n}", "line 2, column"},
      {"unterminated", "{\"a\": [1, 2", "line 1, column"},
      {"trailing garbage", "{} x", "line 1, column 4"},
      {"NaN literal", "{\"a\": NaN}", "line 1, column"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    auto r = parse_json_text(c.text, "scene.json");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().find("scene.json: "), 0u) << r.status().message();
    EXPECT_NE(r.status().message().find(c.where), std::string::npos) << r.status().message();
  }
}

TEST(ParseJsonText, HugeNumberIsRejectedWithItsPosition) {
  for (const char* literal : {"1e400", "-1e400"}) {
    const std::string text = std::string("{\n  \"x\": ") + literal + "\n}";
    auto r = parse_json_text(text, "scene.json");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message(), std::string("scene.json: line 2, column 8: number ") + literal +
                                        " is too large for a double (limit about 1.8e308)");
  }
}

TEST(ParseJsonText, DuplicateKeysAreRejectedWithTheirPath) {
  auto r = parse_json_text(R"({"sample": {"seed": 1, "n": [{"a": 1, "a": 2}]}})", "scene.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "scene.json: duplicate key 'sample.n[0].a'; each key may appear once");
  auto top = parse_json_text(R"({"seed": 1, "seed": 1})", "scene.json");
  ASSERT_FALSE(top.ok());
  EXPECT_NE(top.status().message().find("duplicate key 'seed'"), std::string::npos);
}

TEST(ParseJsonText, TopLevelMustBeAnObject) {
  for (const char* text : {"[1, 2]", "3", "\"x\"", "null"}) {
    auto r = parse_json_text(text, "scene.json");
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().message().find("scene.json: the top level is "), 0u) << r.status().message();
    EXPECT_NE(r.status().message().find("expected a JSON object"), std::string::npos);
  }
}

TEST(ParseJsonText, KeepsStructureAndNumberKinds) {
  auto r = parse_json_text(R"({"a": {"b": [1, -2, 3.5, true, null, "s", {"c": []}]}, "big": 1e300})", "x.json");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const json& j = r.value();
  EXPECT_EQ(j, json::parse(R"({"a": {"b": [1, -2, 3.5, true, null, "s", {"c": []}]}, "big": 1e300})"));
  EXPECT_TRUE(j["a"]["b"][0].is_number_unsigned());
  EXPECT_TRUE(j["a"]["b"][1].is_number_integer());
  EXPECT_TRUE(j["a"]["b"][2].is_number_float());
}

}  // namespace
}  // namespace grainfit::config
