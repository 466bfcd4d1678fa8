// Issue 7, point 1: malformed inputs to both commands, table driven. Every case builds its files
// in a folder of its own (copies of the shipped examples, with one defect made in code), runs the
// real binary and checks the contract of README ("The dem command", "The calibrate command"):
//  - exit status 2;
//  - exactly one message line, which names the file, the key (JSON path) or the line, and what
//    is allowed;
//  - nothing written: the folder's files (names, sizes, mtimes) are the same before and after,
//    including an output folder that already exists with a file in it (some cases).
#include <gtest/gtest.h>

#include "run_command.hpp"
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kSource = GRAINFIT_SOURCE_DIR;
const fs::path kTwin = kSource / "data" / "table2-twin";
const fs::path kKarlsruhe = kSource / "data" / "karlsruhe";
// The loose group of the Karlsruhe example, in the list form: tests[0] is TMD3 (calibration),
// tests[1..4] are TMD1, TMD2, TMD4, TMD5 (validation).
const fs::path kKarlsruheSand = kSource / "data" / "karlsruhe" / "sand_loose.json";
const fs::path kSceneExample = kSource / "experiments" / "scenes" / "case2_drained.json";
const std::string kStdbName = "karlsruhe_fine_sand_loose_TMD1-5.csv";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// `text` with the first `from` replaced by `to`; a fixture that no longer holds `from` fails the
/// case (the defect would not be made).
std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "fixture text not found: " << from;
    return text;
  }
  return text.replace(at, from.size(), to);
}

/// `text` with its 1-based line `n` replaced by `line` (line ends kept).
std::string replace_line(const std::string& text, std::size_t n, const std::string& line) {
  std::size_t start = 0;
  for (std::size_t k = 1; k < n; ++k) {
    start = text.find('\n', start);
    if (start == std::string::npos) {
      ADD_FAILURE() << "fixture has fewer than " << n << " lines";
      return text;
    }
    ++start;
  }
  std::size_t end = text.find('\n', start);
  if (end == std::string::npos) end = text.size();
  std::string out = text;
  return out.replace(start, end - start, line);
}

std::string line_of(const std::string& text, std::size_t n) {
  std::istringstream in(text);
  std::string line;
  for (std::size_t k = 0; k < n && std::getline(in, line); ++k) {
  }
  return line;
}

/// A grainfit CSV with every value of one numeric column (0-based) replaced by f(value):
/// metadata and header lines are kept as they are.
std::string map_column(const std::string& text, std::size_t column, const std::function<double(double)>& f) {
  std::istringstream in(text);
  std::string line, out;
  bool header_seen = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || !header_seen) {
      header_seen = header_seen || (!line.empty() && line[0] != '#');
      out += line + "\n";
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (column < cells.size()) {
      char b[40];
      std::snprintf(b, sizeof b, "%.6g", f(std::stod(cells[column])));
      cells[column] = b;
    }
    for (std::size_t k = 0; k < cells.size(); ++k) out += (k ? "," : "") + cells[k];
    out += "\n";
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// A case's folder and the fixtures put into it.

class Workspace {
 public:
  explicit Workspace(fs::path dir) : dir_(std::move(dir)) {}
  const fs::path& dir() const { return dir_; }
  fs::path at(const std::string& name) const { return dir_ / name; }

  // --- scene files (dem) ---
  /// experiments/scenes/case2_drained.json, shrunk so that even a run the checks let through by
  /// mistake ends quickly, with its output inside the case folder.
  static json base_scene() {
    json j = json::parse(read_text(kSceneExample));
    j["sample"]["n_particles"] = 120;
    j["preparation"]["uf_tolerance"] = 1e-2;
    j["preparation"]["stress_tolerance"] = 1e-2;
    j["path"]["inertia_number"] = 1e-2;
    j["path"]["eps_a_max_pct"] = 2;
    j["output"] = "out";
    return j;
  }
  fs::path scene(const std::function<void(json&)>& edit) {
    json j = base_scene();
    edit(j);
    return scene_text(j.dump(2));
  }
  /// The base scene as text (keys in nlohmann's order), edited as text.
  fs::path scene_raw(const std::function<std::string(std::string)>& edit) { return scene_text(edit(base_scene().dump(2))); }
  fs::path scene_text(const std::string& text) {
    write_text(at("scene.json"), text);
    return at("scene.json");
  }

  // --- sand.json on the Table 2 twin (calibrate) ---
  static json base_twin() {
    // The single-test form (calibration_test + validation_tests) that earlier versions wrote;
    // the list form with groups is exercised in tests/calibrate/test_groups.cpp.
    json j = json::parse(read_text(kTwin / "sand_loose_only.json"));
    j["output"] = "out";
    j["sample"]["n_particles"] = 150;
    return j;
  }
  void copy_twin_curves() {
    for (const auto& e : fs::directory_iterator(kTwin))
      if (e.path().extension() == ".csv") fs::copy_file(e.path(), at(e.path().filename().string()));
  }
  fs::path twin(const std::function<void(json&)>& edit) {
    copy_twin_curves();
    json j = base_twin();
    edit(j);
    return sand_text(j.dump(2));
  }
  fs::path twin_raw(const std::function<std::string(std::string)>& edit) {
    copy_twin_curves();
    return sand_text(edit(base_twin().dump(2)));
  }
  /// The twin with one of its curve files edited as text.
  fs::path twin_curve(const std::string& csv, const std::function<std::string(std::string)>& edit,
                      const std::function<void(json&)>& config_edit = [](json&) {}) {
    const fs::path p = twin(config_edit);
    write_text(at(csv), edit(read_text(kTwin / csv)));
    return p;
  }

  // --- sand.json on the Karlsruhe database file (calibrate) ---
  fs::path karlsruhe(const std::function<std::string(std::string)>& edit_stdb,
                     const std::function<void(json&)>& edit = [](json&) {}) {
    write_text(at(kStdbName), edit_stdb(read_text(kKarlsruhe / kStdbName)));
    json j = json::parse(read_text(kKarlsruheSand));
    j["output"] = "out";
    j["sample"]["n_particles"] = 150;
    edit(j);
    return sand_text(j.dump(2));
  }

  fs::path sand_text(const std::string& text) {
    write_text(at("sand.json"), text);
    return at("sand.json");
  }

 private:
  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------
// The table

enum class Tool { kDem, kCalibrate };

struct Case {
  std::string name;  // a GoogleTest name: letters, digits, '_'
  Tool tool;
  /// Makes the files and returns the path given to the command.
  std::function<fs::path(Workspace&)> prepare;
  /// Fragments the message must hold: the file, the key or line, what is allowed.
  std::vector<std::string> expect;
  /// Pre-create the output folder 'out' with a file in it; it must stay untouched.
  bool existing_output = false;
  /// Options after the input file (e.g. "--quick").
  std::string args = {};
};

std::ostream& operator<<(std::ostream& os, const Case& c) { return os << c.name; }

Case dem(std::string name, std::function<fs::path(Workspace&)> prepare, std::vector<std::string> expect,
         bool existing_output = false) {
  return {std::move(name), Tool::kDem, std::move(prepare), std::move(expect), existing_output};
}
Case cal(std::string name, std::function<fs::path(Workspace&)> prepare, std::vector<std::string> expect,
         bool existing_output = false) {
  return {std::move(name), Tool::kCalibrate, std::move(prepare), std::move(expect), existing_output};
}

/// A scene case that sets one value (a JSON pointer) of the base scene.
Case dem_set(std::string name, const std::string& pointer, json value, std::vector<std::string> expect,
             bool existing_output = false) {
  return dem(
      std::move(name),
      [pointer, value](Workspace& w) { return w.scene([&](json& j) { j[json::json_pointer(pointer)] = value; }); },
      std::move(expect), existing_output);
}

/// A sand.json case that sets one value of the twin's config.
Case cal_set(std::string name, const std::string& pointer, json value, std::vector<std::string> expect,
             bool existing_output = false) {
  return cal(
      std::move(name),
      [pointer, value](Workspace& w) { return w.twin([&](json& j) { j[json::json_pointer(pointer)] = value; }); },
      std::move(expect), existing_output);
}

/// A case whose twin curve drained_200kPa.csv (the first calibration replicate) gets line `n`
/// replaced.
Case cal_curve_line(std::string name, std::size_t n, std::string line, std::vector<std::string> expect) {
  return cal(
      std::move(name),
      [n, line](Workspace& w) {
        return w.twin_curve("drained_200kPa.csv", [&](std::string t) { return replace_line(t, n, line); });
      },
      std::move(expect));
}

auto erase_key(const std::string& object_pointer, const std::string& key) {
  return [object_pointer, key](json& j) {
    if (object_pointer.empty()) j.erase(key);
    else j[json::json_pointer(object_pointer)].erase(key);
  };
}

auto rename_key(const std::string& object_pointer, const std::string& from, const std::string& to) {
  return [=](json& j) {
    json& o = object_pointer.empty() ? j : j[json::json_pointer(object_pointer)];
    o[to] = o[from];
    o.erase(from);
  };
}

// Line numbers in the shipped fixtures (checked by FixtureLinesAreWhereTheTableSaysTheyAre).
constexpr std::size_t kTwinHeaderLine = 6;  // eps_a_pct,q_kPa,eps_v_pct (after the "# strain: log" line)
constexpr std::size_t kTwinFirstData = 7;   // 0.000,0.000,0.0000
constexpr std::size_t kStdbPsdFirst = 33;   // 1,,0.0631,1.53
constexpr std::size_t kStdbTmd3Row = 45;    // TMD3 in TEST_PROGRAMME
constexpr std::size_t kStdbDataHeader = 70;  // test_id,eps_a[%],eps_v[%],sigma_r[kPa],sigma_v[kPa]
constexpr std::size_t kStdbTmd3Data = 473;  // TMD3,0,0,200.98,203.48

std::vector<Case> cases() {
  std::vector<Case> c;
  static const std::string scene = "scene.json", sand = "sand.json", curve = "drained_200kPa.csv";
  const auto ln = [](std::size_t n) { return "line " + std::to_string(n); };

  // ===== scene files (dem run) ===============================================================
  // Unknown or misspelt keys.
  c.push_back(dem("scene_misspelt_required_key", [](Workspace& w) { return w.scene(rename_key("", "Pc_kPa", "Pc_kpa")); },
                  {scene, "'Pc_kPa' is missing", "a number", "'Pc_kpa' a misspelling"}));
  c.push_back(dem("scene_unknown_key_in_sample", [](Workspace& w) { return w.scene(rename_key("/sample", "seed", "sed")); },
                  {scene, "unknown key 'sample.sed'", "did you mean 'seed'", "allowed here"}, true));
  c.push_back(dem_set("scene_unknown_section", "/numerix", json::object({{"dt_safety", 0.5}}),
                      {scene, "unknown key 'numerix'", "did you mean 'numerics'", "allowed here"}));
  // Wrong types.
  c.push_back(dem_set("scene_string_for_integer", "/sample/n_particles", "many",
                      {scene, "'sample.n_particles'", "is a string", "an integer in [2, 5000000]"}));
  c.push_back(dem_set("scene_array_for_object", "/material", json::array({1, 2}),
                      {scene, "'material'", "is an array", "an object"}));
  c.push_back(dem_set("scene_string_for_boolean", "/material/fragile_adhesion", "yes",
                      {scene, "'material.fragile_adhesion'", "true or false"}));
  c.push_back(dem_set("scene_fractional_integer", "/sample/n_particles", 120.5,
                      {scene, "'sample.n_particles'", "not a whole number", "an integer in [2, 5000000]"}));
  // Missing keys.
  c.push_back(dem("scene_missing_stiffness", [](Workspace& w) { return w.scene(erase_key("/material", "Ec_kPa")); },
                  {scene, "'material.Ec_kPa' is missing", "a number in (0, 1000000000000]"}));
  c.push_back(dem("scene_missing_sample", [](Workspace& w) { return w.scene(erase_key("", "sample")); },
                  {scene, "'sample' is missing", "an object"}, true));
  c.push_back(dem_set("scene_constant_q_without_q", "/path/kind", "constant_q",
                      {scene, "'path.q_kPa' is missing", "a number"}));
  // Sizes and stiffnesses.
  c.push_back(dem_set("scene_negative_radius", "/sample/radius_range_m", json::array({-0.01, 0.026}),
                      {scene, "'sample.radius_range_m[0]'", "-0.01", "> 0"}));
  c.push_back(dem_set("scene_zero_radius", "/sample/radius_range_m", json::array({0, 0.026}),
                      {scene, "'sample.radius_range_m[0]'", "> 0"}));
  c.push_back(dem_set("scene_radius_range_min_above_max", "/sample/radius_range_m", json::array({0.026, 0.014}),
                      {scene, "'sample.radius_range_m'", "not an increasing interval", "min < max"}));
  c.push_back(dem_set("scene_zero_stiffness", "/material/Ec_kPa", 0, {scene, "'material.Ec_kPa' = 0", "(0, 1000000000000]"}));
  c.push_back(dem_set("scene_negative_stiffness", "/material/Ec_kPa", -3e5, {scene, "'material.Ec_kPa' = -300000", "(0, 1000000000000]"}));
  c.push_back(dem_set("scene_negative_stiffness_ratio", "/material/alpha_s", -0.8,
                      {scene, "'material.alpha_s'", "[0, 1000]"}));
  c.push_back(dem_set("scene_zero_density", "/sample/density_kg_m3", 0, {scene, "'sample.density_kg_m3'", "(0, 100000)"}));
  c.push_back(dem_set("scene_zero_particles", "/sample/n_particles", 0,
                      {scene, "'sample.n_particles' = 0", "[2, 5000000]"}));
  c.push_back(dem_set("scene_cell_too_small", "/sample/n_particles", 8,
                      {scene, "'sample.n_particles' = 8", "too small", "use more particles"}, true));
  // Friction and rolling.
  c.push_back(dem_set("scene_phi_c_90", "/material/phi_c_deg", 90, {scene, "'material.phi_c_deg' = 90", "[0, 90)"}));
  c.push_back(dem_set("scene_phi_c_above_90", "/material/phi_c_deg", 120, {scene, "'material.phi_c_deg'", "[0, 90)"}));
  c.push_back(dem_set("scene_phi_c_comp_90", "/preparation/phi_c_comp_deg", 90,
                      {scene, "'preparation.phi_c_comp_deg'", "[0, 90)"}));
  c.push_back(dem_set("scene_negative_eta_r", "/material/eta_r", -0.1, {scene, "'material.eta_r' = -0.1", "[0, 1000]"}));
  // Huge numbers.
  c.push_back(dem("scene_number_beyond_double",
                  [](Workspace& w) { return w.scene_raw([](std::string t) { return replace_once(t, "\"Pc_kPa\": 80", "\"Pc_kPa\": 1e400"); }); },
                  {scene, "line 2", "1e400", "too large for a double", "1.8e308"}));
  c.push_back(dem_set("scene_huge_stiffness", "/material/Ec_kPa", 1e308, {scene, "'material.Ec_kPa'", "(0, 1000000000000]"}));
  c.push_back(dem_set("scene_huge_pressure", "/Pc_kPa", 1e308, {scene, "'Pc_kPa'", "(0, 1000000000]"}));
  c.push_back(dem_set("scene_huge_density", "/sample/density_kg_m3", 1e308, {scene, "'sample.density_kg_m3'", "(0, 100000)"}));
  c.push_back(dem_set("scene_huge_record_step", "/path/record_every_pct", 1e308, {scene, "'path.record_every_pct'", "(0, 10]"}));
  c.push_back(dem_set("scene_huge_integer", "/sample/seed", json::parse("18446744073709551616"),
                      {scene, "'sample.seed'", "[0, 4611686018427387904]"}));
  // Other ranges and choices.
  c.push_back(dem_set("scene_zero_strain_target", "/path/eps_a_max_pct", 0, {scene, "'path.eps_a_max_pct'", "(0, 100]"}));
  c.push_back(dem_set("scene_residual_window_beyond_path", "/path/residual_from_pct", 40,
                      {scene, "'path.residual_from_pct'", "= 40 must be below eps_a_max_pct", "would be empty"}));
  c.push_back(dem_set("scene_bad_path_kind", "/path/kind", "sideways",
                      {scene, "'path.kind' = \"sideways\"", "'drained', 'undrained', 'constant_q'"}));
  c.push_back(dem_set("scene_misspelt_choice", "/numerics", json::object({{"timestep", "eq21"}}),
                      {scene, "'numerics.timestep'", "'eq20', 'normal_only'", "did you mean 'eq20'"}));
  c.push_back(dem("scene_slow_rate_above_fast",
                  [](Workspace& w) {
                    return w.scene([](json& j) {
                      j["preparation"]["fast_inertia_number"] = 1e-3;
                      j["preparation"]["slow_inertia_number"] = 1e-2;
                    });
                  },
                  {scene, "'preparation.slow_inertia_number'", "must not exceed fast_inertia_number"}));
  // Gradations.
  const auto gradation = [](json d, json f) {
    return [d, f](json& j) {
      j["sample"].erase("radius_range_m");
      j["sample"]["gradation"] = {{"diameter_mm", d}, {"finer_pct", f}, {"length_scale", 200}};
    };
  };
  c.push_back(dem("scene_gradation_diameters_not_increasing",
                  [=](Workspace& w) { return w.scene(gradation({0.1, 0.3, 0.2}, {0, 50, 100})); },
                  {scene, "'sample.gradation.diameter_mm'", "must increase"}));
  c.push_back(dem("scene_gradation_finer_decreasing",
                  [=](Workspace& w) { return w.scene(gradation({0.1, 0.2, 0.3}, {0, 60, 50})); },
                  {scene, "'sample.gradation.finer_pct'", "must not decrease"}));
  c.push_back(dem("scene_gradation_lengths_differ",
                  [=](Workspace& w) { return w.scene(gradation({0.1, 0.2, 0.3}, {0, 100})); },
                  {scene, "'sample.gradation.finer_pct'", "as many entries as diameter_mm"}));
  c.push_back(dem("scene_gradation_and_radius_range",
                  [=](Workspace& w) {
                    return w.scene([&](json& j) {
                      gradation({0.1, 0.3}, {0, 100})(j);
                      j["sample"]["radius_range_m"] = {0.014, 0.026};
                    });
                  },
                  {scene, "'sample.radius_range_m'", "cannot be given together with gradation"}));
  // Files.
  c.push_back(dem("scene_empty_file", [](Workspace& w) { return w.scene_text(""); }, {scene, "file is empty", "a JSON object"}));
  c.push_back(dem("scene_blank_file", [](Workspace& w) { return w.scene_text(" \n\t\n"); }, {scene, "file is empty"}));
  c.push_back(dem("scene_syntax_error",
                  [](Workspace& w) { return w.scene_raw([](std::string t) { return replace_once(t, "\"Pc_kPa\": 80,", "\"Pc_kPa\": 80,,"); }); },
                  {scene, "line"}, true));
  c.push_back(dem("scene_nan_literal",
                  [](Workspace& w) { return w.scene_raw([](std::string t) { return replace_once(t, "\"Pc_kPa\": 80", "\"Pc_kPa\": NaN"); }); },
                  {scene, "line"}));
  c.push_back(dem("scene_duplicate_key",
                  [](Workspace& w) { return w.scene_raw([](std::string t) { return replace_once(t, "\"Pc_kPa\": 80", "\"Pc_kPa\": 80, \"Pc_kPa\": 90"); }); },
                  {scene, "Pc_kPa", "duplicate"}));
  c.push_back(dem("scene_not_utf8",
                  [](Workspace& w) { return w.scene_raw([](std::string t) { return replace_once(t, "\"out\"", "\"r\xE9sultats\""); }); },
                  {scene, "invalid UTF-8", "line", "0xE9", "save the file as UTF-8"}, true));
  c.push_back(dem("scene_top_level_array", [](Workspace& w) { return w.scene_text("[1, 2, 3]"); },
                  {scene, "top level is an array", "a JSON object"}));
  c.push_back(dem("scene_is_a_directory",
                  [](Workspace& w) {
                    fs::create_directory(w.at("scene.json"));
                    return w.at("scene.json");
                  },
                  {scene, "is a directory", "a JSON file"}));
  c.push_back(dem("scene_missing_file", [](Workspace& w) { return w.at("nowhere.json"); }, {"nowhere.json", "no such file"}));
  c.push_back(dem_set("scene_missing_packing_file", "/packing_file", "prepared/history.h5",
                      {scene, "'packing_file'", "not a readable file", "history.h5"}));
  c.push_back(dem("scene_packing_file_is_a_directory",
                  [](Workspace& w) {
                    fs::create_directory(w.at("prepared"));
                    return w.scene([](json& j) { j["packing_file"] = "prepared"; });
                  },
                  {scene, "'packing_file'", "not a readable file"}));
  c.push_back(dem("scene_packing_file_below_a_file",
                  [](Workspace& w) {
                    write_text(w.at("afile"), "not a folder\n");
                    return w.scene([](json& j) { j["packing_file"] = "afile/p.h5"; });
                  },
                  {scene, "'packing_file'", "a part of the path above it is a file, not a folder"}));
  c.push_back(dem("scene_packing_file_not_hdf5",
                  [](Workspace& w) {
                    write_text(w.at("bogus.h5"), "not hdf5\n");
                    return w.scene([](json& j) { j["packing_file"] = "bogus.h5"; });
                  },
                  {scene, "'packing_file'", "bogus.h5", "not an HDF5 file"}, true));
  c.push_back(dem("scene_output_is_a_file",
                  [](Workspace& w) {
                    write_text(w.at("results"), "a file, not a folder\n");
                    return w.scene([](json& j) { j["output"] = "results"; });
                  },
                  {scene, "'output'", "is an existing file", "expected a folder"}));

  // Output folders that cannot be made or written (issue 16, point 1): found before any
  // simulation, not after the whole run.
  c.push_back(dem_set("scene_output_empty", "/output", "", {scene, "'output' = \"\"", "is empty", "an output folder"}));
  c.push_back(dem_set("scene_output_name_too_long", "/output", std::string(300, 'a'),
                      {scene, "'output'", "(300 characters)", "longer than the 255 characters"}, true));
  c.push_back(dem_set("scene_output_under_proc", "/output", "/proc/grainfit_out/case",
                      {scene, "'output' = \"/proc/grainfit_out/case\"", "cannot be created", "/proc/grainfit_out"}));
  c.push_back(dem("scene_output_dangling_symlink",
                  [](Workspace& w) {
                    fs::create_directory_symlink(w.at("gone") / "results", w.at("results"));
                    return w.scene([](json& j) { j["output"] = "results"; });
                  },
                  {scene, "'output'", "is a symbolic link to", "gone/results", "does not exist"}));
  c.push_back(dem("scene_output_symlink_loop",
                  [](Workspace& w) {
                    fs::create_symlink(w.at("loop"), w.at("loop"));
                    return w.scene([](json& j) { j["output"] = "loop/out"; });
                  },
                  {scene, "'output'", "loop", "cannot be used", "symbolic links"}));
  c.push_back(dem_set("scene_output_with_nul", "/output", std::string("out\0put", 7),
                      {scene, "'output'", "holds a NUL character"}));
  c.push_back(dem("scene_packing_file_with_nul",
                  [](Workspace& w) { return w.scene([](json& j) { j["packing_file"] = std::string("a\0b.h5", 6); }); },
                  {scene, "'packing_file'", "a\\0b.h5: no such file)"}));

  // ===== sand.json (calibrate) ===============================================================
  c.push_back(cal_set("sand_output_empty", "/output", "", {sand, "'output' = \"\"", "is empty"}));
  c.push_back(cal_set("sand_output_name_too_long", "/output", "x/" + std::string(300, 'b'),
                      {sand, "'output'", "(300 characters)", "longer than the 255 characters"}));
  c.push_back(cal_set("sand_output_under_proc", "/output", "/proc/grainfit_out",
                      {sand, "'output' = \"/proc/grainfit_out\"", "cannot be created"}));
  {
    Case quick_link = cal(
        "sand_quick_output_dangling_symlink",
        [](Workspace& w) {
          fs::create_directory_symlink(w.at("nowhere"), w.at("out-quick"));
          return w.twin([](json&) {});
        },
        {sand, "--quick writes into", "out-quick", "is a symbolic link to", "nowhere", "does not exist"});
    quick_link.args = "--quick";
    c.push_back(std::move(quick_link));
  }
  c.push_back(cal("sand_unknown_section", [](Workspace& w) { return w.twin(rename_key("", "fidelity", "fidelty")); },
                  {sand, "unknown key 'fidelty'", "did you mean 'fidelity'", "allowed here"}, true));
  c.push_back(cal("sand_misspelt_bound", [](Workspace& w) { return w.twin(rename_key("/fit", "eta_r", "etar")); },
                  {sand, "unknown key 'fit.etar'", "did you mean 'eta_r'"}));
  c.push_back(cal("sand_misspelt_required_key", [](Workspace& w) { return w.twin(rename_key("/fixed", "alpha_r", "alfa_r")); },
                  {sand, "'fixed.alpha_r' is missing", "[0, 1000]", "'fixed.alfa_r' a misspelling"}));
  c.push_back(cal_set("sand_string_for_number", "/fixed/Ec_kPa", "2e5",
                      {sand, "'fixed.Ec_kPa' = \"2e5\"", "is a string", "a number"}));
  c.push_back(cal_set("sand_object_for_array", "/validation_tests", json::object({{"file", "drained_100kPa.csv"}}),
                      {sand, "'validation_tests'", "is an object", "an array of at least 0 objects"}));
  c.push_back(cal_set("sand_number_for_file_list", "/calibration_test/files", 3,
                      {sand, "'calibration_test.files' = 3", "an array of at least 1 strings"}));
  c.push_back(cal("sand_missing_calibration_test", [](Workspace& w) { return w.twin(erase_key("", "calibration_test")); },
                  {sand, "'calibration_test' is missing", "an object"}));
  c.push_back(cal("sand_missing_reference_source", [](Workspace& w) { return w.twin(erase_key("/reference", "source")); },
                  {sand, "'reference.source' is missing", "a string"}));
  c.push_back(cal_set("sand_zero_stiffness", "/fixed/Ec_kPa", 0, {sand, "'fixed.Ec_kPa' = 0", "(0, 1000000000000]"}));
  c.push_back(cal_set("sand_negative_stiffness_ratio", "/fixed/alpha_s", -0.2, {sand, "'fixed.alpha_s'", "[0, 1000]"}));
  c.push_back(cal_set("sand_huge_stiffness", "/fixed/Ec_kPa", 1e308, {sand, "'fixed.Ec_kPa'", "(0, 1000000000000]"}));
  c.push_back(cal_set("sand_phi_c_bound_90", "/fit/phi_c_deg", json::array({15, 90}), {sand, "'fit.phi_c_deg[1]' = 90", "(0, 90)"}));
  c.push_back(cal_set("sand_negative_eta_r_bound", "/fit/eta_r", json::array({-0.1, 0.5}), {sand, "'fit.eta_r[0]' = -0.1", "[0, 10]"}));
  c.push_back(cal_set("sand_bounds_min_above_max", "/fit/eta_r", json::array({0.8, 0.2}),
                      {sand, "'fit.eta_r'", "not an increasing interval", "min < max"}, true));
  c.push_back(cal_set("sand_huge_bound", "/fit/sigmaA_kPa", json::array({0, 1e308}), {sand, "'fit.sigmaA_kPa[1]'", "[0, 1000000]"}));
  c.push_back(cal("sand_number_beyond_double",
                  [](Workspace& w) {
                    return w.twin_raw([](std::string t) { return replace_once(t, "\"residual_from_pct\": 25", "\"residual_from_pct\": 1e400"); });
                  },
                  {sand, "line", "1e400", "too large for a double", "1.8e308"}));
  c.push_back(cal_set("sand_zero_particles", "/sample/n_particles", 0, {sand, "'sample.n_particles' = 0", "[2, 5000000]"}));
  c.push_back(cal_set("sand_cell_too_small", "/sample/n_particles", 10, {sand, "'sample.n_particles' = 10", "too small", "use more particles"}, true));
  c.push_back(cal_set("sand_compaction_rate_zero", "/fidelity/compaction_strain_rate_per_s", 0,
                      {sand, "'fidelity.compaction_strain_rate_per_s' = 0", "(0, 100]"}));
  c.push_back(cal_set("sand_fidelity_particles_too_few", "/fidelity/n_particles", 20, {sand, "'fidelity.n_particles' = 20", "[50, 5000000]"}));
  c.push_back(cal_set("sand_radius_range_min_above_max", "/sample/radius_range_m", json::array({0.026, 0.014}),
                      {sand, "'sample.radius_range_m'", "not an increasing interval"}));
  c.push_back(cal_set("sand_zero_parallel", "/optimiser/parallel", 0, {sand, "'optimiser.parallel' = 0", "[1, 256]"}));
  c.push_back(cal_set("sand_window_beyond_data", "/residuals/residual_from_pct", 35,
                      {sand, "'residuals.residual_from_pct'", "must be below the largest strain of a drained calibration test"}));
  c.push_back(cal_set("sand_phi_c_comp_above_phi_c", "/fit/phi_c_comp_deg", json::array({20, 30}),
                      {sand, "'fit.phi_c_comp_deg'", "must be below the lower bound of phi_c_deg"}));
  c.push_back(cal_set("sand_undrained_calibration_test", "/calibration_test", json::object({{"file", "undrained_200kPa.csv"}}),
                      {sand, "'calibration_test'", "must be a drained test"}));
  c.push_back(cal("sand_output_is_a_file",
                  [](Workspace& w) {
                    const fs::path p = w.twin([](json& j) { j["output"] = "results"; });
                    write_text(w.at("results"), "a file, not a folder\n");
                    return p;
                  },
                  {sand, "'output'", "is an existing file", "expected a folder"}));
  // The config file itself.
  c.push_back(cal("sand_empty_file", [](Workspace& w) { return w.sand_text(""); }, {sand, "file is empty"}));
  c.push_back(cal("sand_syntax_error",
                  [](Workspace& w) { return w.twin_raw([](std::string t) { return replace_once(t, "\"parallel\": 2", "\"parallel\": 2 3"); }); },
                  {sand, "line"}));
  c.push_back(cal("sand_not_utf8",
                  [](Workspace& w) { return w.twin_raw([](std::string t) { return replace_once(t, "Table 2", "Tabl\xE9 2"); }); },
                  {sand, "invalid UTF-8", "line", "save the file as UTF-8"}));
  c.push_back(cal("sand_is_a_directory",
                  [](Workspace& w) {
                    fs::create_directory(w.at("sand.json"));
                    return w.at("sand.json");
                  },
                  {sand, "is a directory", "a JSON file"}));
  c.push_back(cal("sand_missing_file", [](Workspace& w) { return w.at("nosuch.json"); }, {"nosuch.json", "no such file"}));

  // ===== curve files (grainfit CSV, through calibrate) ========================================
  c.push_back(cal_set("curve_missing_file", "/calibration_test/files", json::array({"nope.csv"}),
                      {sand, "'calibration_test.files'", "nope.csv", "no such file"}, true));
  c.push_back(cal("curve_is_a_directory",
                  [](Workspace& w) {
                    fs::create_directory(w.at("curves"));
                    return w.twin([](json& j) { j["calibration_test"]["files"] = {"curves"}; });
                  },
                  {sand, "'calibration_test.files'", "curves: is a directory", "a curve file"}));
  c.push_back(cal_curve_line("curve_strain_not_increasing", kTwinFirstData + 3, "0.150,40.000,0.1500",
                             {curve, ln(kTwinFirstData + 3), "eps_a_pct", "must increase strictly"}));
  c.push_back(cal_curve_line("curve_repeated_strain", kTwinFirstData + 1, "0.000,17.998,0.0640",
                             {curve, ln(kTwinFirstData + 1), "eps_a_pct", "must increase strictly"}));
  c.push_back(cal_curve_line("curve_nan", kTwinFirstData + 2, "0.205,nan,0.1254",
                             {curve, ln(kTwinFirstData + 2), "q_kPa", "finite number"}));
  c.push_back(cal_curve_line("curve_inf", kTwinFirstData + 2, "0.205,33.098,inf",
                             {curve, ln(kTwinFirstData + 2), "eps_v_pct", "finite number"}));
  c.push_back(cal_curve_line("curve_number_beyond_double", kTwinFirstData + 2, "0.205,1e400,0.1254",
                             {curve, ln(kTwinFirstData + 2), "q_kPa", "1e400", "finite number"}));
  c.push_back(cal_curve_line("curve_text_value", kTwinFirstData + 2, "0.205,n/a,0.1254",
                             {curve, ln(kTwinFirstData + 2), "q_kPa", "'n/a' is not a number", "finite number"}));
  c.push_back(cal_curve_line("curve_empty_value", kTwinFirstData + 2, "0.205,,0.1254",
                             {curve, ln(kTwinFirstData + 2), "q_kPa", "empty value", "finite number"}));
  c.push_back(cal_curve_line("curve_missing_field", kTwinFirstData + 2, "0.205,33.098",
                             {curve, ln(kTwinFirstData + 2), "2 fields", "has 3 columns"}));
  c.push_back(cal_curve_line("curve_wrong_column_name", kTwinHeaderLine, "eps_a_pct,q,eps_v_pct",
                             {curve, ln(kTwinHeaderLine), "unknown column 'q'", "did you mean 'q_kPa'", "allowed"}));
  c.push_back(cal_curve_line("curve_wrong_unit", kTwinHeaderLine, "eps_a_pct,q_MPa,eps_v_pct",
                             {curve, ln(kTwinHeaderLine), "unknown column 'q_MPa'", "did you mean 'q_kPa'", "carry their unit"}));
  c.push_back(cal_curve_line("curve_strain_as_fraction", kTwinHeaderLine, "eps_a,q_kPa,eps_v_pct",
                             {curve, ln(kTwinHeaderLine), "unknown column 'eps_a'", "did you mean 'eps_a_pct'"}));
  c.push_back(cal_curve_line("curve_duplicate_column", kTwinHeaderLine, "eps_a_pct,q_kPa,q_kPa",
                             {curve, ln(kTwinHeaderLine), "'q_kPa' appears twice"}));
  c.push_back(cal_curve_line("curve_no_volumetric_column", kTwinHeaderLine, "eps_a_pct,q_kPa",
                             {curve, ln(kTwinHeaderLine), "neither 'eps_v_pct'", "'p_kPa'"}));
  c.push_back(cal_curve_line("curve_missing_confining_pressure", 2, "# n0: 0.4464",
                             {curve, "no 'Pc_kPa'", "'# Pc_kPa: 200'"}));
  c.push_back(cal_curve_line("curve_negative_confining_pressure", 2, "# Pc_kPa: -200",
                             {curve, ln(2), "'Pc_kPa'", "> 0"}));
  c.push_back(cal_curve_line("curve_huge_confining_pressure", 2, "# Pc_kPa: 1e308",
                             {curve, ln(2), "'Pc_kPa'", "allowed: > 0 and <= 1e9"}));
  c.push_back(cal_curve_line("curve_porosity_above_one", 2, "# Pc_kPa: 200; n0: 1.2",
                             {curve, ln(2), "'n0'", "(0, 1)"}));
  c.push_back(cal_curve_line("curve_not_utf8_in_comment", 1,
                             "# test: drained triaxial compression (YADE 2023.02a reference run, p\xE9riodic cell)",
                             {curve, ln(1), "invalid UTF-8", "0xE9", "save the file as UTF-8"}));
  c.push_back(cal_curve_line("curve_not_utf8_in_header", kTwinHeaderLine, "eps_a_pct,q_kPa,\xB5v_pct",
                             {curve, ln(kTwinHeaderLine), "invalid UTF-8", "0xB5"}));
  c.push_back(cal("curve_symlink_loop",
                  [](Workspace& w) {
                    fs::create_symlink(w.at("loop.csv"), w.at("loop.csv"));
                    return w.twin([](json& j) { j["calibration_test"]["files"] = {"loop.csv"}; });
                  },
                  {sand, "'calibration_test.files'", "loop.csv: cannot read: a symbolic link loop"}));
  c.push_back(cal("curve_path_below_a_file",
                  [](Workspace& w) {
                    write_text(w.at("afile"), "not a folder\n");
                    return w.twin([](json& j) { j["calibration_test"]["files"] = {"afile/x.csv"}; });
                  },
                  {sand, "'calibration_test.files'", "afile/x.csv: cannot read: a part of the path above it is a file, not a folder"}));
  c.push_back(cal("curve_empty_file",
                  [](Workspace& w) { return w.twin_curve(curve, [](std::string) { return std::string(); }); },
                  {sand, "'calibration_test.files'", curve, "file is empty"}));
  c.push_back(cal("curve_header_only",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return t.substr(0, t.find("0.000,0.000")); });
                  },
                  {curve, "has 0 points", "at least 3"}));
  c.push_back(cal("curve_no_header",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return t.substr(0, t.find("eps_a_pct")); });
                  },
                  {curve, "no header line", "eps_a_pct,q_kPa,eps_v_pct"}));
  // Plausibility (values every reader accepts as numbers, in the wrong unit or sign).
  c.push_back(cal("curve_eps_v_as_fraction",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return map_column(t, 2, [](double v) { return v / 100; }); });
                  },
                  {curve, "column eps_v_pct", "never exceeds", "multiply it by 100"}));
  c.push_back(cal("curve_eps_a_as_fraction",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return map_column(t, 0, [](double v) { return v / 100; }); });
                  },
                  {curve, "column eps_a_pct reaches only 0.2998 %", "multiply it by 100"}));
  c.push_back(cal("curve_q_zero",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return map_column(t, 1, [](double) { return 0.0; }); });
                  },
                  {curve, "column q_kPa is never positive"}));
  c.push_back(cal("curve_q_flat",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return map_column(t, 1, [](double v) { return 1e-3 * v; }); });
                  },
                  {curve, "column q_kPa hardly changes", "Pc_kPa 200", "deviator stress"}));
  c.push_back(cal("curve_q_in_pa",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return map_column(t, 1, [](double v) { return 1e3 * v; }); });
                  },
                  {curve, "column q_kPa peaks at", "above 60 deg", "Is q in Pa"}));
  c.push_back(cal("curve_eps_a_negative",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return map_column(t, 0, [](double v) { return v - 1; }); });
                  },
                  {curve, "column eps_a_pct: axial strain -1 % at point 1 is negative"}));
  c.push_back(cal("curve_eps_a_all_negative",
                  [](Workspace& w) {
                    return w.twin_curve(curve, [](std::string t) { return map_column(t, 0, [](double v) { return v - 40; }); });
                  },
                  {curve, "every axial strain is <= 0", "flip the sign"}));
  c.push_back(cal("curve_replicates_at_other_pressure",
                  [](Workspace& w) {
                    return w.twin_curve("drained_200kPa_seed2.csv",
                                        [](std::string t) { return replace_once(t, "# Pc_kPa: 200;", "# Pc_kPa: 300;"); });
                  },
                  {sand, "'calibration_test.files'", "share Pc within 5 %"}));
  c.push_back(cal_set("curve_test_id_mismatch", "/calibration_test/test_id", "TMD3",
                      {sand, "'calibration_test.files'", "test_id 'TMD3'", "holds one curve"}));
  // A validation test whose curve is malformed (or missing).
  c.push_back(cal("validation_curve_malformed",
                  [](Workspace& w) {
                    return w.twin_curve("drained_400kPa.csv",
                                        [](std::string t) { return replace_line(t, kTwinFirstData + 4, "0.401,1.4.412,0.8085"); });
                  },
                  {sand, "'validation_tests[1].file'", "drained_400kPa.csv", ln(kTwinFirstData + 4), "q_kPa", "not a number"},
                  true));
  c.push_back(cal("validation_curve_undrained_header_drained_metadata",
                  [](Workspace& w) {
                    return w.twin_curve("undrained_200kPa.csv", [](std::string t) {
                      return replace_once(t, "# test: undrained", "# test: drained");
                    });
                  },
                  {sand, "'validation_tests[2].file'", "undrained_200kPa.csv", ln(1), "metadata 'test' says drained"}));
  c.push_back(cal_set("validation_curve_missing", "/validation_tests/0/file", "drained_50kPa.csv",
                      {sand, "'validation_tests[0].file'", "drained_50kPa.csv", "no such file"}));

  // ===== Sand Triaxial Test Database files (calibrate on data/karlsruhe) ========================
  const std::string stdb = kStdbName;
  const auto same = [](std::string t) { return t; };
  c.push_back(cal("stdb_unknown_test_id",
                  [=](Workspace& w) { return w.karlsruhe(same, [](json& j) { j["tests"][0]["test_id"] = "TMD33"; }); },
                  {sand, "'tests[0].file'", stdb, "no test 'TMD33'", "TMD1, TMD2, TMD3, TMD4, TMD5"}));
  c.push_back(cal("stdb_test_without_data",
                  [=](Workspace& w) { return w.karlsruhe(same, [](json& j) { j["tests"][1]["test_id"] = "TMD9"; }); },
                  {sand, "'tests[1].file'", stdb, "'TMD9'", "no rows in TEST_DATA", "TMD1, TMD2, TMD3, TMD4, TMD5"}));
  c.push_back(cal("stdb_without_test_id",
                  [=](Workspace& w) { return w.karlsruhe(same, [](json& j) { j["tests"][4].erase("test_id"); }); },
                  {sand, "'tests[4].file'", stdb, "say which with a test_id", "TMD1, TMD2"}));
  c.push_back(cal("stdb_gradation_not_increasing",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) { return replace_line(t, kStdbPsdFirst + 2, "1,,0.0700,11.96"); });
                  },
                  {stdb, ln(kStdbPsdFirst + 2), "grain_diameter[mm]", "diameters must increase"}));
  c.push_back(cal("stdb_gradation_finer_decreasing",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) { return replace_line(t, kStdbPsdFirst + 2, "1,,0.1002,3.00"); });
                  },
                  {stdb, ln(kStdbPsdFirst + 2), "finer_by_weight[%]", "cannot decrease"}));
  c.push_back(cal("stdb_gradation_above_100",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) { return replace_line(t, kStdbPsdFirst + 6, "1,,0.3135,101"); });
                  },
                  {stdb, ln(kStdbPsdFirst + 6), "finer_by_weight[%]", "[0, 100]"}));
  c.push_back(cal("stdb_strain_not_increasing",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) { return replace_line(t, kStdbTmd3Data + 2, "TMD3,0.05,0.1,200.9,280"); });
                  },
                  {stdb, ln(kStdbTmd3Data + 2), "eps_a[%]", "must increase strictly"}));
  c.push_back(cal("stdb_nan_in_data",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) { return replace_line(t, kStdbTmd3Data + 1, "TMD3,0.1,0.0623,NaN,251.52"); });
                  },
                  {stdb, ln(kStdbTmd3Data + 1), "sigma_r[kPa]", "finite number"}));
  c.push_back(cal("stdb_no_confining_pressure",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) {
                      return replace_line(t, kStdbTmd3Row, "TMD3,,triaxial compression,drained,monotonic,isotropic,1,1,,203.5,0.9751,20.9,201,S1,");
                    });
                  },
                  {stdb, ln(kStdbTmd3Row), "no positive sigma_r0[kPa]"}));
  c.push_back(cal("stdb_renamed_column",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) {
                      return replace_line(t, kStdbDataHeader, "test_id,eps_a[-],eps_v[%],sigma_r[kPa],sigma_v[kPa]");
                    });
                  },
                  {stdb, ln(kStdbDataHeader), "no column 'eps_a[%]'", "its columns"}));
  c.push_back(cal("stdb_row_missing",
                  [=](Workspace& w) { return w.karlsruhe([](std::string t) { return replace_line(t, kStdbTmd3Data + 5, ""); }); },
                  {stdb, "'TMD3'", "200 rows", "announces 201 points"}));
  c.push_back(cal("stdb_huge_confining_pressure",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) {
                      return replace_line(t, kStdbTmd3Row, "TMD3,,triaxial compression,drained,monotonic,isotropic,1,1,1e308,203.5,0.9751,20.9,201,S1,");
                    });
                  },
                  {stdb, ln(kStdbTmd3Row), "sigma_r0[kPa] = 1e+308", "allowed: > 0 and <= 1e9"}));
  c.push_back(cal("stdb_gradation_cell_too_small",
                  [=](Workspace& w) { return w.karlsruhe(same, [](json& j) { j["sample"]["n_particles"] = 10; }); },
                  {sand, "'sample.n_particles' = 10", "too small", "narrower gradation"}));
  c.push_back(cal("stdb_not_utf8",
                  [=](Workspace& w) {
                    return w.karlsruhe([](std::string t) { return replace_once(t, "Karlsruhe fine sand\n", "Karlsruher Feinsand (gr\xFC" "n)\n"); });
                  },
                  {stdb, "invalid UTF-8", "0xFC"}));
  c.push_back(cal("stdb_truncation_out_of_range",
                  [=](Workspace& w) { return w.karlsruhe(same, [](json& j) { j["sample"]["truncate_fine_pct"] = 50; }); },
                  {sand, "'sample.truncate_fine_pct' = 50", "[0, 45)"}));
  return c;
}

// ---------------------------------------------------------------------------------------------
// Running and checking

using Outcome = grainfit::testing::CommandOutcome;

std::string quoted(const fs::path& p) {
  std::string q = "'";  // appended, not "'" + ...: GCC 12 warns falsely (-Wrestrict) on the latter
  q += p.string();
  q += "'";
  return q;
}

Outcome run(Tool tool, const fs::path& input, const std::string& args) {
  // A bounded run: a defect the checks let through must fail the case, not hang the suite.
  const std::string cmd = tool == Tool::kDem
                              ? "timeout 120 " + quoted(GRAINFIT_DEM_BINARY) + " run " + quoted(input) + " --quiet " + args + " 2>&1"
                              : "timeout 120 " + quoted(GRAINFIT_CALIBRATE_BINARY) + " " + quoted(input) + " " + args + " 2>&1";
  return grainfit::testing::run_command(cmd);
}

struct Entry {
  bool directory = false;
  std::uintmax_t size = 0;
  fs::file_time_type mtime;
  bool operator==(const Entry&) const = default;
};

/// Every path under `dir` with its kind, size and modification time.
std::map<std::string, Entry> snapshot(const fs::path& dir) {
  std::map<std::string, Entry> out;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const fs::directory_entry& e = *it;
    Entry x;
    if (e.is_symlink()) {  // a dangling link or a loop has no size or time of its own to follow
      it.disable_recursion_pending();
      x.size = fs::read_symlink(e.path()).string().size();
      out[e.path().lexically_relative(dir).string()] = x;  // fs::relative would follow the link
      continue;
    }
    x.directory = e.is_directory();
    x.size = x.directory ? 0 : e.file_size();
    x.mtime = e.last_write_time();
    out[fs::relative(e.path(), dir).string()] = x;
  }
  return out;
}

std::string listing(const std::map<std::string, Entry>& s) {
  std::string out;
  for (const auto& [path, e] : s) out += "  " + path + (e.directory ? "/" : " (" + std::to_string(e.size) + " B)") + "\n";
  return out;
}

std::vector<std::string> message_lines(const std::string& output) {
  std::vector<std::string> lines;
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  return lines;
}

class BadInput : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("grainfit_bad_inputs_" + std::to_string(::getpid()) + "_" + GetParam().name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

TEST_P(BadInput, ExitsTwoWithOneClearMessageAndWritesNothing) {
  const Case& c = GetParam();
  Workspace w(dir_);
  const fs::path input = c.prepare(w);
  if (c.existing_output) {
    // An output folder from an earlier run, with a file dated in the past: a run that touched it
    // would change its mtime, size or the folder's listing.
    fs::create_directories(dir_ / "out" / "evaluations");
    write_text(dir_ / "out" / "summary.txt", "an earlier run's summary\n");
    write_text(dir_ / "out" / "evaluations" / "old.json", "{}\n");
    const auto past = fs::file_time_type::clock::now() - std::chrono::hours(24);
    for (const char* f : {"out/summary.txt", "out/evaluations/old.json", "out/evaluations", "out"})
      fs::last_write_time(dir_ / f, past);
  }
  ASSERT_FALSE(::testing::Test::HasFailure()) << "the fixture could not be made";
  const auto before = snapshot(dir_);
  const Outcome o = run(c.tool, input, c.args);
  const auto after = snapshot(dir_);

  EXPECT_EQ(o.status, 2) << o.output;
  const std::vector<std::string> lines = message_lines(o.output);
  ASSERT_EQ(lines.size(), 1u) << "expected exactly one message line, got:\n" << o.output;
  const std::string& m = lines.front();
  if (std::getenv("GRAINFIT_SHOW_MESSAGES")) std::printf("  %s\n", m.c_str());
  EXPECT_TRUE(m.starts_with(c.tool == Tool::kDem ? "dem: " : "calibrate: ")) << m;
  for (const std::string& fragment : c.expect)
    EXPECT_NE(m.find(fragment), std::string::npos) << "message lacks '" << fragment << "':\n" << m;
  EXPECT_TRUE(before == after) << "files changed.\nbefore:\n" << listing(before) << "after:\n" << listing(after);
}

INSTANTIATE_TEST_SUITE_P(Table, BadInput, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

TEST(BadInputTable, HoldsAtLeastFortyDistinctCases) {
  const auto all = cases();
  EXPECT_GE(all.size(), 40u);
  std::map<std::string, int> names;
  for (const Case& c : all) EXPECT_EQ(++names[c.name], 1) << "duplicate case name " << c.name;
}

TEST(BadInputTable, FixtureLinesAreWhereTheTableSaysTheyAre) {
  // The line-based cases replace lines by number; if a fixture changes, say so here rather than
  // let a case test something else.
  const std::string twin = read_text(kTwin / "drained_200kPa.csv");
  EXPECT_EQ(line_of(twin, kTwinHeaderLine), "eps_a_pct,q_kPa,eps_v_pct");
  EXPECT_EQ(line_of(twin, kTwinFirstData), "0.000,0.000,0.0000");
  EXPECT_EQ(line_of(twin, 2).rfind("# Pc_kPa: 200;", 0), 0u);
  EXPECT_EQ(line_of(read_text(kTwin / "drained_400kPa.csv"), kTwinFirstData + 4).rfind("0.401,", 0), 0u);
  const std::string stdb = read_text(kKarlsruhe / kStdbName);
  EXPECT_EQ(line_of(stdb, kStdbPsdFirst), "1,,0.0631,1.53");
  EXPECT_EQ(line_of(stdb, kStdbTmd3Row).rfind("TMD3,,triaxial compression,drained", 0), 0u);
  EXPECT_EQ(line_of(stdb, kStdbDataHeader), "test_id,eps_a[%],eps_v[%],sigma_r[kPa],sigma_v[kPa]");
  EXPECT_EQ(line_of(stdb, kStdbTmd3Data), "TMD3,0,0,200.98,203.48");
}

}  // namespace
