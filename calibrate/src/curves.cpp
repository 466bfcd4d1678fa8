#include "grainfit/calibrate/curves.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <string_view>
#include <system_error>

namespace grainfit::calibrate {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += separator;
    out += item;
  }
  return out;
}

bool is_identifier(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

/// "file: line 17"
std::string at_line(const std::string& file, std::size_t line) { return file + ": line " + std::to_string(line); }

/// "file: line 17, column 2 (q_kPa)"
std::string at_cell(const std::string& file, std::size_t line, std::size_t column, std::string_view name) {
  return at_line(file, line) + ", column " + std::to_string(column + 1) + " (" + std::string(name) + ")";
}

struct Line {
  std::size_t number;  // 1-based
  std::string text;    // without the line end
};

/// Offset of the first byte that does not belong to a well-formed UTF-8 sequence (no overlong
/// forms, no surrogates, nothing above U+10FFFF; Unicode table 3-7), as the JSON reader checks.
std::optional<std::size_t> first_invalid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t length = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) length = 2;
    else if (c == 0xE0) length = 3, lo = 0xA0;
    else if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) length = 3;
    else if (c == 0xED) length = 3, hi = 0x9F;
    else if (c == 0xF0) length = 4, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF3) length = 4;
    else if (c == 0xF4) length = 4, hi = 0x8F;
    else return i;
    for (std::size_t k = 1; k < length; ++k) {
      if (i + k >= s.size()) return i;
      const auto b = static_cast<unsigned char>(s[i + k]);
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return i;
    }
    i += length;
  }
  return std::nullopt;
}

/// The file's lines, after checking that it exists, is a regular file, is not blank and is UTF-8
/// (its text reaches report.json, which must be valid UTF-8).
Result<std::vector<Line>> read_lines(const std::string& path) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (!fs::exists(st)) return Status::Error(ErrorCode::kIo, path + ": cannot read: no such file");
  if (fs::is_directory(st)) return Status::Error(ErrorCode::kIo, path + ": is a directory; expected a curve file");
  // A device or a pipe ("file": "/dev/zero") could be read without end.
  if (!fs::is_regular_file(st))
    return Status::Error(ErrorCode::kIo,
                         path + ": is not a regular file (a device, pipe or socket); expected a curve file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(ErrorCode::kIo, path + ": cannot open for reading");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::Error(ErrorCode::kIo, path + ": read error");
  if (text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);  // a UTF-8 byte order mark
  if (trim(text).empty()) return Status::Invalid(path + ": file is empty");
  if (const auto bad = first_invalid_utf8(text)) {
    std::size_t line = 1, column = 1;  // column in characters: continuation bytes do not start one
    for (std::size_t i = 0; i < *bad; ++i) {
      if (text[i] == '\n') ++line, column = 1;
      else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) ++column;
    }
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(text[*bad]));
    return Status::Invalid(at_line(path, line) + ", column " + std::to_string(column) + ": invalid UTF-8: byte " +
                           byte + " is not part of a valid UTF-8 character; save the file as UTF-8");
  }

  std::vector<Line> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();  // files written on Windows
    lines.push_back({lines.size() + 1, std::move(line)});
    start = end + 1;
  }
  return lines;
}

/// Splits a CSV line. A quoted field may hold commas and doubled quotes ("a, ""b""");
/// unquoted fields are trimmed. Returns false, with `error`, for an unterminated quote or text
/// after a closing quote.
bool split_csv(std::string_view line, std::vector<std::string>& fields, std::string& error) {
  fields.clear();
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::string field;
    if (i < line.size() && line[i] == '"') {
      ++i;
      bool closed = false;
      while (i < line.size()) {
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          closed = true;
          break;
        }
        field += line[i++];
      }
      if (!closed) {
        error = "unterminated quoted field in column " + std::to_string(fields.size() + 1);
        return false;
      }
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < line.size() && line[i] != ',') {
        error = "text after the closing quote in column " + std::to_string(fields.size() + 1);
        return false;
      }
    } else {
      const std::size_t end = std::min(line.find(',', i), line.size());
      field = std::string(trim(line.substr(i, end - i)));
      i = end;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) return true;
    ++i;  // the comma
  }
}

/// Why `text` is not a finite number ("" if it is one, with the value in `out`).
std::string number_problem(std::string_view text, double& out) {
  text = trim(text);
  if (text.empty()) return "empty value; expected a finite number";
  std::string_view digits = text;
  if (digits.front() == '+') digits.remove_prefix(1);  // from_chars does not take a plus sign
  const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), out);
  const std::string quoted = "'" + std::string(text) + "'";
  if (r.ec == std::errc::result_out_of_range)
    return quoted + " is out of the range of a double; expected a finite number";
  if (r.ec != std::errc() || r.ptr != digits.data() + digits.size())
    return quoted + " is not a number; expected a finite number";
  if (!std::isfinite(out)) return quoted + " is not a finite number";
  return {};
}

/// "0.4547 (porosity after preparation)" -> 0.4547: a number, then nothing or a remark.
std::string leading_number_problem(std::string_view text, double& out) {
  text = trim(text);
  const auto end = text.find_first_of(" \t(");
  return number_problem(text.substr(0, end), out);
}

// ---------------------------------------------------------------------------------------------
// grainfit CSV

struct ColumnSpec {
  const char* name;
  const char* meaning;
};

constexpr ColumnSpec kCsvColumns[] = {
    {"eps_a_pct", "axial strain, %"},
    {"q_kPa", "deviator stress, kPa"},
    {"eps_v_pct", "volumetric strain, %, contraction positive; drained tests"},
    {"p_kPa", "mean effective stress, kPa; undrained tests"},
};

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
  const std::string_view body = trim(trim(line.text).substr(1));  // after the '#'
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

/// A column of numbers with the line each value came from, for messages about order.
struct NumberColumn {
  std::string name;
  std::vector<double> values;
};

Status check_strictly_increasing(const std::string& file, const std::vector<double>& x,
                                 const std::vector<std::size_t>& lines, std::size_t column,
                                 std::string_view name, const std::vector<std::string>& texts) {
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (!(x[i] > x[i - 1]))
      return Status::Invalid(at_cell(file, lines[i], column, name) + ": " + texts[i] + " is not greater than " +
                             texts[i - 1] + " on line " + std::to_string(lines[i - 1]) +
                             "; axial strain must increase strictly");
  }
  return Status::Ok();
}

constexpr std::size_t kMinPoints = 3;
constexpr double kMaxPressure_kPa = 1e9;  // confining pressures; far above any laboratory test

Status check_enough_points(const std::string& file, std::size_t n, const std::string& what) {
  if (n >= kMinPoints) return Status::Ok();
  return Status::Invalid(file + ": " + what + " has " + std::to_string(n) + (n == 1 ? " point" : " points") +
                         "; a curve needs at least " + std::to_string(kMinPoints));
}

void derive_e0_n0(Curve& c) {
  // Porosity and void ratio describe the same state: n = e / (1 + e), e = n / (1 - n).
  if (c.e0 && !c.n0) c.n0 = *c.e0 / (1.0 + *c.e0);
  if (c.n0 && !c.e0) c.e0 = *c.n0 / (1.0 - *c.n0);
}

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
    if (fields.size() != names.size())
      return Status::Invalid(at_line(path, line->number) + ": " + std::to_string(fields.size()) +
                             (fields.size() == 1 ? " field" : " fields") + ", but the header (line " +
                             std::to_string(header->number) + ") has " + std::to_string(names.size()) + " columns");
    for (std::size_t j = 0; j < names.size(); ++j) {
      double v = 0.0;
      if (const std::string problem = number_problem(fields[j], v); !problem.empty())
        return Status::Invalid(at_cell(path, line->number, j, names[j]) + ": " + problem);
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
  }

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
  derive_e0_n0(curve);
  for (const auto& [key, entry] : metadata) curve.metadata[key] = entry.value;
  if (const auto it = metadata.find("source"); it != metadata.end()) curve.source = it->second.value;
  const auto id = metadata.find("test_id");
  curve.test_id = id != metadata.end() ? id->second.value : fs::path(path).stem().string();
  return curve;
}

// ---------------------------------------------------------------------------------------------
// Sand Triaxial Test Database

namespace {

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

std::string available_tests_text(const StdbMaterial& m) {
  const auto with_data = m.tests_with_data();
  std::string out =
      "tests with data in this file: " + (with_data.empty() ? std::string("none") : join(with_data, ", "));
  if (m.tests.size() > with_data.size())
    out += " (TEST_PROGRAMME lists " + std::to_string(m.tests.size()) +
           " tests; the others have no TEST_DATA rows here)";
  return out;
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

Result<Curve> load_curve(const std::string& path, const std::string& test_id) {
  if (is_stdb_file(path)) {
    if (test_id.empty()) {
      auto m = load_stdb(path);
      if (!m.ok()) return m.status();
      return Status::Invalid(path + ": a Sand Triaxial Test Database file holds several tests; say which with a "
                                    "test_id; " + available_tests_text(m.value()));
    }
    return load_stdb_test(path, test_id);
  }
  auto curve = load_curve_csv(path);
  if (!curve.ok()) return curve;
  if (!test_id.empty() && test_id != curve.value().test_id)
    return Status::Invalid(path + ": test_id '" + test_id +
                           "' was asked for, but this grainfit CSV holds one curve, '" +
                           curve.value().test_id + "'");
  return curve;
}

std::vector<double> resample(const std::vector<double>& x, const std::vector<double>& y,
                             const std::vector<double>& grid) {
  std::vector<double> out(grid.size(), std::numeric_limits<double>::quiet_NaN());
  if (x.empty() || x.size() != y.size()) return out;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const double g = grid[k];
    if (!(g >= x.front() && g <= x.back())) continue;  // also skips a NaN grid value
    const auto upper = std::upper_bound(x.begin(), x.end(), g);
    if (upper == x.end()) {  // g == x.back()
      out[k] = y.back();
      continue;
    }
    const std::size_t j = static_cast<std::size_t>(upper - x.begin());  // >= 1 since g >= x.front()
    const double t = (g - x[j - 1]) / (x[j] - x[j - 1]);
    out[k] = y[j - 1] + t * (y[j] - y[j - 1]);
  }
  return out;
}

}  // namespace grainfit::calibrate
