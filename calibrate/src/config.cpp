#include "grainfit/calibrate/config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "grainfit/calibrate/strain_measure.hpp"
#include "grainfit/config/json_reader.hpp"
#include "grainfit/scene/scene.hpp"

namespace grainfit::calibrate {
namespace fs = std::filesystem;
using config::ObjectReader;
using config::Range;

namespace {


Bounds read_bounds(ObjectReader& r, std::string_view key, Bounds fallback, Range allowed) {
  if (!r.has(key)) return fallback;
  const auto v = r.interval(key, allowed);
  return {v[0], v[1]};
}

// Replicates averaged on a 0.1 % grid up to the strain every replicate reaches.
void average_replicates(LabTest& t) {
  double top = 1e300;
  for (const Curve& c : t.replicates) top = std::min(top, c.eps_a_pct.back());
  t.eps_a_max_pct = top;
  if (t.replicates.size() == 1) {
    // One curve: its own points, not a resampling. A copy of the file in another strain measure
    // then holds the very same states, and compares exactly as the original does.
    const Curve& c = t.replicates.front();
    t.eps_a_pct = c.eps_a_pct;
    t.q_kPa = c.q_kPa;
    t.eps_v_pct = c.eps_v_pct;
    t.p_kPa = c.p_kPa;
    t.sigma3_kPa = c.sigma3_kPa;
    return;
  }
  std::vector<double> grid;
  for (double e = 0; e <= top + 1e-9; e += 0.1) grid.push_back(e);
  auto mean_of = [&](auto member) {
    std::vector<double> sum(grid.size(), 0.0);
    std::vector<int> count(grid.size(), 0);
    for (const Curve& c : t.replicates) {
      const std::vector<double>& y = c.*member;
      if (y.empty()) continue;
      const std::vector<double> v = resample(c.eps_a_pct, y, grid);
      for (std::size_t k = 0; k < grid.size(); ++k)
        if (std::isfinite(v[k])) sum[k] += v[k], ++count[k];
    }
    std::vector<double> out(grid.size(), std::nan(""));
    bool any = false;
    for (std::size_t k = 0; k < grid.size(); ++k)
      if (count[k]) out[k] = sum[k] / count[k], any = true;
    return any ? out : std::vector<double>{};
  };
  t.q_kPa = mean_of(&Curve::q_kPa);
  t.eps_v_pct = mean_of(&Curve::eps_v_pct);
  t.p_kPa = mean_of(&Curve::p_kPa);
  // The measured σ3 only when every replicate gives it: a mean of measured and assumed values
  // would be neither.
  bool all_sigma3 = true;
  for (const Curve& c : t.replicates) all_sigma3 = all_sigma3 && !c.sigma3_kPa.empty();
  if (all_sigma3) t.sigma3_kPa = mean_of(&Curve::sigma3_kPa);
  t.eps_a_pct = grid;
}

// Relative density before shearing from the database programme: Dr_0 when given, otherwise from
// e0 and the material's e_max and e_min.
std::optional<double> database_relative_density(const std::string& file, const std::string& test_id) {
  if (test_id.empty() || !is_stdb_file(file)) return std::nullopt;
  auto mat = load_stdb(file);
  if (!mat.ok()) return std::nullopt;
  const StdbTest* t = mat.value().find_test(test_id);
  if (!t) return std::nullopt;
  if (t->Dr0_pct) return *t->Dr0_pct;
  const auto emax = mat.value().index("e_max"), emin = mat.value().index("e_min");
  if (t->e0 && emax && emin && *emax > *emin) return 100 * (*emax - *t->e0) / (*emax - *emin);
  return std::nullopt;
}

LabTest read_test(ObjectReader& r, const fs::path& base) {
  LabTest t;
  std::vector<std::string> files;
  if (r.has("files")) files = r.string_list("files", 1);
  else files.push_back(r.string("file"));
  const std::string test_id = r.string_or("test_id", "");
  if (!r.ok()) return t;
  const char* file_key = r.has("files") ? "files" : "file";
  double dr = 0;
  int dr_count = 0;
  for (const std::string& f : files) {
    const fs::path p = fs::path(f).is_absolute() ? fs::path(f) : base / f;
    auto curve = load_curve(p.lexically_normal().string(), test_id);
    if (!curve.ok()) {
      r.fail(file_key, "could not be loaded: " + curve.status().message());
      return t;
    }
    if (auto d = database_relative_density(curve.value().file, test_id)) dr += *d, ++dr_count;
    t.replicates.push_back(std::move(curve).value());
  }
  const Curve& first = t.replicates.front();
  t.kind = first.kind;
  t.strain_measure = first.strain_measure;
  t.name = test_id.empty() ? fs::path(first.file).stem().string() : test_id;
  double pc = 0, n0 = 0, e0 = 0;
  int n0_count = 0, e0_count = 0;
  for (const Curve& c : t.replicates) {
    if (c.kind != t.kind) r.fail(file_key, "mixes drained and undrained replicates");
    if (c.strain_measure != t.strain_measure)
      r.fail(file_key, "mixes strain measures: " + c.file + " is " + std::string(measure_name(c.strain_measure)) +
                           ", " + first.file + " is " + std::string(measure_name(t.strain_measure)) +
                           " (convert one, or say '# strain: ...' in both)");
    if (std::abs(c.Pc_kPa - first.Pc_kPa) > 0.05 * first.Pc_kPa)
      r.fail(file_key, "replicates must share Pc within 5 % (" + std::to_string(c.Pc_kPa) + " vs " +
                           std::to_string(first.Pc_kPa) + " kPa)");
    // Averaging makes a 0.1 % grid up to the common strain: a strain far beyond 100 % (a curve in
    // other units) would allocate without bound.
    if (!(c.eps_a_pct.back() > 0 && c.eps_a_pct.back() <= 100))
      r.fail(file_key, "holds a curve (" + c.file + ") whose axial strain ends at " + std::to_string(c.eps_a_pct.back()) +
                           " %; expected an end in (0, 100] % (eps_a_pct is a percentage)");
    pc += c.Pc_kPa;
    if (c.n0) n0 += *c.n0, ++n0_count;
    if (c.e0) e0 += *c.e0, ++e0_count;
  }
  if (!r.ok()) return t;
  t.Pc_kPa = pc / t.replicates.size();
  if (n0_count == static_cast<int>(t.replicates.size())) t.n0 = n0 / n0_count;
  if (e0_count == static_cast<int>(t.replicates.size())) t.e0 = e0 / e0_count;
  if (dr_count == static_cast<int>(t.replicates.size())) t.Dr_pct = dr / dr_count;
  average_replicates(t);
  return t;
}

PreparationKind preparation_of(const std::string& word) {
  if (word == "sigmaA_kPa") return PreparationKind::kAdhesion;
  if (word == "phi_c_comp_deg") return PreparationKind::kLubrication;
  if (word == "none") return PreparationKind::kNone;
  return PreparationKind::kAuto;
}

// Reads the tests: the list form ("tests" + "groups") or the single-test form of earlier
// versions ("calibration_test" + "validation_tests"), which is one group, "default".
void read_tests(ObjectReader& r, const nlohmann::json& doc, const fs::path& base, CalibrationConfig& c) {
  const bool listed = r.has("tests");
  if (listed && (r.has("calibration_test") || r.has("validation_tests"))) {
    r.fail("tests", "cannot be combined with 'calibration_test' or 'validation_tests' (use one form)");
    return;
  }
  if (!listed) {
    if (r.has("groups")) {
      r.fail("groups", "needs the 'tests' list form");
      return;
    }
    c.groups.push_back({});
    c.groups.back().name = "default";
    ObjectReader t = r.object("calibration_test");
    c.tests.push_back(read_test(t, base));
    if (r.has("validation_tests"))
      for (ObjectReader& v : r.objects("validation_tests")) {
        c.tests.push_back(read_test(v, base));
        c.tests.back().role = TestRole::kValidation;
      }
    return;
  }
  // Groups first, in the file's order, so that a test naming another group is an error that
  // lists the declared ones.
  if (r.has("groups")) {
    ObjectReader groups = r.object("groups");
    if (groups.ok() && doc.at("groups").empty()) groups.fail("", "declares no group");
    if (groups.ok())
      for (const auto& item : doc.at("groups").items()) {
        ObjectReader g = groups.object(item.key());
        const std::string prep =
            g.choice_or("preparation", "auto", {"auto", "sigmaA_kPa", "phi_c_comp_deg", "none"});
        if (!g.ok()) return;
        c.groups.push_back({});
        c.groups.back().name = item.key();
        c.groups.back().preparation = preparation_of(prep);
      }
  }
  const bool declared = !c.groups.empty();
  for (ObjectReader& t : r.objects("tests", 1)) {
    LabTest test = read_test(t, base);
    const std::string group = t.string_or("group", declared ? "" : "default");
    const std::string role = t.choice_or("role", "calibration", {"calibration", "validation"});
    if (!r.ok()) return;
    test.role = role == "validation" ? TestRole::kValidation : TestRole::kCalibration;
    std::size_t g = c.groups.size();
    for (std::size_t k = 0; k < c.groups.size(); ++k)
      if (c.groups[k].name == group) g = k;
    if (g == c.groups.size()) {
      if (declared) {
        std::string names;
        for (const DensityGroup& d : c.groups) names += (names.empty() ? "'" : ", '") + d.name + "'";
        t.fail("group", "is not declared in 'groups' (declared: " + names + ")");
        return;
      }
      c.groups.push_back({});
      c.groups.back().name = group;
    }
    test.group = g;
    c.tests.push_back(std::move(test));
  }
}

// Each group's tests, reference pressure and density; the rules that span tests and groups.
void link_groups(ObjectReader& r, CalibrationConfig& c) {
  for (std::size_t k = 0; k < c.tests.size(); ++k) c.groups[c.tests[k].group].tests.push_back(k);
  const std::string where = r.has("tests") ? "groups" : "calibration_test";
  for (DensityGroup& g : c.groups) {
    if (g.tests.empty()) {
      r.fail(where, "group '" + g.name + "' has no test (give it one in 'tests' or remove it)");
      return;
    }
    double n0 = 0, dr = 0;
    std::size_t n0_count = 0, dr_count = 0;
    for (std::size_t k : g.tests) {
      const LabTest& t = c.tests[k];
      if (t.calibration() && !g.has_calibration_tests) {
        g.has_calibration_tests = true;
        g.reference_Pc_kPa = t.Pc_kPa;
      }
      if (t.n0) n0 += *t.n0, ++n0_count;
      if (t.Dr_pct) dr += *t.Dr_pct, ++dr_count;
    }
    if (!g.has_calibration_tests) g.reference_Pc_kPa = c.tests[g.tests.front()].Pc_kPa;
    if (n0_count == g.tests.size()) g.n0 = n0 / n0_count;
    if (dr_count == g.tests.size()) g.Dr_pct = dr / dr_count;
  }
}

}  // namespace

std::vector<std::size_t> CalibrationConfig::calibration_tests() const {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < tests.size(); ++k)
    if (tests[k].calibration()) out.push_back(k);
  return out;
}

std::vector<std::size_t> CalibrationConfig::validation_tests() const {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < tests.size(); ++k)
    if (!tests[k].calibration()) out.push_back(k);
  return out;
}

const char* preparation_name(PreparationKind k) {
  switch (k) {
    case PreparationKind::kAdhesion: return "sigmaA_kPa";
    case PreparationKind::kLubrication: return "phi_c_comp_deg";
    case PreparationKind::kNone: return "none";
    case PreparationKind::kAuto: break;
  }
  return "auto";
}

const char* density_measure_name(DensityMeasure m) {
  return m == DensityMeasure::kPorosity ? "n0" : "relative_density";
}

void apply_quick_preset(CalibrationConfig& c) {
  c.fidelity.n_particles = std::min<std::size_t>(c.fidelity.n_particles, 300);
  c.fidelity.inertia_number = std::max(c.fidelity.inertia_number, 1e-2);
  c.fidelity.uncertainty_seeds = std::min(c.fidelity.uncertainty_seeds, 1);  // fewer, never more: 0 stays 0
  c.fidelity.compaction_strain_rate_per_s = 0;  // the fast default protocol: a slow one is 10× the steps
  c.fidelity.size_check_n_particles = 0;
}

Result<CalibrationConfig> load_calibration_config(const std::string& path) {
  auto json = config::read_json_file(path);
  if (!json.ok()) return json.status();
  const nlohmann::json& doc = json.value();
  ObjectReader r(doc, path);
  CalibrationConfig c;
  c.file = path;
  c.source_text = doc.dump(2);
  const fs::path base = fs::path(path).parent_path();

  // Tests first: the sample may take its gradation from the first calibration test's file.
  read_tests(r, doc, base, c);
  if (r.ok()) link_groups(r, c);
  if (r.ok() && c.calibration_tests().empty())
    r.fail(r.has("tests") ? "tests" : "calibration_test", "holds no test with role 'calibration'");
  {
    ObjectReader s = r.object("sample");
    if (s.boolean_or("gradation_from_calibration_test", false)) {
      SampleOptions so;
      so.n_particles = static_cast<std::size_t>(s.integer_or("n_particles", 2000, 2, 5'000'000));
      so.density_kg_m3 = s.number_or("density_kg_m3", 2650, Range::open(0, 1e5));
      so.seed = static_cast<std::uint64_t>(s.integer_or("seed", 1, 0, std::int64_t{1} << 62));
      so.truncate_fine_pct = s.number_or("truncate_fine_pct", 3, Range::closed_open(0, 45));
      so.truncate_coarse_pct = s.number_or("truncate_coarse_pct", 3, Range::closed_open(0, 45));
      so.length_scale = s.number_or("length_scale", 1, Range::open(0, 1e6));
      if (s.ok()) {
        const auto cal = c.calibration_tests();
        const std::string f = cal.empty() ? "" : c.tests[cal.front()].replicates.front().file;
        auto mat = load_stdb(f);
        if (!mat.ok() || mat.value().psd.size() < 2)
          s.fail("gradation_from_calibration_test", "needs a Sand Triaxial Test Database file with a gradation");
        else
          for (const auto& g : mat.value().psd) so.gradation.push_back({g.diameter_mm * 1e-3, g.finer_pct});
      }
      if (s.ok())
        if (Status st = so.validate(); !st) s.fail("gradation_from_calibration_test", st.message());
      c.sample = so;
    } else {
      c.sample = read_sample(s);
    }
  }
  {
    ObjectReader f = r.object("fixed");
    c.fixed.Ec_Pa = 1e3 * f.number("Ec_kPa", Range::open_closed(0, kMaxModulus_kPa));
    c.fixed.alpha_s = f.number("alpha_s", Range::closed(0, 1e3));
    c.fixed.alpha_r = f.number("alpha_r", Range::closed(0, 1e3));
    c.fixed.alpha_tw = f.number_or("alpha_tw", 0, Range::closed(0, 1e3));
    c.fixed.fragile_adhesion = f.boolean_or("fragile_adhesion", true);
  }
  {
    ObjectReader f = r.object("fit");
    c.eta_r = read_bounds(f, "eta_r", c.eta_r, Range::closed(0, 10));
    c.phi_c_deg = read_bounds(f, "phi_c_deg", c.phi_c_deg, Range::open(0, 90));
    c.sigmaA_kPa = read_bounds(f, "sigmaA_kPa", c.sigmaA_kPa, Range::closed(0, 1e6));
    c.phi_c_comp_deg = read_bounds(f, "phi_c_comp_deg", c.phi_c_comp_deg, Range::closed_open(0, 90));
    c.collapse_scan_max_ratio = f.number_or("sigmaA_max_over_Pc", 2.0, Range::open_closed(0, 100));
  }
  if (auto res = r.optional_object("residuals")) {
    c.residual_from_pct = res->number_or("residual_from_pct", 25, Range::closed_open(0, 100));
    c.strain_range_pct = read_bounds(*res, "strain_range_pct", c.strain_range_pct, Range::closed(0, 100));
  }
  c.fidelity.n_particles = c.sample.n_particles;
  std::string n_key = "sample.n_particles";  // where the evaluations' particle number comes from
  if (auto f = r.optional_object("fidelity")) {
    if (f->has("n_particles")) n_key = "fidelity.n_particles";
    c.fidelity.n_particles =
        static_cast<std::size_t>(f->integer_or("n_particles", static_cast<std::int64_t>(c.sample.n_particles), 50, 5'000'000));
    c.fidelity.inertia_number = f->number_or("inertia_number", Fidelity{}.inertia_number, Range::open_closed(0, 0.1));
    c.fidelity.dt_safety = f->number_or("dt_safety", 0.8, Range::open_closed(0, 1));
    c.fidelity.uncertainty_seeds = static_cast<int>(f->integer_or("uncertainty_seeds", 2, 0, 20));
    c.fidelity.seeds_per_point = static_cast<int>(f->integer_or("seeds_per_point", 1, 1, 64));
    if (auto rate = f->optional_number("compaction_strain_rate_per_s", Range::open_closed(0, 100)))
      c.fidelity.compaction_strain_rate_per_s = *rate;
    c.fidelity.size_check_n_particles =
        static_cast<std::size_t>(f->integer_or("size_check_n_particles", 0, 0, 5'000'000));
  }
  if (auto o = r.optional_object("optimiser")) {
    // 0: automatic, 24 shear runs per calibration test plus the final runs.
    c.optimiser.max_evaluations = static_cast<int>(o->integer_or("max_evaluations", 0, 0, 10000));
    if (c.optimiser.max_evaluations > 0 && c.optimiser.max_evaluations < 4)
      o->fail("max_evaluations", "must be 0 (automatic) or at least 4");
    c.optimiser.phi0_tolerance_deg = o->number_or("phi0_tolerance_deg", 0.5, Range::above(0));
    c.optimiser.knob_tolerance = o->number_or("knob_tolerance", 0.05, Range::above(0));
    c.optimiser.phi_c_tolerance_deg = o->number_or("phi_c_tolerance_deg", 1.0, Range::above(0));
    c.optimiser.iterations = static_cast<int>(o->integer_or("iterations", 2, 1, 20));
    c.optimiser.parallel = static_cast<int>(o->integer_or("parallel", 2, 1, 256));
    c.optimiser.steady_phi_change_deg = o->number_or("steady_phi_change_deg", 1.0, Range::above(0));
    c.optimiser.steady_dilatancy = o->number_or("steady_dilatancy", 0.05, Range::above(0));
  }
  // Density measure: n0 when every test gives it (curves made by a sphere model), else the
  // laboratory relative density when every test gives it (a real sand, whose porosity spheres
  // cannot match).
  {
    bool all_n0 = true, all_dr = true;
    for (const LabTest& t : c.tests) all_n0 = all_n0 && t.n0.has_value(), all_dr = all_dr && t.Dr_pct.has_value();
    const std::string m = r.choice_or("density_measure", "auto", {"auto", "n0", "relative_density"});
    if (m == "n0" || (m == "auto" && !(all_dr && !all_n0))) c.density_measure = DensityMeasure::kPorosity;
    else c.density_measure = DensityMeasure::kRelativeDensity;
    if (m == "relative_density" && !all_dr)
      r.fail("density_measure", "needs a relative density for every test (database files give Dr_0, or e0 with e_max and e_min)");
  }
  if (auto ref = r.optional_object("reference")) {
    for (const char* k : {"eta_r", "phi_c_deg", "sigmaA_kPa", "phi_c_comp_deg", "n0"})
      if (auto v = ref->optional_number(k, Range::any())) c.reference.emplace_back(k, *v);
    c.reference_source = ref->string("source");
  }
  {
    const std::string out = r.string_or("output", "out");
    c.output_dir = (fs::path(out).is_absolute() ? fs::path(out) : base / out).lexically_normal().string();
    if (r.ok())
      if (const std::string problem = output_folder_problem(out.empty() ? out : c.output_dir); !problem.empty())
        r.fail("output", problem);
  }
  if (Status st = r.finish(); !st) return st;
  // Cross-field rules.
  auto bad = [&](const std::string& key, const std::string& what) {
    return Status::Invalid(path + ": key '" + key + "' " + what);
  };
  const bool listed = doc.contains("tests");
  auto test_key = [&](std::size_t k) {
    if (listed) return "tests[" + std::to_string(k) + "]";
    return k == 0 ? std::string("calibration_test") : "validation_tests[" + std::to_string(k - 1) + "]";
  };
  double top = 0;
  for (std::size_t k = 0; k < c.tests.size(); ++k) {
    const LabTest& t = c.tests[k];
    if (!t.calibration()) continue;
    if (!listed && !t.drained()) return bad(test_key(k), "must be a drained test (§4.1 uses φ0 and εv)");
    if (t.drained() && t.eps_v_pct.empty()) return bad(test_key(k), "needs eps_v_pct for the volumetric response");
    if (t.drained()) top = std::max(top, t.eps_a_max_pct);
  }
  if (top == 0) return bad(listed ? "tests" : "calibration_test", "needs a drained calibration test (§4.1 uses φ0 and εv)");
  if (c.residual_from_pct >= top)
    return bad("residuals.residual_from_pct", "= " + std::to_string(c.residual_from_pct) +
                                                  " must be below the largest strain of a drained calibration test, " +
                                                  std::to_string(top) + " %");
  if (c.phi_c_comp_deg.lo >= c.phi_c_deg.lo)
    return bad("fit.phi_c_comp_deg", "lower bound must be below the lower bound of phi_c_deg");
  // A cell too small for the sample would fail every DEM evaluation, after the output folder has
  // been made. The same estimate as load_scene's for dem: the cell at solid fraction 0.7 against
  // the minimum the neighbour list needs.
  {
    SampleOptions so = c.sample;
    so.n_particles = c.fidelity.n_particles;
    if (const std::string problem = cell_size_problem(so, SimulationOptions{}.skin_per_diameter); !problem.empty())
      return bad(n_key, problem);
  }
  return c;
}

}  // namespace grainfit::calibrate
