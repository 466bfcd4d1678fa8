// Experimental curve loaders: the shipped data must load with the values their READMEs state,
// and every malformed file must be refused with a message naming the file, line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "grainfit/calibrate/curves.hpp"

namespace grainfit::calibrate {
namespace {

namespace fs = std::filesystem;

const std::string kDataDir = std::string(GRAINFIT_SOURCE_DIR) + "/data";
const std::string kTwinDir = kDataDir + "/table2-twin";
const std::string kKarlsruhe = kDataDir + "/karlsruhe/karlsruhe_fine_sand_loose_TMD1-5.csv";

bool strictly_increasing(const std::vector<double>& v) {
  for (std::size_t i = 1; i < v.size(); ++i)
    if (!(v[i] > v[i - 1])) return false;
  return true;
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Shipped data: the Table 2 twin (grainfit CSV)

struct TwinFile {
  const char* name;
  const char* kind;
  double Pc_kPa;
  double n0;
  std::size_t points;
};

void PrintTo(const TwinFile& f, std::ostream* os) { *os << f.name; }

class TwinCurves : public ::testing::TestWithParam<TwinFile> {};

TEST_P(TwinCurves, LoadWithTheirReadmeValues) {
  const TwinFile& f = GetParam();
  const std::string path = kTwinDir + "/" + f.name + ".csv";
  auto r = load_curve_csv(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Curve& c = r.value();
  EXPECT_EQ(c.file, path);
  EXPECT_EQ(c.test_id, f.name);
  EXPECT_EQ(c.kind, f.kind);
  EXPECT_EQ(c.drained(), std::string(f.kind) == "drained");
  EXPECT_DOUBLE_EQ(c.Pc_kPa, f.Pc_kPa);
  ASSERT_TRUE(c.n0.has_value());
  EXPECT_DOUBLE_EQ(*c.n0, f.n0);
  ASSERT_TRUE(c.e0.has_value());  // derived from n0
  EXPECT_NEAR(*c.e0, f.n0 / (1 - f.n0), 1e-12);
  EXPECT_EQ(c.size(), f.points);
  EXPECT_EQ(c.q_kPa.size(), f.points);
  if (c.drained()) {
    EXPECT_EQ(c.eps_v_pct.size(), f.points);
    EXPECT_TRUE(c.p_kPa.empty());
  } else {
    EXPECT_EQ(c.p_kPa.size(), f.points);
    EXPECT_TRUE(c.eps_v_pct.empty());
    EXPECT_DOUBLE_EQ(c.p_kPa.front(), 200.0);
  }
  EXPECT_TRUE(strictly_increasing(c.eps_a_pct));
  EXPECT_TRUE(all_finite(c.q_kPa));
  EXPECT_DOUBLE_EQ(c.eps_a_pct.front(), 0.0);
  EXPECT_DOUBLE_EQ(c.q_kPa.front(), 0.0);
  EXPECT_GT(c.eps_a_pct.back(), c.drained() ? 29.9 : 14.9);
  // Every metadata pair is kept as text; pieces without a key of their own stay with the key
  // before them on the line.
  EXPECT_EQ(c.metadata.at("Pc_kPa"), std::to_string(static_cast<int>(f.Pc_kPa)));
  EXPECT_NE(c.metadata.at("test").find("triaxial compression"), std::string::npos);
  EXPECT_NE(c.metadata.at("model").find("eta_r 0.22"), std::string::npos);
  EXPECT_NE(c.metadata.at("sample").find("inertia number 0.000165"), std::string::npos);
  EXPECT_TRUE(c.metadata.contains("n_after_compaction_with_adhesion"));
}

INSTANTIATE_TEST_SUITE_P(Shipped, TwinCurves,
                         ::testing::Values(TwinFile{"drained_100kPa", "drained", 100, 0.4547, 301},
                                           TwinFile{"drained_200kPa", "drained", 200, 0.4464, 301},
                                           TwinFile{"drained_200kPa_seed2", "drained", 200, 0.4572, 301},
                                           TwinFile{"drained_400kPa", "drained", 400, 0.4789, 301},
                                           TwinFile{"undrained_200kPa", "undrained", 200, 0.4464, 151}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(TwinCurves, KnownValues) {
  auto r = load_curve_csv(kTwinDir + "/drained_200kPa.csv");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Curve& c = r.value();
  EXPECT_DOUBLE_EQ(c.eps_a_pct[1], 0.107);
  EXPECT_DOUBLE_EQ(c.q_kPa[1], 17.998);
  EXPECT_DOUBLE_EQ(c.eps_v_pct[1], 0.0640);
  EXPECT_DOUBLE_EQ(c.q_kPa.back(), 447.198);
}

// ---------------------------------------------------------------------------------------------
// Shipped data: loose Karlsruhe fine sand (Sand Triaxial Test Database)

TEST(Karlsruhe, Material) {
  auto r = load_stdb(kKarlsruhe);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const StdbMaterial& m = r.value();
  EXPECT_EQ(m.name, "Karlsruhe fine sand");
  EXPECT_EQ(m.license, "CC-BY-4.0");
  EXPECT_EQ(m.info.at("testing_laboratory"), "Karlsruhe Institute of Technology (KIT), Germany");  // quoted, with commas
  EXPECT_EQ(m.info.at("format_version"), "1.1");
  ASSERT_EQ(m.sources.size(), 1u);
  EXPECT_EQ(m.sources[0].id, "S1");
  EXPECT_TRUE(m.sources[0].citation.starts_with("Wichtmann, T. & Triantafyllidis, T. (2016)."));
  EXPECT_EQ(m.sources[0].doi_or_url, "https://doi.org/10.1007/s11440-015-0402-z");
  EXPECT_EQ(m.sources[0].type, "journal article");
  EXPECT_DOUBLE_EQ(m.index("d50").value(), 0.14);
  EXPECT_DOUBLE_EQ(m.index("Cu").value(), 1.5);
  EXPECT_DOUBLE_EQ(m.index("Gs").value(), 2.65);
  EXPECT_DOUBLE_EQ(m.index("e_max").value(), 1.054);
  EXPECT_DOUBLE_EQ(m.index("e_min").value(), 0.677);
  EXPECT_DOUBLE_EQ(m.index("phi_c").value(), 33.1);
  EXPECT_EQ(m.index_properties.at("phi_c").unit, "deg");
  EXPECT_FALSE(m.index("no_such").has_value());
  ASSERT_EQ(m.psd.size(), 7u);
  EXPECT_DOUBLE_EQ(m.psd.front().diameter_mm, 0.0631);
  EXPECT_DOUBLE_EQ(m.psd.front().finer_pct, 1.53);
  EXPECT_DOUBLE_EQ(m.psd.back().diameter_mm, 0.3135);
  EXPECT_DOUBLE_EQ(m.psd.back().finer_pct, 100.0);
  EXPECT_EQ(m.tests.size(), 25u);  // the whole programme; the file holds data for five
  EXPECT_EQ(m.tests_with_data(), (std::vector<std::string>{"TMD1", "TMD2", "TMD3", "TMD4", "TMD5"}));
  const StdbTest* t3 = m.find_test("TMD3");
  ASSERT_NE(t3, nullptr);
  EXPECT_EQ(t3->drainage, "drained");
  EXPECT_DOUBLE_EQ(t3->sigma_r0_kPa.value(), 201.0);
  EXPECT_DOUBLE_EQ(t3->sigma_v0_kPa.value(), 203.5);
  EXPECT_DOUBLE_EQ(t3->e0.value(), 0.9751);
  EXPECT_DOUBLE_EQ(t3->Dr0_pct.value(), 20.9);
  EXPECT_EQ(t3->n_points.value(), 201u);
  EXPECT_EQ(t3->data_rows, 201u);
  EXPECT_EQ(m.find_test("TMD9")->data_rows, 0u);
  EXPECT_FALSE(m.preamble.empty());
}

TEST(Karlsruhe, TestTMD3) {
  auto r = load_stdb_test(kKarlsruhe, "TMD3");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Curve& c = r.value();
  EXPECT_EQ(c.test_id, "TMD3");
  EXPECT_EQ(c.kind, "drained");
  EXPECT_NEAR(c.Pc_kPa, 201.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.e0.value(), 0.9751);
  EXPECT_NEAR(c.n0.value(), 0.9751 / 1.9751, 1e-12);
  ASSERT_EQ(c.size(), 201u);
  ASSERT_EQ(c.eps_v_pct.size(), 201u);
  ASSERT_EQ(c.p_kPa.size(), 201u);
  // First row "TMD3,0,0,200.98,203.48" and last "TMD3,20,1.4532,199.89,710.62".
  EXPECT_DOUBLE_EQ(c.q_kPa.front(), 203.48 - 200.98);
  EXPECT_DOUBLE_EQ(c.p_kPa.front(), (203.48 + 2 * 200.98) / 3);
  EXPECT_DOUBLE_EQ(c.eps_a_pct.back(), 20.0);
  EXPECT_DOUBLE_EQ(c.eps_v_pct.back(), 1.4532);
  EXPECT_DOUBLE_EQ(c.q_kPa.back(), 710.62 - 199.89);
  EXPECT_DOUBLE_EQ(c.eps_v_pct[1], 0.0623);
  EXPECT_TRUE(strictly_increasing(c.eps_a_pct));
  // The source travels with the curve: original tests, database, licence.
  EXPECT_NE(c.source.find("Wichtmann"), std::string::npos) << c.source;
  EXPECT_NE(c.source.find("10.1007/s11440-015-0402-z"), std::string::npos) << c.source;
  EXPECT_NE(c.source.find("doi:10.4121/086847a6-ba39-4d66-973b-6b93028c7ad8"), std::string::npos) << c.source;
  EXPECT_NE(c.source.find("CC-BY-4.0"), std::string::npos) << c.source;
  EXPECT_EQ(c.metadata.at("Dr_0[%]"), "20.9");
  EXPECT_EQ(c.metadata.at("material_name"), "Karlsruhe fine sand");
  EXPECT_EQ(c.metadata.at("license"), "CC-BY-4.0");
}

TEST(Karlsruhe, AllFiveTests) {
  const std::pair<const char*, double> tests[] = {
      {"TMD1", 50.6}, {"TMD2", 100.2}, {"TMD3", 201}, {"TMD4", 300}, {"TMD5", 398.3}};
  for (const auto& [id, Pc] : tests) {
    SCOPED_TRACE(id);
    auto r = load_stdb_test(kKarlsruhe, id);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_DOUBLE_EQ(r.value().Pc_kPa, Pc);
    EXPECT_EQ(r.value().size(), 201u);
    EXPECT_TRUE(strictly_increasing(r.value().eps_a_pct));
    EXPECT_TRUE(all_finite(r.value().q_kPa));
    EXPECT_TRUE(all_finite(r.value().eps_v_pct));
  }
}

TEST(Karlsruhe, UnknownTestListsTheAvailableOnes) {
  auto r = load_stdb_test(kKarlsruhe, "TMD33");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find(kKarlsruhe + ": no test 'TMD33'; tests with data in this file: TMD1, TMD2, TMD3, "
                                                   "TMD4, TMD5"),
            std::string::npos)
      << r.status().message();
}

TEST(Karlsruhe, ProgrammeTestWithoutData) {
  auto r = load_stdb_test(kKarlsruhe, "TMD9");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("test 'TMD9' (TEST_PROGRAMME, line 51) has no rows in TEST_DATA"),
            std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("TMD1, TMD2, TMD3, TMD4, TMD5"), std::string::npos);
}

TEST(FormatSniffing, IsStdbFile) {
  EXPECT_TRUE(is_stdb_file(kKarlsruhe));
  EXPECT_FALSE(is_stdb_file(kTwinDir + "/drained_200kPa.csv"));
  EXPECT_FALSE(is_stdb_file(kTwinDir + "/no_such_file.csv"));
  EXPECT_FALSE(is_stdb_file(kTwinDir));
}

TEST(FormatSniffing, LoadCurveAcceptsEitherFormat) {
  auto stdb = load_curve(kKarlsruhe, "TMD1");
  ASSERT_TRUE(stdb.ok()) << stdb.status().message();
  EXPECT_DOUBLE_EQ(stdb.value().Pc_kPa, 50.6);
  auto csv = load_curve(kTwinDir + "/drained_400kPa.csv");
  ASSERT_TRUE(csv.ok()) << csv.status().message();
  EXPECT_DOUBLE_EQ(csv.value().Pc_kPa, 400);
  EXPECT_TRUE(load_curve(kTwinDir + "/drained_400kPa.csv", "drained_400kPa").ok());

  auto no_id = load_curve(kKarlsruhe);
  ASSERT_FALSE(no_id.ok());
  EXPECT_NE(no_id.status().message().find("say which with a test_id; tests with data in this file: TMD1"),
            std::string::npos)
      << no_id.status().message();
  auto wrong_id = load_curve(kTwinDir + "/drained_400kPa.csv", "TMD1");
  ASSERT_FALSE(wrong_id.ok());
  EXPECT_NE(wrong_id.status().message().find("holds one curve, 'drained_400kPa'"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Malformed files, written to a temporary folder

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("grainfit_curves_") + info->test_suite_name() + "_" + info->name();
    for (char& ch : name)
      if (ch == '/') ch = '_';
    dir_ = fs::temp_directory_path() / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  fs::path dir_;
};

struct BadCsv {
  const char* name;
  const char* text;
  std::vector<std::string> expected;  // substrings of the message, after "<path>: "
};

void PrintTo(const BadCsv& c, std::ostream* os) { *os << c.name; }

class MalformedCsv : public TempDir, public ::testing::WithParamInterface<BadCsv> {};

TEST_P(MalformedCsv, IsRejectedWithWhereAndWhy) {
  const BadCsv& c = GetParam();
  const std::string path = write("curve.csv", c.text);
  auto r = load_curve_csv(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  const std::string& m = r.status().message();
  EXPECT_TRUE(m.starts_with(path + ": ")) << m;
  for (const auto& part : c.expected) EXPECT_NE(m.find(part), std::string::npos) << m;
}

// Line 1 is the metadata, line 2 the header, data from line 3.
const BadCsv kBadCsvs[] = {
    {"non_monotonic_strain", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.2,10,0.1\n0.1,12,0.2\n0.3,13,0.3\n",
     {"line 5, column 1 (eps_a_pct): 0.1 is not greater than 0.2 on line 4; axial strain must increase strictly"}},
    {"repeated_strain", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.2,10,0.1\n0.2,12,0.2\n",
     {"line 5, column 1 (eps_a_pct): 0.2 is not greater than 0.2 on line 4"}},
    {"nan_field", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,nan,0.1\n0.2,12,0.2\n",
     {"line 4, column 2 (q_kPa): 'nan' is not a finite number"}},
    {"inf_field", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,inf\n0.2,12,0.2\n",
     {"line 4, column 3 (eps_v_pct): 'inf' is not a finite number"}},
    {"overflowing_field", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1e400,0\n0.2,12,0.2\n",
     {"line 4, column 2 (q_kPa): '1e400' is out of the range of a double"}},
    {"empty_field", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,,0.1\n0.2,12,0.2\n",
     {"line 4, column 2 (q_kPa): empty value; expected a finite number"}},
    {"text_field", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1.5x,0.1\n0.2,12,0.2\n",
     {"line 4, column 2 (q_kPa): '1.5x' is not a number"}},
    {"missing_q_column", "# Pc_kPa: 100\neps_a_pct,eps_v_pct\n0,0\n0.1,0.1\n0.2,0.2\n",
     {"line 2: the header has no 'q_kPa' column; required: eps_a_pct, q_kPa, and eps_v_pct (drained) or p_kPa"}},
    {"missing_strain_column", "# Pc_kPa: 100\nq_kPa,eps_v_pct\n0,0\n1,0.1\n2,0.2\n",
     {"line 2: the header has no 'eps_a_pct' column"}},
    {"neither_eps_v_nor_p", "# Pc_kPa: 100\neps_a_pct,q_kPa\n0,0\n0.1,1\n0.2,2\n",
     {"line 2: the header has neither 'eps_v_pct' (drained tests) nor 'p_kPa' (undrained tests)"}},
    {"unit_missing_from_column", "# Pc_kPa: 100\neps_a,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"line 2, column 1: unknown column 'eps_a'; did you mean 'eps_a_pct'? Column names carry their unit; allowed: "
      "eps_a_pct (axial strain, %), q_kPa (deviator stress, kPa), eps_v_pct (volumetric strain, %, contraction "
      "positive; drained tests), p_kPa (mean effective stress, kPa; undrained tests)"}},
    {"other_unit_column", "# Pc_kPa: 100\neps_a_pct,q_MPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"line 2, column 2: unknown column 'q_MPa'; did you mean 'q_kPa'?"}},
    {"bracket_unit_column", "# Pc_kPa: 100\neps_a[%],q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"unknown column 'eps_a[%]'; did you mean 'eps_a_pct'?"}},
    {"unknown_column", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,temperature_C\n0,0,0,20\n0.1,1,0.1,20\n0.2,2,0.2,20\n",
     {"line 2, column 4: unknown column 'temperature_C'. Column names carry their unit; allowed: eps_a_pct"}},
    {"duplicate_column", "# Pc_kPa: 100\neps_a_pct,q_kPa,q_kPa,eps_v_pct\n0,0,0,0\n",
     {"line 2, column 3: column 'q_kPa' appears twice"}},
    {"empty_column_name", "# Pc_kPa: 100\neps_a_pct,,eps_v_pct\n0,0,0\n", {"line 2, column 2: empty column name"}},
    {"too_few_points", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n",
     {"the curve has 2 points; a curve needs at least 3"}},
    {"header_only", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n", {"the curve has 0 points"}},
    {"ragged_short_line", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1\n0.2,2,0.2\n",
     {"line 4: 2 fields, but the header (line 2) has 3 columns"}},
    {"ragged_long_line", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1,7\n0.2,2,0.2\n",
     {"line 4: 4 fields, but the header (line 2) has 3 columns"}},
    {"no_header", "# Pc_kPa: 100\n# test: drained\n", {"no header line"}},
    {"missing_Pc", "# test: drained triaxial compression\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"no 'Pc_kPa' in the '#' metadata lines; add the confining pressure, e.g. '# Pc_kPa: 200'"}},
    {"Pc_not_a_number", "# Pc_kPa: abc\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"line 1: metadata 'Pc_kPa': 'abc' is not a number"}},
    {"Pc_negative", "# n0: 0.4; Pc_kPa: -5\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"line 1: metadata 'Pc_kPa' = -5 is out of range; allowed: > 0"}},
    {"Pc_twice", "# Pc_kPa: 100\n# Pc_kPa: 200\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"line 2: metadata key 'Pc_kPa' appears again (first on line 1)"}},
    {"n0_out_of_range", "# Pc_kPa: 100; n0: 1.2\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0.1\n0.2,2,0.2\n",
     {"line 1: metadata 'n0' = 1.2 is out of range; allowed: (0, 1)"}},
    {"undrained_metadata_with_drained_columns",
     "# test: undrained triaxial compression; Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0.1,1,0\n0.2,2,0\n",
     {"line 1: metadata 'test' says undrained, but the header (line 2) has eps_v_pct"}},
    {"both_columns_without_test_kind", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,p_kPa\n0,0,0,100\n0.1,1,0,100\n0.2,2,0,100\n",
     {"cannot tell a drained from an undrained test"}},
    {"unterminated_quote", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,\"0,0\n", {"line 3: unterminated quoted field in column 2"}},
    // Issue 16: a European spreadsheet's separators are a separator problem, not unknown columns.
    {"semicolon_separators", "# Pc_kPa: 100\neps_a_pct;q_kPa;eps_v_pct\n0;0;0\n0,1;1;0,1\n0,2;2;0,2\n",
     {"line 2: the header 'eps_a_pct;q_kPa;eps_v_pct': columns are separated by ';'", "separates them with ','",
      "decimals with '.'"}},
    {"tab_separators", "# Pc_kPa: 100\neps_a_pct\tq_kPa\teps_v_pct\n0\t0\t0\n", {"line 2", "separated by tabs"}},
    {"semicolon_rows_under_comma_header", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0;0;0\n0.1;1;0.1\n0.2;2;0.2\n",
     {"line 3: columns are separated by ';'"}},
    {"decimal_commas", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct\n0,0,0\n0,5,12,3,0,1\n1,0,20,0,0,2\n",
     {"line 4: 6 fields, but the header (line 2) has 3 columns", "decimal commas (0,5), write them with '.'"}},
    {"value_in_unnamed_trailing_column", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,\n0,0,0,\n0.1,1,0.1,7\n0.2,2,0.2,\n",
     {"line 4, column 4: '7' is in a column without a name in the header (line 2)"}},
    {"porosity_as_percent", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,porosity\n0,0,0,44\n0.1,1,0.1,44\n0.2,2,0.2,44\n",
     {"line 3, column 4 (porosity): '44' is out of range; allowed: (0, 1)"}},
    {"empty_file", "", {"file is empty"}},
    {"blank_file", "\n  \n\r\n", {"file is empty"}},
};

INSTANTIATE_TEST_SUITE_P(Fixtures, MalformedCsv, ::testing::ValuesIn(kBadCsvs),
                         [](const auto& info) { return std::string(info.param.name); });

class CsvFiles : public TempDir {};

TEST_F(CsvFiles, Directory) {
  auto r = load_curve_csv(dir_.string());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_EQ(r.status().message(), dir_.string() + ": is a directory; expected a curve file");
}

TEST_F(CsvFiles, MissingFile) {
  auto r = load_curve_csv((dir_ / "none.csv").string());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_NE(r.status().message().find("no such file"), std::string::npos);
}

TEST_F(CsvFiles, WindowsLineEndsBomBlankLinesAndMetadata) {
  const std::string path = write("lab.csv",
                                 "\xEF\xBB\xBF# test: undrained triaxial compression; Pc_kPa: 150 (cell pressure)\r\n"
                                 "# e0: 0.8; test_id: U150\r\n"
                                 "# source: Doe, J. (2020); Sand tests: part 1. doi:10.0/abc; CC-BY-4.0\r\n"
                                 "# a free comment\r\n"
                                 "\r\n"
                                 "eps_a_pct, q_kPa ,p_kPa\r\n"
                                 "0,0,150\r\n"
                                 "\r\n"
                                 "0.5,+40,140\r\n"
                                 "1.0,55.5,120\r\n");
  auto r = load_curve_csv(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Curve& c = r.value();
  EXPECT_EQ(c.kind, "undrained");
  EXPECT_EQ(c.test_id, "U150");
  EXPECT_DOUBLE_EQ(c.Pc_kPa, 150);
  EXPECT_DOUBLE_EQ(c.e0.value(), 0.8);
  EXPECT_NEAR(c.n0.value(), 0.8 / 1.8, 1e-12);
  EXPECT_EQ(c.source, "Doe, J. (2020); Sand tests: part 1. doi:10.0/abc; CC-BY-4.0");
  EXPECT_EQ(c.metadata.at("comment"), "a free comment");
  EXPECT_EQ(c.eps_a_pct, (std::vector<double>{0, 0.5, 1.0}));
  EXPECT_EQ(c.q_kPa, (std::vector<double>{0, 40, 55.5}));
  EXPECT_EQ(c.p_kPa, (std::vector<double>{150, 140, 120}));
}

TEST_F(CsvFiles, SpreadsheetExportWithTrailingEmptyColumns) {
  // Every line ends with a comma (one or two empty columns), as spreadsheets export them.
  const std::string path = write("sheet.csv",
                                 "# test: drained; Pc_kPa: 100,,\r\neps_a_pct,q_kPa,eps_v_pct,,\r\n0,0,0,,\r\n"
                                 "0.1,3,0.01,,\r\n0.2,6,0.02,,\r\n");
  auto r = load_curve_csv(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().eps_a_pct, (std::vector<double>{0, 0.1, 0.2}));
  EXPECT_EQ(r.value().eps_v_pct, (std::vector<double>{0, 0.01, 0.02}));
  // Lines that leave out the trailing commas read alike.
  const std::string short_lines = write("short.csv", "# Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,\n0,0,0\n0.1,3,0.01,\n0.2,6,0.02\n");
  auto s = load_curve_csv(short_lines);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s.value().q_kPa, (std::vector<double>{0, 3, 6}));
}

TEST_F(CsvFiles, DemCurvesCsvIsACalibrationCurve) {
  // What `dem run` writes (core/io/scene/run_outputs.cpp): both eps_v_pct and p_kPa, a porosity
  // column, summary metadata, logarithmic strains.
  const std::string dem = "# test: drained; Pc_kPa: 80; n0: 0.4312; source: grainfit dem run\n"
                          "# phi_peak_deg: 31.2; phi_residual_deg: 27.5; max_contraction_pct: 0.4; dilatancy_end: 0.01\n"
                          "# strain: log (axial and volumetric strains are logarithmic: eps_a = -ln(H/H0), eps_v = -ln(V/V0))\n"
                          "eps_a_pct,q_kPa,eps_v_pct,p_kPa,porosity\n"
                          "0,0.5,0,80.1,0.4312\n1,60,0.45,100.1,0.4290\n2,85,0.71,108.4,0.4275\n";
  auto r = load_curve(write("curves.csv", dem));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().kind, "drained");
  EXPECT_EQ(r.value().strain_measure, StrainMeasure::kLog);
  EXPECT_DOUBLE_EQ(r.value().n0.value(), 0.4312);
  EXPECT_EQ(r.value().source, "grainfit dem run");
  // Without n0 in the metadata, the porosity at the start of the path gives it.
  std::string no_n0 = dem;
  no_n0.replace(no_n0.find("; n0: 0.4312"), 12, "");
  auto n = load_curve(write("curves_no_n0.csv", no_n0));
  ASSERT_TRUE(n.ok()) << n.status().message();
  EXPECT_DOUBLE_EQ(n.value().n0.value(), 0.4312);
}

TEST_F(CsvFiles, BothColumnsWithTestKind) {
  const std::string path = write("both.csv",
                                 "# test: drained; Pc_kPa: 100\neps_a_pct,q_kPa,eps_v_pct,p_kPa\n0,0,0,100\n"
                                 "0.1,3,0.01,101\n0.2,6,0.02,102\n");
  auto r = load_curve_csv(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().kind, "drained");
  EXPECT_EQ(r.value().eps_v_pct.size(), 3u);
  EXPECT_EQ(r.value().p_kPa.size(), 3u);
}

// ---------------------------------------------------------------------------------------------
// STDB fixtures: a small valid file, then one defect at a time.

const std::string kStdb =
    "# fixture of the Sand Triaxial Test Database format, doi:10.0/fixture\n"  // 1
    "# ===== [1] FILE_INFO =====\n"                                            // 2
    "key,value\n"                                                              // 3
    "material_name,Test sand\n"                                                // 4
    "license,CC-BY-4.0\n"                                                      // 5
    "compiled_by,\"Someone, Somewhere\"\n"                                     // 6
    "\n"                                                                       // 7
    "# ===== [2] SOURCES =====\n"                                              // 8
    "source_id,role,citation,doi_or_url,type\n"                                // 9
    "S1,data source,\"Author, A. (2020). A \"\"quoted\"\" title, with commas.\",https://doi.org/10.0/x,journal\n"  // 10
    "\n"                                                                       // 11
    "# ===== [3] INDEX_PROPERTIES =====\n"                                     // 12
    "property,symbol,value,unit\n"                                             // 13
    "median grain size,d50,0.2,mm\n"                                           // 14
    "maximum void ratio,e_max,,-\n"                                            // 15
    "\n"                                                                       // 16
    "# ===== [4] PARTICLE_SIZE_DISTRIBUTION =====\n"                           // 17
    "sieving_id,label,grain_diameter[mm],finer_by_weight[%]\n"                 // 18
    "1,,0.1,10\n"                                                              // 19
    "1,,0.2,60\n"                                                              // 20
    "1,,0.4,100\n"                                                             // 21
    "2,,0.05,0\n"                                                              // 22
    "\n"                                                                       // 23
    "# ===== [5] TEST_PROGRAMME =====\n"                                       // 24
    "test_id,drainage,sigma_r0[kPa],sigma_v0[kPa],e_0[-],Dr_0[%],n_points,source_id,notes\n"  // 25
    "T1,drained,100,100,0.8,50,4,S1,\n"                                        // 26
    "T2,undrained,200,200,0.7,60,3,S1,\"note, with comma\"\n"                  // 27
    "T3,drained,300,300,0.75,55,3,S1,\n"                                       // 28
    "\n"                                                                       // 29
    "# ===== [6] TEST_DATA =====\n"                                            // 30
    "test_id,eps_a[%],eps_v[%],sigma_r[kPa],sigma_v[kPa]\n"                    // 31
    "T1,0,0,100,100\n"                                                         // 32
    "T1,1,0.5,100,200\n"                                                       // 33
    "T1,2,0.8,100,250\n"                                                       // 34
    "T1,3,0.9,100,260\n"                                                       // 35
    "T2,0,,200,200\n"                                                          // 36
    "T2,1,,150,250\n"                                                          // 37
    "T2,2,,100,220\n";                                                         // 38

std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

class StdbFiles : public TempDir {};

TEST_F(StdbFiles, ValidFixture) {
  const std::string path = write("sand.csv", kStdb);
  EXPECT_TRUE(is_stdb_file(path));
  auto m = load_stdb(path);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(m.value().name, "Test sand");
  EXPECT_EQ(m.value().info.at("compiled_by"), "Someone, Somewhere");
  EXPECT_EQ(m.value().sources.at(0).citation, "Author, A. (2020). A \"quoted\" title, with commas.");
  EXPECT_DOUBLE_EQ(m.value().index("d50").value(), 0.2);
  EXPECT_FALSE(m.value().index("e_max").has_value());  // empty cell: not available
  EXPECT_EQ(m.value().psd.size(), 3u);                 // the first sieving only
  EXPECT_EQ(m.value().find_test("T2")->notes, "note, with comma");

  auto t1 = load_stdb_test(path, "T1");
  ASSERT_TRUE(t1.ok()) << t1.status().message();
  EXPECT_EQ(t1.value().q_kPa, (std::vector<double>{0, 100, 150, 160}));
  EXPECT_EQ(t1.value().eps_v_pct, (std::vector<double>{0, 0.5, 0.8, 0.9}));
  EXPECT_NE(t1.value().source.find("Author, A. (2020)"), std::string::npos);
  EXPECT_NE(t1.value().source.find("doi:10.0/fixture"), std::string::npos);

  auto t2 = load_stdb_test(path, "T2");  // undrained: p from the effective stresses, no eps_v
  ASSERT_TRUE(t2.ok()) << t2.status().message();
  EXPECT_EQ(t2.value().kind, "undrained");
  EXPECT_TRUE(t2.value().eps_v_pct.empty());
  EXPECT_EQ(t2.value().q_kPa, (std::vector<double>{0, 100, 120}));
  EXPECT_DOUBLE_EQ(t2.value().p_kPa[1], (250 + 2 * 150) / 3.0);
}

struct BadStdb {
  const char* name;
  std::string text;
  const char* test_id;
  std::vector<std::string> expected;
};

TEST_F(StdbFiles, MalformedFixtures) {
  const BadStdb cases[] = {
      {"unknown test", kStdb, "T9", {": no test 'T9'; tests with data in this file: T1, T2 (TEST_PROGRAMME lists 3"}},
      {"test without data", kStdb, "T3", {"test 'T3' (TEST_PROGRAMME, line 28) has no rows in TEST_DATA"}},
      {"non-monotonic strain", with(kStdb, "T1,2,0.8,100,250", "T1,0.5,0.8,100,250"), "T1",
       {"line 34, column 2 (eps_a[%]): 0.5 is not greater than 1 on line 33; axial strain must increase strictly"}},
      {"non-finite stress", with(kStdb, "T1,2,0.8,100,250", "T1,2,0.8,100,NaN"), "T1",
       {"line 34, column 5 (sigma_v[kPa]): 'NaN' is not a finite number"}},
      {"missing drained eps_v", with(kStdb, "T1,2,0.8,100,250", "T1,2,,100,250"), "T1",
       {"line 34, column 3 (eps_v[%]): empty value; expected a finite number"}},
      {"point count differs", with(kStdb, "T1,3,0.9,100,260\n", ""), "T1",
       {"test 'T1' has 3 rows in TEST_DATA, but TEST_PROGRAMME (line 26) announces 4 points"}},
      {"ragged data row", with(kStdb, "T1,1,0.5,100,200", "T1,1,0.5,100"), "T1",
       {"line 33: 4 fields, but the header of section TEST_DATA (line 31) has 5 columns"}},
      {"missing section", kStdb.substr(0, kStdb.find("# ===== [6]")), "T1", {"no section TEST_DATA"}},
      {"missing column", with(kStdb, "sigma_v[kPa]", "sigma_1[kPa]"), "T1",
       {"line 31: section TEST_DATA has no column 'sigma_v[kPa]'; its columns: test_id, eps_a[%], eps_v[%]"}},
      {"data of an unlisted test", with(kStdb, "T2,2,,100,220", "T7,2,,100,220"), "T1",
       {"line 38, column 1 (test_id): test 'T7' is not listed in TEST_PROGRAMME"}},
      {"duplicate programme row", with(kStdb, "T3,drained", "T1,drained"), "T1",
       {"line 28: test_id 'T1' appears again (first on line 26)"}},
      {"unsupported drainage", with(kStdb, "T1,drained", "T1,partially drained"), "T1",
       {"line 26: test 'T1' has drainage 'partially drained'; supported: drained, undrained"}},
      {"no confining pressure", with(kStdb, "T1,drained,100,", "T1,drained,,"), "T1",
       {"line 26: test 'T1' has no positive sigma_r0[kPa]"}},
      {"bad programme number", with(kStdb, "T1,drained,100,100,0.8", "T1,drained,100,100,0.8.1"), "T1",
       {"line 26, column 5 (e_0[-]): '0.8.1' is not a number"}},
      {"unterminated quote", with(kStdb, "\"note, with comma\"", "\"note, with comma"), "T1",
       {"line 27: unterminated quoted field in column 9"}},
      {"decreasing PSD", with(kStdb, "1,,0.2,60", "1,,0.09,60"), "T1",
       {"line 20, column 3 (grain_diameter[mm]): 0.09 is not greater than the diameter on line 19"}},
      {"PSD above 100 %", with(kStdb, "1,,0.4,100", "1,,0.4,101"), "T1",
       {"line 21, column 4 (finer_by_weight[%]): 101 is out of range; allowed: [0, 100]"}},
      {"duplicate section", with(kStdb, "# ===== [3] INDEX_PROPERTIES", "# ===== [3] SOURCES"), "T1",
       {"line 12: section SOURCES appears again (first on line 8)"}},
      {"data before sections", "test_id,eps_a[%]\n" + kStdb, "T1", {"line 1: data before the first section line"}},
      {"too few points", with(with(kStdb, "T1,2,0.8,100,250\nT1,3,0.9,100,260\n", ""), ",4,S1,", ",2,S1,"), "T1",
       {"test 'T1' has 2 points; a curve needs at least 3"}},
      {"empty file", "", "T1", {"file is empty"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = write("bad.csv", c.text);
    auto r = load_stdb_test(path, c.test_id);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_TRUE(r.status().message().starts_with(path + ": ")) << r.status().message();
    for (const auto& part : c.expected) EXPECT_NE(r.status().message().find(part), std::string::npos) << r.status().message();
  }
}

TEST_F(StdbFiles, NotAnStdbFile) {
  const std::string path = write("plain.csv", "# just a comment\n");
  EXPECT_FALSE(is_stdb_file(path));
  auto r = load_stdb(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not a Sand Triaxial Test Database file"), std::string::npos);
}

TEST_F(StdbFiles, Directory) {
  for (auto r : {load_stdb_test(dir_.string(), "T1").status(), load_stdb(dir_.string()).status()}) {
    EXPECT_EQ(r.code(), ErrorCode::kIo);
    EXPECT_NE(r.message().find("is a directory"), std::string::npos) << r.message();
  }
}

// ---------------------------------------------------------------------------------------------
// Resampling on a common strain grid

TEST(Resample, LinearInsideNanOutside) {
  const std::vector<double> x = {0, 1, 3};
  const std::vector<double> y = {0, 10, 30};
  const auto out = resample(x, y, {-0.5, 0, 0.25, 1, 2, 3, 3.01, std::nan("")});
  ASSERT_EQ(out.size(), 8u);
  EXPECT_TRUE(std::isnan(out[0]));
  EXPECT_DOUBLE_EQ(out[1], 0);
  EXPECT_DOUBLE_EQ(out[2], 2.5);
  EXPECT_DOUBLE_EQ(out[3], 10);
  EXPECT_DOUBLE_EQ(out[4], 20);
  EXPECT_DOUBLE_EQ(out[5], 30);
  EXPECT_TRUE(std::isnan(out[6]));
  EXPECT_TRUE(std::isnan(out[7]));
}

TEST(Resample, DegenerateInputs) {
  EXPECT_TRUE(resample({}, {}, {}).empty());
  const auto empty = resample({}, {}, {0.0});
  EXPECT_TRUE(std::isnan(empty[0]));
  const auto mismatched = resample({0, 1}, {0}, {0.5});
  EXPECT_TRUE(std::isnan(mismatched[0]));
  const auto single = resample({2}, {7}, {2, 3});
  EXPECT_DOUBLE_EQ(single[0], 7);
  EXPECT_TRUE(std::isnan(single[1]));
}

TEST(Resample, ShippedCurveOnACommonGrid) {
  auto r = load_curve_csv(kTwinDir + "/drained_100kPa.csv");
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::vector<double> grid;
  for (int i = 0; i <= 30; ++i) grid.push_back(i);
  const auto q = resample(r.value().eps_a_pct, r.value().q_kPa, grid);
  EXPECT_DOUBLE_EQ(q[0], 0.0);
  for (int i = 1; i < 30; ++i) EXPECT_TRUE(std::isfinite(q[i])) << i;
  EXPECT_TRUE(std::isnan(q[30]));  // the test ends at 29.98 %: no extrapolation
}

}  // namespace
}  // namespace grainfit::calibrate
