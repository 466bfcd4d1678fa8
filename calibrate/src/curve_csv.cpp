// The grainfit CSV reader (load_curve_csv): '#' metadata lines, a header of known columns with a
// "did you mean" for the others, and one line of numbers per point.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "grainfit/calibrate/curves.hpp"
#include "text_table.hpp"

namespace grainfit::calibrate {

using namespace detail;

namespace {

namespace fs = std::filesystem;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool is_identifier(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

/// "0.4547 (porosity after preparation)" -> 0.4547: a number, then nothing or a remark.
std::string leading_number_problem(std::string_view text, double& out) {
  text = trim(text);
  const auto end = text.find_first_of(" \t(");
  return number_problem(text.substr(0, end), out);
}

struct ColumnSpec {
  const char* name;
  const char* meaning;
};

constexpr ColumnSpec kCsvColumns[] = {
    {"eps_a_pct", "axial strain, %"},
    {"q_kPa", "deviator stress, kPa"},
    {"eps_v_pct", "volumetric strain, %, contraction positive; drained tests"},
    {"p_kPa", "mean effective stress, kPa; undrained tests"},
    {"sigma3_kPa", "measured radial stress, kPa; optional"},
    {"porosity", "porosity, -; optional, as in dem's curves.csv: checked, its first value gives n0 if the metadata has none"},
};

/// The hint for a header or line that a spreadsheet in a European locale wrote: ';' between
/// columns (or tabs), ',' as the decimal mark.
std::string separator_hint(char found) {
  const std::string what = found == '\t' ? "tabs" : std::string("'") + found + "'";
  return "columns are separated by " + what + "; a grainfit CSV separates them with ',' and writes decimals with "
         "'.' (a spreadsheet set to a European locale writes ';' and decimal commas: export as CSV with ',' and '.')";
}

/// The separator a single-field line is split by instead of ',' (';' or a tab), or 0.
char other_separator(const std::vector<std::string>& fields) {
  for (const std::string& f : fields)
    for (const char c : {';', '\t'})
      if (f.find(c) != std::string::npos) return c;
  return 0;
}

std::string allowed_columns_text() {
  std::string out;
  for (const auto& c : kCsvColumns) out += std::string(out.empty() ? "" : ", ") + c.name + " (" + c.meaning + ")";
  return out;
}

/// The allowed column a misspelt or unit-less name most likely means ("eps_a" -> "eps_a_pct",
/// "Q_KPA" -> "q_kPa", "q [kPa]" -> "q_kPa"), or "".
std::string suggest_column(std::string_view name) {
  const std::string n = lower(name);
  for (const auto& c : kCsvColumns) {
    const std::string allowed = lower(c.name);
    const std::string base = allowed.substr(0, allowed.rfind('_'));  // the name without its unit
    if (n == allowed || n == base) return c.name;
    for (const char next : {'_', '[', '(', ' '})
      if (n.starts_with(base + next)) return c.name;
  }
  return {};
}

struct MetadataEntry {
  std::string value;
  std::size_t line;
};
using Metadata = std::map<std::string, MetadataEntry>;

/// One '#' line: "key: value" pairs separated by ';'. A piece without a key of its own continues
/// the previous key of the line; a line without any key is kept under 'comment'. 'source' takes
/// the rest of the line, since citations hold ';' and ':'.
Status parse_metadata_line(const std::string& file, const Line& line, Metadata& metadata) {
  std::string_view body = trim(trim(line.text).substr(1));  // after the '#'
  // A spreadsheet export ends the line with the commas of its empty cells ("# Pc_kPa: 100,,").
  while (!body.empty() && body.back() == ',') body = trim(body.substr(0, body.size() - 1));
  std::vector<std::string_view> pieces;
  std::size_t pos = 0;
  while (pos <= body.size()) {
    if (trim(body.substr(pos)).starts_with("source:")) {
      pieces.push_back(body.substr(pos));
      break;
    }
    const std::size_t semi = body.find(';', pos);
    pieces.push_back(body.substr(pos, semi == std::string_view::npos ? std::string_view::npos : semi - pos));
    if (semi == std::string_view::npos) break;
    pos = semi + 1;
  }
  std::string last_key;
  for (std::string_view raw : pieces) {
    const std::string_view piece = trim(raw);
    if (piece.empty()) continue;
    const std::size_t colon = piece.find(':');
    const std::string_view key = colon == std::string_view::npos ? std::string_view{} : trim(piece.substr(0, colon));
    if (is_identifier(key)) {
      const std::string k(key), value(trim(piece.substr(colon + 1)));
      if (const auto it = metadata.find(k); it != metadata.end()) {
        if (k != "source")
          return Status::Invalid(at_line(file, line.number) + ": metadata key '" + k +
                                 "' appears again (first on line " + std::to_string(it->second.line) + ")");
        it->second.value += " " + value;  // a citation continued on another line
      } else {
        metadata[k] = {value, line.number};
      }
      last_key = k;
    } else {
      const std::string key_for_text = last_key.empty() ? "comment" : last_key;
      auto& entry = metadata.try_emplace(key_for_text, MetadataEntry{"", line.number}).first->second;
      entry.value += (entry.value.empty() ? "" : "; ") + std::string(piece);
    }
  }
  return Status::Ok();
}

/// A numeric metadata entry: absent -> nullopt; present -> a number that `in_range` accepts.
Status metadata_number(const std::string& file, const Metadata& metadata, const std::string& key,
                       bool (*in_range)(double), const char* allowed, std::optional<double>& out) {
  const auto it = metadata.find(key);
  if (it == metadata.end()) return Status::Ok();
  double v = 0.0;
  const std::string problem = leading_number_problem(it->second.value, v);
  const std::string where = at_line(file, it->second.line) + ": metadata '" + key + "'";
  if (!problem.empty()) return Status::Invalid(where + ": " + problem);
  if (!in_range(v))
    return Status::Invalid(where + " = " + it->second.value + " is out of range; allowed: " + allowed);
  out = v;
  return Status::Ok();
}

/// The metadata 'strain' ("log (axial and volumetric strains are logarithmic ...)"): its first
/// word names the measure, the rest is a remark for the reader. Absent -> engineering, the
/// laboratory convention.
Status strain_measure(const std::string& file, const Metadata& metadata, StrainMeasure& out) {
  const auto it = metadata.find("strain");
  if (it == metadata.end()) return Status::Ok();
  const std::string_view text = trim(it->second.value);
  const std::string word = lower(text.substr(0, text.find_first_of(" \t(")));
  if (word == "log") {
    out = StrainMeasure::kLog;
  } else if (word == "engineering" || word == "conventional") {
    out = StrainMeasure::kEngineering;
  } else {
    return Status::Invalid(at_line(file, it->second.line) + ": metadata 'strain' = '" + word +
                           "' is not a strain measure; allowed: log (eps = -ln(H/H0)), engineering or conventional "
                           "(eps = dH/H0, the laboratory default)");
  }
  return Status::Ok();
}

/// A column of numbers with the line each value came from, for messages about order.
/// 'drained' or 'undrained' from the columns, checked against the metadata 'test' if it says.
Result<std::string> curve_kind(const std::string& file, std::size_t header_line, bool has_eps_v, bool has_p,
                               const Metadata& metadata) {
  std::string said;
  std::size_t said_line = 0;
  if (const auto it = metadata.find("test"); it != metadata.end()) {
    const std::string t = lower(it->second.value);
    if (t.find("undrained") != std::string::npos) {
      said = "undrained";
    } else if (t.find("drained") != std::string::npos) {
      said = "drained";
    }
    said_line = it->second.line;
  }
  std::string kind = has_eps_v && has_p ? said : has_eps_v ? "drained" : "undrained";
  if (kind.empty())
    return Status::Invalid(at_line(file, header_line) +
                           ": the curve has both eps_v_pct and p_kPa, so it cannot tell a drained from an undrained "
                           "test; say which in a metadata line, e.g. '# test: drained triaxial compression'");
  if (!said.empty() && said != kind)
    return Status::Invalid(at_line(file, said_line) + ": metadata 'test' says " + said + ", but the header (line " +
                           std::to_string(header_line) + ") has " + (has_eps_v ? "eps_v_pct" : "p_kPa") +
                           ", the column of " + kind + " tests (an undrained curve needs p_kPa, a drained one "
                           "eps_v_pct)");
  return kind;
}

}  // namespace

Result<Curve> load_curve_csv(const std::string& path) {
  auto read = read_lines(path);
  if (!read.ok()) return read.status();
  const std::vector<Line>& lines = read.value();

  Curve curve;
  curve.file = path;
  Metadata metadata;
  const Line* header = nullptr;
  std::vector<const Line*> data;
  for (const Line& line : lines) {
    const std::string_view t = trim(line.text);
    if (t.empty()) continue;
    if (t.front() == '#') {
      if (Status s = parse_metadata_line(path, line, metadata); !s.ok()) return s;
    } else if (!header) {
      header = &line;
    } else {
      data.push_back(&line);
    }
  }
  if (!header)
    return Status::Invalid(path + ": no header line; after the '#' metadata lines, expected column names such as "
                                  "'eps_a_pct,q_kPa,eps_v_pct'");

  // --- header ---
  std::vector<std::string> names;
  std::string split_error;
  if (!split_csv(header->text, names, split_error))
    return Status::Invalid(at_line(path, header->number) + ": " + split_error);
  if (const char sep = other_separator(names))
    return Status::Invalid(at_line(path, header->number) + ": the header '" + std::string(trim(header->text)) + "': " +
                           separator_hint(sep));
  // A spreadsheet export may end every line with a comma: trailing columns without a name are
  // empty columns, accepted as long as every line leaves them empty.
  const std::size_t header_fields = names.size();
  while (names.size() > 1 && names.back().empty()) names.pop_back();
  std::set<std::string> seen;
  for (std::size_t j = 0; j < names.size(); ++j) {
    const std::string& name = names[j];
    const std::string where = at_line(path, header->number) + ", column " + std::to_string(j + 1);
    if (name.empty()) return Status::Invalid(where + ": empty column name; allowed: " + allowed_columns_text());
    const bool known = std::any_of(std::begin(kCsvColumns), std::end(kCsvColumns),
                                   [&](const ColumnSpec& c) { return name == c.name; });
    if (!known) {
      std::string message = where + ": unknown column '" + name + "'";
      const std::string guess = suggest_column(name);
      message += guess.empty() ? "." : "; did you mean '" + guess + "'?";
      message += " Column names carry their unit; allowed: " + allowed_columns_text();
      return Status::Invalid(message);
    }
    if (!seen.insert(name).second) return Status::Invalid(where + ": column '" + name + "' appears twice");
  }
  const auto has = [&](const char* name) { return seen.contains(name); };
  for (const char* required : {"eps_a_pct", "q_kPa"}) {
    if (!has(required))
      return Status::Invalid(at_line(path, header->number) + ": the header has no '" + required +
                             "' column; required: eps_a_pct, q_kPa, and eps_v_pct (drained) or p_kPa (undrained)");
  }
  if (!has("eps_v_pct") && !has("p_kPa"))
    return Status::Invalid(at_line(path, header->number) +
                           ": the header has neither 'eps_v_pct' (drained tests) nor 'p_kPa' (undrained tests); one "
                           "of them is required");
  auto kind = curve_kind(path, header->number, has("eps_v_pct"), has("p_kPa"), metadata);
  if (!kind.ok()) return kind.status();
  curve.kind = kind.value();

  // --- data ---
  std::vector<std::vector<double>> columns(names.size());
  std::vector<std::string> strain_texts;
  std::vector<std::size_t> data_lines;
  const std::size_t strain_column =
      static_cast<std::size_t>(std::find(names.begin(), names.end(), "eps_a_pct") - names.begin());
  std::vector<std::string> fields;
  for (const Line* line : data) {
    if (!split_csv(line->text, fields, split_error))
      return Status::Invalid(at_line(path, line->number) + ": " + split_error);
    if (fields.size() == 1 && names.size() > 1)
      if (const char sep = other_separator(fields))
        return Status::Invalid(at_line(path, line->number) + ": " + separator_hint(sep));
    // The empty columns the header ends with (a spreadsheet's trailing commas) must be empty.
    if (fields.size() == header_fields && header_fields > names.size()) {
      for (std::size_t j = names.size(); j < header_fields; ++j)
        if (!fields[j].empty())
          return Status::Invalid(at_line(path, line->number) + ", column " + std::to_string(j + 1) + ": '" +
                                 fields[j] + "' is in a column without a name in the header (line " +
                                 std::to_string(header->number) + "); name the column or leave it empty");
      fields.resize(names.size());
    }
    if (fields.size() != names.size()) {
      std::string message = at_line(path, line->number) + ": " + std::to_string(fields.size()) +
                            (fields.size() == 1 ? " field" : " fields") + ", but the header (line " +
                            std::to_string(header->number) + ") has " + std::to_string(names.size()) + " columns";
      // "0,5,12,3,0,1" under three columns: decimal commas split every value in two.
      if (fields.size() > names.size())
        message += "; if the values use decimal commas (0,5), write them with '.' (0.5): ',' separates columns";
      return Status::Invalid(message);
    }
    for (std::size_t j = 0; j < names.size(); ++j) {
      double v = 0.0;
      if (const std::string problem = number_problem(fields[j], v); !problem.empty())
        return Status::Invalid(at_cell(path, line->number, j, names[j]) + ": " + problem);
      // The radial stress is the denominator side of sin(phi) = q / (q + 2 sigma3): a positive
      // pressure, bounded like Pc so that it stays finite in Pa.
      if (names[j] == "sigma3_kPa" && !(v > 0 && v <= kMaxPressure_kPa))
        return Status::Invalid(at_cell(path, line->number, j, names[j]) + ": '" + std::string(trim(fields[j])) +
                               "' is out of range; allowed: > 0 and <= 1e9");
      if (names[j] == "porosity" && !(v > 0 && v < 1))
        return Status::Invalid(at_cell(path, line->number, j, names[j]) + ": '" + std::string(trim(fields[j])) +
                               "' is out of range; allowed: (0, 1), a fraction");
      columns[j].push_back(v);
    }
    strain_texts.push_back(fields[strain_column]);
    data_lines.push_back(line->number);
  }
  if (Status s = check_enough_points(path, data_lines.size(), "the curve"); !s.ok()) return s;
  if (Status s = check_strictly_increasing(path, columns[strain_column], data_lines, strain_column, "eps_a_pct",
                                           strain_texts);
      !s.ok())
    return s;
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (names[j] == "eps_a_pct") curve.eps_a_pct = std::move(columns[j]);
    if (names[j] == "q_kPa") curve.q_kPa = std::move(columns[j]);
    if (names[j] == "eps_v_pct") curve.eps_v_pct = std::move(columns[j]);
    if (names[j] == "p_kPa") curve.p_kPa = std::move(columns[j]);
    if (names[j] == "sigma3_kPa") curve.sigma3_kPa = std::move(columns[j]);
  }
  std::optional<double> first_porosity;
  for (std::size_t j = 0; j < names.size(); ++j)
    if (names[j] == "porosity" && !columns[j].empty()) first_porosity = columns[j].front();

  // --- metadata ---
  std::optional<double> Pc;
  // The upper bound keeps Pc in Pa finite (1e308 kPa would overflow to inf in the DEM).
  if (Status s = metadata_number(path, metadata, "Pc_kPa", [](double v) { return v > 0 && v <= kMaxPressure_kPa; },
                                 "> 0 and <= 1e9", Pc);
      !s.ok())
    return s;
  if (!Pc)
    return Status::Invalid(path + ": no 'Pc_kPa' in the '#' metadata lines; add the confining pressure, e.g. "
                                  "'# Pc_kPa: 200'");
  curve.Pc_kPa = *Pc;
  if (Status s = metadata_number(path, metadata, "e0", [](double v) { return v > 0; }, "> 0", curve.e0); !s.ok())
    return s;
  if (Status s = metadata_number(path, metadata, "n0", [](double v) { return v > 0 && v < 1; }, "(0, 1)", curve.n0);
      !s.ok())
    return s;
  // dem's curves.csv: the porosity at the start of the path is n0 (its metadata says so too).
  if (!curve.n0 && !curve.e0 && first_porosity) curve.n0 = first_porosity;
  derive_e0_n0(curve);
  if (Status s = strain_measure(path, metadata, curve.strain_measure); !s.ok()) return s;
  for (const auto& [key, entry] : metadata) curve.metadata[key] = entry.value;
  if (const auto it = metadata.find("source"); it != metadata.end()) curve.source = it->second.value;
  const auto id = metadata.find("test_id");
  curve.test_id = id != metadata.end() ? id->second.value : fs::path(path).stem().string();
  return curve;
}

}  // namespace grainfit::calibrate
