// The Sand Triaxial Test Database reader: its "# ===== [k] NAME =====" sections, the material
// (StdbMaterial, load_stdb), one test as a Curve (load_stdb_test), and is_stdb_file.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "grainfit/calibrate/curves.hpp"
#include "text_table.hpp"

namespace grainfit::calibrate {

using namespace detail;

namespace {

namespace fs = std::filesystem;

std::string join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += separator;
    out += item;
  }
  return out;
}

struct Row {
  std::size_t line;
  std::vector<std::string> fields;
};

/// One "# ===== [k] NAME =====" section: a CSV header and its rows.
struct Section {
  std::string name;
  std::size_t line = 0;  // of the section marker
  std::vector<std::string> header;
  std::size_t header_line = 0;
  std::vector<Row> rows;

  std::optional<std::size_t> column(std::string_view n) const {
    const auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end()) return std::nullopt;
    return static_cast<std::size_t>(it - header.begin());
  }
};

struct StdbText {
  std::string file;
  std::vector<std::string> preamble;
  std::vector<Section> sections;

  const Section* find(std::string_view name) const {
    for (const auto& s : sections)
      if (s.name == name) return &s;
    return nullptr;
  }
};

constexpr std::string_view kSectionMarker = "# =====";

/// "# ===== [6] TEST_DATA (subset: TMD1-TMD5 only) =====" -> "TEST_DATA".
std::string section_name(std::string_view line) {
  std::string_view rest = line.substr(kSectionMarker.size());
  if (const auto bracket = rest.find(']'); bracket != std::string_view::npos) rest = rest.substr(bracket + 1);
  rest = trim(rest);
  const auto end = rest.find_first_of(" (=");
  return std::string(rest.substr(0, end));
}

Result<StdbText> parse_stdb_text(const std::string& path) {
  auto read = read_lines(path);
  if (!read.ok()) return read.status();
  StdbText text;
  text.file = path;
  std::vector<std::string> fields;
  std::string split_error;
  for (const Line& line : read.value()) {
    const std::string_view t = trim(line.text);
    if (t.empty()) continue;
    if (t.starts_with(kSectionMarker)) {
      const std::string name = section_name(t);
      if (name.empty()) return Status::Invalid(at_line(path, line.number) + ": section line without a name");
      if (const Section* before = text.find(name))
        return Status::Invalid(at_line(path, line.number) + ": section " + name + " appears again (first on line " +
                               std::to_string(before->line) + ")");
      text.sections.push_back({name, line.number, {}, 0, {}});
      continue;
    }
    if (t.front() == '#') {
      if (text.sections.empty()) text.preamble.emplace_back(trim(t.substr(1)));
      continue;  // comments inside sections carry no data
    }
    if (text.sections.empty())
      return Status::Invalid(at_line(path, line.number) +
                             ": data before the first section line ('# ===== [1] FILE_INFO =====')");
    if (!split_csv(line.text, fields, split_error))
      return Status::Invalid(at_line(path, line.number) + ": " + split_error);
    Section& section = text.sections.back();
    if (section.header.empty()) {
      section.header = fields;
      section.header_line = line.number;
    } else if (fields.size() != section.header.size()) {
      return Status::Invalid(at_line(path, line.number) + ": " + std::to_string(fields.size()) +
                             " fields, but the header of section " + section.name + " (line " +
                             std::to_string(section.header_line) + ") has " + std::to_string(section.header.size()) +
                             " columns");
    } else {
      section.rows.push_back({line.number, fields});
    }
  }
  if (text.sections.empty())
    return Status::Invalid(path +
                           ": no '# ===== [k] NAME =====' section lines; not a Sand Triaxial Test Database file");
  return text;
}

Result<const Section*> required_section(const StdbText& text, std::string_view name) {
  if (const Section* s = text.find(name)) return s;
  return Status::Invalid(text.file + ": no section " + std::string(name) + " (a line '# ===== [k] " +
                         std::string(name) + " =====' followed by its table)");
}

Result<std::size_t> required_column(const StdbText& text, const Section& section, std::string_view name) {
  if (const auto c = section.column(name)) return *c;
  return Status::Invalid(at_line(text.file, section.header_line ? section.header_line : section.line) + ": section " +
                         section.name + " has no column '" + std::string(name) + "'; its columns: " +
                         join(section.header, ", "));
}

/// The text of a cell, or "" when the column is absent.
std::string cell(const Section& section, const Row& row, std::string_view column) {
  const auto c = section.column(column);
  return c ? row.fields[*c] : std::string();
}

/// An optional number: an empty cell (or an absent column) is "not available".
Status optional_cell_number(const StdbText& text, const Section& section, const Row& row, std::string_view column,
                            std::optional<double>& out) {
  out.reset();
  const auto c = section.column(column);
  if (!c || trim(row.fields[*c]).empty()) return Status::Ok();
  double v = 0.0;
  if (const std::string problem = number_problem(row.fields[*c], v); !problem.empty())
    return Status::Invalid(at_cell(text.file, row.line, *c, column) + ": " + problem);
  out = v;
  return Status::Ok();
}

Status required_cell_number(const StdbText& text, const Section& section, const Row& row, std::size_t column,
                            double& out) {
  if (const std::string problem = number_problem(row.fields[column], out); !problem.empty())
    return Status::Invalid(at_cell(text.file, row.line, column, section.header[column]) + ": " + problem);
  return Status::Ok();
}

Status read_file_info(const StdbText& text, StdbMaterial& m) {
  auto section = required_section(text, "FILE_INFO");
  if (!section.ok()) return section.status();
  const Section& s = *section.value();
  auto key = required_column(text, s, "key");
  if (!key.ok()) return key.status();
  auto value = required_column(text, s, "value");
  if (!value.ok()) return value.status();
  for (const Row& row : s.rows) m.info[row.fields[key.value()]] = row.fields[value.value()];
  m.name = m.info.contains("material_name") ? m.info["material_name"] : "";
  m.license = m.info.contains("license") ? m.info["license"] : "";
  return Status::Ok();
}

void read_sources(const StdbText& text, StdbMaterial& m) {
  const Section* s = text.find("SOURCES");
  if (!s) return;
  for (const Row& row : s->rows)
    m.sources.push_back({cell(*s, row, "source_id"), cell(*s, row, "role"), cell(*s, row, "citation"),
                         cell(*s, row, "doi_or_url"), cell(*s, row, "type")});
}

void read_index_properties(const StdbText& text, StdbMaterial& m) {
  const Section* s = text.find("INDEX_PROPERTIES");
  if (!s) return;
  for (const Row& row : s->rows) {
    IndexProperty p{cell(*s, row, "property"), cell(*s, row, "value"), std::nullopt, cell(*s, row, "unit")};
    double v = 0.0;
    if (number_problem(p.text, v).empty()) p.value = v;  // a remark instead of a number is kept as text
    std::string symbol = cell(*s, row, "symbol");
    m.index_properties[symbol.empty() ? p.name : symbol] = std::move(p);
  }
}

Status read_psd(const StdbText& text, StdbMaterial& m) {
  const Section* s = text.find("PARTICLE_SIZE_DISTRIBUTION");
  if (!s || s->rows.empty()) return Status::Ok();
  auto d = required_column(text, *s, "grain_diameter[mm]");
  if (!d.ok()) return d.status();
  auto f = required_column(text, *s, "finer_by_weight[%]");
  if (!f.ok()) return f.status();
  // Several sievings of one material may be listed; the first describes it well enough to build
  // a sample, and mixing them would break the ordering checks below.
  const std::string first_sieving = cell(*s, s->rows.front(), "sieving_id");
  const Row* previous = nullptr;
  for (const Row& row : s->rows) {
    if (cell(*s, row, "sieving_id") != first_sieving) continue;
    GradationPoint p{};
    if (Status st = required_cell_number(text, *s, row, d.value(), p.diameter_mm); !st.ok()) return st;
    if (Status st = required_cell_number(text, *s, row, f.value(), p.finer_pct); !st.ok()) return st;
    const std::string where = at_cell(text.file, row.line, d.value(), "grain_diameter[mm]");
    if (!(p.diameter_mm > 0)) return Status::Invalid(where + ": " + row.fields[d.value()] + " must be > 0");
    if (!(p.finer_pct >= 0 && p.finer_pct <= 100))
      return Status::Invalid(at_cell(text.file, row.line, f.value(), "finer_by_weight[%]") + ": " +
                             row.fields[f.value()] + " is out of range; allowed: [0, 100]");
    if (previous && !(p.diameter_mm > m.psd.back().diameter_mm))
      return Status::Invalid(where + ": " + row.fields[d.value()] + " is not greater than the diameter on line " +
                             std::to_string(previous->line) + "; diameters must increase");
    if (previous && p.finer_pct < m.psd.back().finer_pct)
      return Status::Invalid(at_cell(text.file, row.line, f.value(), "finer_by_weight[%]") + ": " +
                             row.fields[f.value()] + " is less than the value on line " +
                             std::to_string(previous->line) + "; the percentage finer cannot decrease");
    m.psd.push_back(p);
    previous = &row;
  }
  return Status::Ok();
}

Status read_programme(const StdbText& text, StdbMaterial& m) {
  auto section = required_section(text, "TEST_PROGRAMME");
  if (!section.ok()) return section.status();
  const Section& s = *section.value();
  auto id = required_column(text, s, "test_id");
  if (!id.ok()) return id.status();
  if (auto drainage = required_column(text, s, "drainage"); !drainage.ok()) return drainage.status();
  for (const Row& row : s.rows) {
    StdbTest t;
    t.id = row.fields[id.value()];
    t.line = row.line;
    if (t.id.empty()) return Status::Invalid(at_cell(text.file, row.line, id.value(), "test_id") + ": empty test_id");
    if (const StdbTest* before = m.find_test(t.id))
      return Status::Invalid(at_line(text.file, row.line) + ": test_id '" + t.id + "' appears again (first on line " +
                             std::to_string(before->line) + ")");
    t.drainage = cell(s, row, "drainage");
    t.test_type = cell(s, row, "test_type");
    t.loading = cell(s, row, "loading");
    t.consolidation = cell(s, row, "consolidation");
    t.source_id = cell(s, row, "source_id");
    t.notes = cell(s, row, "notes");
    std::optional<double> n_points;
    for (auto [column, out] : {std::pair{"sigma_r0[kPa]", &t.sigma_r0_kPa}, std::pair{"sigma_v0[kPa]", &t.sigma_v0_kPa},
                               std::pair{"e_0[-]", &t.e0}, std::pair{"Dr_0[%]", &t.Dr0_pct},
                               std::pair{"n_points", &n_points}}) {
      if (Status st = optional_cell_number(text, s, row, column, *out); !st.ok()) return st;
    }
    if (n_points) {
      // The upper bound keeps the conversion to size_t defined (1e308 would be undefined behaviour).
      if (*n_points < 0 || *n_points != std::floor(*n_points) || *n_points > 1e9)
        return Status::Invalid(at_line(text.file, row.line) + ": n_points = " + cell(s, row, "n_points") +
                               " is not a count (a whole number from 0 to 1e9)");
      t.n_points = static_cast<std::size_t>(*n_points);
    }
    m.tests.push_back(std::move(t));
  }
  return Status::Ok();
}

Status count_test_data(const StdbText& text, StdbMaterial& m) {
  auto section = required_section(text, "TEST_DATA");
  if (!section.ok()) return section.status();
  auto id = required_column(text, *section.value(), "test_id");
  if (!id.ok()) return id.status();
  for (const Row& row : section.value()->rows) {
    const std::string& test_id = row.fields[id.value()];
    auto it = std::find_if(m.tests.begin(), m.tests.end(), [&](const StdbTest& t) { return t.id == test_id; });
    if (it == m.tests.end())
      return Status::Invalid(at_cell(text.file, row.line, id.value(), "test_id") + ": test '" + test_id +
                             "' is not listed in TEST_PROGRAMME");
    ++it->data_rows;
  }
  return Status::Ok();
}

Result<StdbMaterial> material_of(const StdbText& text) {
  StdbMaterial m;
  m.file = text.file;
  m.preamble = text.preamble;
  if (Status s = read_file_info(text, m); !s.ok()) return s;
  read_sources(text, m);
  read_index_properties(text, m);
  if (Status s = read_psd(text, m); !s.ok()) return s;
  if (Status s = read_programme(text, m); !s.ok()) return s;
  if (Status s = count_test_data(text, m); !s.ok()) return s;
  return m;
}

/// The first "doi:..." in the preamble: the database's own DOI in the files it ships.
std::string preamble_doi(const std::vector<std::string>& preamble) {
  for (const auto& line : preamble) {
    const auto at = line.find("doi:");
    if (at == std::string::npos) continue;
    const auto end = line.find_first_of(" ,;", at);
    return line.substr(at, end == std::string::npos ? std::string::npos : end - at);
  }
  return {};
}

}  // namespace

namespace detail {

std::string available_tests_text(const StdbMaterial& m) {
  const auto with_data = m.tests_with_data();
  std::string out =
      "tests with data in this file: " + (with_data.empty() ? std::string("none") : join(with_data, ", "));
  if (m.tests.size() > with_data.size())
    out += " (TEST_PROGRAMME lists " + std::to_string(m.tests.size()) +
           " tests; the others have no TEST_DATA rows here)";
  return out;
}

}  // namespace detail

std::optional<double> StdbMaterial::index(const std::string& symbol) const {
  const auto it = index_properties.find(symbol);
  return it == index_properties.end() ? std::nullopt : it->second.value;
}

const StdbTest* StdbMaterial::find_test(const std::string& id) const {
  for (const auto& t : tests)
    if (t.id == id) return &t;
  return nullptr;
}

std::vector<std::string> StdbMaterial::tests_with_data() const {
  std::vector<std::string> ids;
  for (const auto& t : tests)
    if (t.data_rows > 0) ids.push_back(t.id);
  return ids;
}

std::string StdbMaterial::citation(const StdbTest& test) const {
  std::string out;
  const StdbSource* source = nullptr;
  for (const auto& s : sources)
    if (s.id == test.source_id) source = &s;
  if (!source && !sources.empty()) source = &sources.front();
  if (source) out = source->citation + (source->doi_or_url.empty() ? "" : " " + source->doi_or_url);
  std::string via = "Sand Triaxial Test Database";
  if (const std::string doi = preamble_doi(preamble); !doi.empty()) via += ", " + doi;
  if (const auto it = info.find("compiled_by"); it != info.end() && !it->second.empty())
    via += ", compiled by " + it->second;
  out += (out.empty() ? "" : " Via: ") + via + ".";
  if (!license.empty()) out += " Licence: " + license + ".";
  return out;
}

Result<StdbMaterial> load_stdb(const std::string& path) {
  auto text = parse_stdb_text(path);
  if (!text.ok()) return text.status();
  return material_of(text.value());
}

Result<Curve> load_stdb_test(const std::string& path, const std::string& test_id) {
  auto parsed = parse_stdb_text(path);
  if (!parsed.ok()) return parsed.status();
  const StdbText& text = parsed.value();
  auto material = material_of(text);
  if (!material.ok()) return material.status();
  const StdbMaterial& m = material.value();

  const StdbTest* test = m.find_test(test_id);
  if (!test) return Status::Invalid(path + ": no test '" + test_id + "'; " + available_tests_text(m));
  if (test->data_rows == 0)
    return Status::Invalid(path + ": test '" + test_id + "' (TEST_PROGRAMME, line " + std::to_string(test->line) +
                           ") has no rows in TEST_DATA; " + available_tests_text(m));
  if (test->drainage != "drained" && test->drainage != "undrained")
    return Status::Invalid(at_line(path, test->line) + ": test '" + test_id + "' has drainage '" + test->drainage +
                           "'; supported: drained, undrained");
  if (!test->sigma_r0_kPa || !(*test->sigma_r0_kPa > 0))
    return Status::Invalid(at_line(path, test->line) + ": test '" + test_id +
                           "' has no positive sigma_r0[kPa], the confining pressure of the curve");
  if (*test->sigma_r0_kPa > kMaxPressure_kPa) {
    char value[32];
    std::snprintf(value, sizeof value, "%g", *test->sigma_r0_kPa);
    return Status::Invalid(at_line(path, test->line) + ": test '" + test_id + "' has sigma_r0[kPa] = " + value +
                           ", out of range; allowed: > 0 and <= 1e9");
  }

  Curve curve;
  curve.file = path;
  curve.test_id = test_id;
  curve.kind = test->drainage;
  curve.Pc_kPa = *test->sigma_r0_kPa;
  curve.e0 = test->e0;
  derive_e0_n0(curve);
  curve.source = m.citation(*test);
  // The database gives eps_a[%] and eps_v[%] without naming the measure; laboratory triaxial
  // practice reports conventional strains (dH/H0, dV/V0), see data/karlsruhe/README.md.
  curve.strain_measure = StrainMeasure::kEngineering;

  const Section& data = *text.find("TEST_DATA");
  std::size_t id_col = *data.column("test_id"), eps_a_col = 0, sr_col = 0, sv_col = 0;
  for (auto [name, out] : {std::pair{"eps_a[%]", &eps_a_col}, std::pair{"sigma_r[kPa]", &sr_col},
                           std::pair{"sigma_v[kPa]", &sv_col}}) {
    auto c = required_column(text, data, name);
    if (!c.ok()) return c.status();
    *out = c.value();
  }
  const auto eps_v_col = data.column("eps_v[%]");
  if (curve.drained() && !eps_v_col) return required_column(text, data, "eps_v[%]").status();

  std::vector<std::size_t> lines;
  std::vector<std::string> strain_texts;
  bool eps_v_complete = eps_v_col.has_value();
  for (const Row& row : data.rows) {
    if (row.fields[id_col] != test_id) continue;
    double eps_a = 0.0, sr = 0.0, sv = 0.0;
    for (auto [column, out] : {std::pair{eps_a_col, &eps_a}, std::pair{sr_col, &sr}, std::pair{sv_col, &sv}}) {
      if (Status s = required_cell_number(text, data, row, column, *out); !s.ok()) return s;
    }
    if (eps_v_col) {
      // Volumetric strain is what a drained curve is fitted on; an undrained one may lack it.
      if (curve.drained() || !trim(row.fields[*eps_v_col]).empty()) {
        double eps_v = 0.0;
        if (Status s = required_cell_number(text, data, row, *eps_v_col, eps_v); !s.ok()) return s;
        curve.eps_v_pct.push_back(eps_v);
      } else {
        eps_v_complete = false;
      }
    }
    curve.eps_a_pct.push_back(eps_a);
    curve.q_kPa.push_back(sv - sr);
    curve.p_kPa.push_back((sv + 2.0 * sr) / 3.0);
    curve.sigma3_kPa.push_back(sr);  // the measured cell stress, which drifts a little from sigma_r0
    lines.push_back(row.line);
    strain_texts.push_back(row.fields[eps_a_col]);
  }
  if (!eps_v_complete) curve.eps_v_pct.clear();
  if (test->n_points && *test->n_points != curve.size())
    return Status::Invalid(path + ": test '" + test_id + "' has " + std::to_string(curve.size()) +
                           " rows in TEST_DATA, but TEST_PROGRAMME (line " + std::to_string(test->line) +
                           ") announces " +
                           std::to_string(*test->n_points) + " points");
  if (Status s = check_enough_points(path, curve.size(), "test '" + test_id + "'"); !s.ok()) return s;
  if (Status s = check_strictly_increasing(path, curve.eps_a_pct, lines, eps_a_col, "eps_a[%]", strain_texts); !s.ok())
    return s;

  // Everything the programme says about the test, under its own column names, and the material.
  const Section& programme = *text.find("TEST_PROGRAMME");
  for (const Row& row : programme.rows) {
    if (row.line != test->line) continue;
    for (std::size_t j = 0; j < programme.header.size(); ++j)
      if (!row.fields[j].empty()) curve.metadata[programme.header[j]] = row.fields[j];
  }
  curve.metadata["format"] = "Sand Triaxial Test Database";
  if (!m.name.empty()) curve.metadata["material_name"] = m.name;
  if (!m.license.empty()) curve.metadata["license"] = m.license;
  if (!m.preamble.empty()) curve.metadata["provenance"] = join(m.preamble, " ");
  return curve;
}

bool is_stdb_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  // The FILE_INFO section opens the file after a few comment lines; a grainfit CSV never has
  // a section line, so looking at the top is enough.
  for (int i = 0; i < 64 && std::getline(in, line); ++i)
    if (trim(line).starts_with(kSectionMarker)) return true;
  return false;
}

}  // namespace grainfit::calibrate
