// coverage_study: do calibrate's stated intervals cover the truth? (issue 11, item 8)
//
// A synthetic sand is made with grainfit itself: known contact parameters (ηr, φc), two
// densities (a loose group compacted with adhesion σA, a dense one lubricated to φc,comp), two
// pressures each, every test from its own sample seed. The sand is then calibrated from K
// independent sample seeds at a cheap fidelity, and for every parameter the study counts how
// often truth ∈ fitted ± 1 sd (the interval calibrate states; about 68 % if it is honest) and
// ± 2 sd (about 95 %), and how often the parameter was reported as determined.
//
//   coverage_study [--seeds 8] [--n 1000] [--inertia 1e-2] [--parallel 2] [--out experiments/results/coverage]
//
// Writes <out>/truth/*.csv (the synthetic tests), <out>/runs/seed<k>/ (each calibration's report),
// <out>/coverage.csv (one row per seed and parameter) and <out>/summary.md. Evaluations are
// cached, so a rerun costs nothing. Exit status: 0 done, 1 a run failed, 2 bad input.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "grainfit/calibrate/config.hpp"
#include "grainfit/calibrate/evaluator.hpp"
#include "grainfit/calibrate/report.hpp"
#include "grainfit/calibrate/stages.hpp"

using namespace grainfit;
using namespace grainfit::calibrate;
namespace fs = std::filesystem;

namespace {

// The synthetic sand: the Table 2 stiffnesses, contact parameters away from calibrate's start
// values (ηr from stage 1's first points, φc from 30°), so that a fit must move to find them.
struct Truth {
  double eta_r = 0.3, phi_c_deg = 26;
  double sigmaA_kPa = 100;       ///< loose group: adhesion during compaction (σA/Pc = 0.5-1)
  double phi_c_comp_deg = 10;    ///< dense group: lubrication
  std::vector<double> Pc_kPa{100, 200};
  double eps_a_max_pct = 30;
};

struct Options {
  int seeds = 8;
  std::size_t n = 1000;
  double inertia = 1e-2;
  int parallel = 2;
  std::string out = "experiments/results/coverage";
};

std::string num(double v, const char* f = "%.6g") {
  if (!std::isfinite(v)) return "nan";
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

CalibrationConfig base_config(const Options& o) {
  CalibrationConfig c;
  c.sample.n_particles = o.n;
  c.sample.radius_min_m = 0.014;
  c.sample.radius_max_m = 0.026;
  c.sample.density_kg_m3 = 2650;
  c.fixed.Ec_Pa = 2e8;
  c.fixed.alpha_s = 0.2;
  c.fixed.alpha_r = 7.5;
  c.fidelity.n_particles = o.n;
  c.fidelity.inertia_number = o.inertia;
  c.optimiser.parallel = o.parallel;
  return c;
}

// Runs the truth and writes one grainfit CSV per (group, pressure), as a laboratory would hand
// them over: log strains (the model's own), n0, the source.
Status make_truth(const Options& o, const Truth& truth, const fs::path& dir) {
  fs::create_directories(dir);
  CalibrationConfig c = base_config(o);
  Evaluator e(c, (dir / "evaluations").string());
  std::vector<LabTest> stubs;
  std::vector<EvalRequest> reqs;
  std::vector<std::string> names;
  std::uint64_t seed = 101;
  for (const char* group : {"loose", "dense"})
    for (double pc : truth.Pc_kPa) {
      LabTest t;
      t.kind = "drained";
      t.Pc_kPa = pc;
      t.eps_a_max_pct = truth.eps_a_max_pct;
      t.strain_measure = StrainMeasure::kLog;
      stubs.push_back(t);
      names.push_back(std::string(group) + "_" + num(pc, "%.0f") + "kPa");
    }
  for (std::size_t k = 0; k < stubs.size(); ++k) {
    const bool loose = names[k].rfind("loose", 0) == 0;
    EvalRequest r;
    r.test = &stubs[k];
    r.seed = seed++;
    r.stage = "truth";
    // σA = k·σA,max with k = 1; φc,comp = the knob's minimum with k = −1.
    r.knob.sigmaA_max_kPa = truth.sigmaA_kPa;
    r.knob.phi_c_comp_min_deg = truth.phi_c_comp_deg;
    r.params = {truth.eta_r, loose ? 1.0 : -1.0, truth.phi_c_deg};
    reqs.push_back(r);
  }
  const std::vector<EvalResult> res = e.run(reqs);
  for (std::size_t k = 0; k < res.size(); ++k) {
    if (!res[k].ok) return Status::Error(ErrorCode::kNotConverged, "truth run " + names[k] + " failed: " + res[k].error);
    std::ofstream f(dir / (names[k] + ".csv"));
    f << "# test: drained triaxial compression (synthetic: grainfit at known parameters, coverage_study)\n";
    f << "# Pc_kPa: " << num(stubs[k].Pc_kPa) << "; n0: " << num(res[k].n0, "%.5f") << "\n";
    f << "# model: eta_r " << truth.eta_r << ", phi_c_deg " << truth.phi_c_deg << ", sigmaA_kPa "
      << (names[k][0] == 'l' ? truth.sigmaA_kPa : 0) << ", phi_c_comp_deg "
      << (names[k][0] == 'l' ? truth.phi_c_deg : truth.phi_c_comp_deg) << "; N " << o.n << ", seed " << reqs[k].seed
      << ", I " << o.inertia << "\n";
    f << "# strain: log (the model's own: eps_a = -ln(H/H0), eps_v = -ln(V/V0))\n";
    f << "# source: experiments/coverage_study.cpp (made by grainfit; no laboratory data)\n";
    f << "eps_a_pct,q_kPa,eps_v_pct\n";
    for (std::size_t i = 0; i < res[k].eps_a_pct.size(); ++i)
      f << num(res[k].eps_a_pct[i], "%.4f") << ',' << num(res[k].q_kPa[i], "%.4f") << ','
        << num(res[k].eps_v_pct[i], "%.5f") << '\n';
    if (!f) return Status::Error(ErrorCode::kIo, "cannot write " + (dir / (names[k] + ".csv")).string());
  }
  return Status::Ok();
}

nlohmann::json sand_json(const Options& o, int seed) {
  nlohmann::json j;
  j["sample"] = {{"n_particles", o.n}, {"radius_range_m", {0.014, 0.026}}, {"density_kg_m3", 2650}, {"seed", seed}};
  j["fixed"] = {{"Ec_kPa", 2e5}, {"alpha_s", 0.2}, {"alpha_r", 7.5}};
  j["fit"] = {{"eta_r", {0.0, 1.0}}, {"sigmaA_kPa", {0, 400}}, {"phi_c_comp_deg", {5, 30}}, {"phi_c_deg", {15, 40}}};
  j["groups"] = {{"loose", {{"preparation", "auto"}}}, {"dense", {{"preparation", "auto"}}}};
  j["tests"] = {
      {{"file", "../../truth/loose_200kPa.csv"}, {"group", "loose"}, {"role", "calibration"}},
      {{"file", "../../truth/dense_200kPa.csv"}, {"group", "dense"}, {"role", "calibration"}},
      {{"file", "../../truth/loose_100kPa.csv"}, {"group", "loose"}, {"role", "validation"}},
      {{"file", "../../truth/dense_100kPa.csv"}, {"group", "dense"}, {"role", "validation"}}};
  j["residuals"] = {{"residual_from_pct", 25}, {"strain_range_pct", {0, 30}}};
  j["fidelity"] = {{"inertia_number", o.inertia}, {"uncertainty_seeds", 2}};
  j["optimiser"] = {{"parallel", o.parallel}};
  j["output"] = "out";
  return j;
}

struct Row {
  int seed = 0;
  std::string parameter;
  double truth = 0, value = std::nan(""), sd = std::nan("");
  bool determined = false;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"coverage_study: do calibrate's intervals cover known parameters of a synthetic sand?"};
  app.add_option("--seeds", o.seeds, "independent calibrations (sample seeds 1..K)")->check(CLI::Range(1, 100));
  app.add_option("--n", o.n, "spheres per sample")->check(CLI::Range(std::size_t{100}, std::size_t{100000}));
  app.add_option("--inertia", o.inertia, "inertia number of the shear")->check(CLI::Range(1e-5, 0.1));
  app.add_option("--parallel", o.parallel, "DEM runs at once")->check(CLI::Range(1, 256));
  app.add_option("--out", o.out, "output folder");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const Truth truth;
  const fs::path out(o.out);
  if (Status s = make_truth(o, truth, out / "truth"); !s) {
    std::fprintf(stderr, "coverage_study: %s\n", s.message().c_str());
    return 1;
  }
  std::vector<Row> rows;
  for (int seed = 1; seed <= o.seeds; ++seed) {
    const fs::path dir = out / "runs" / ("seed" + std::to_string(seed));
    fs::create_directories(dir);
    std::ofstream(dir / "sand.json") << sand_json(o, seed).dump(2);
    auto config = load_calibration_config((dir / "sand.json").string());
    if (!config.ok()) {
      std::fprintf(stderr, "coverage_study: %s\n", config.status().message().c_str());
      return 2;
    }
    std::fprintf(stderr, "coverage_study: calibration %d of %d (sample seed %d)\n", seed, o.seeds, seed);
    Evaluator e(config.value(), config.value().output_dir + "/evaluations");
    auto result = run_calibration(config.value(), e);
    if (!result.ok()) {
      std::fprintf(stderr, "coverage_study: seed %d: %s\n", seed, result.status().message().c_str());
      return 1;
    }
    RunInfo info;
    if (Status s = write_report(config.value(), result.value(), e, info); !s) {
      std::fprintf(stderr, "coverage_study: %s\n", s.message().c_str());
      return 1;
    }
    const CalibrationResult& r = result.value();
    for (const ParameterAssessment& a : r.parameters) {
      Row row;
      row.seed = seed;
      row.parameter = a.name;
      row.value = a.value;
      row.sd = a.sigma;
      row.determined = a.determined;
      if (a.name == "eta_r") row.truth = truth.eta_r;
      else if (a.name == "phi_c_deg") row.truth = truth.phi_c_deg;
      else continue;
      rows.push_back(row);
    }
    // The groups' preparations in physical units: the knob's interval through its local mapping.
    for (const GroupFit& g : r.groups) {
      const ParameterAssessment* a = nullptr;
      for (const ParameterAssessment& p : r.parameters)
        if (p.name == "knob[" + g.name + "]") a = &p;
      Row row;
      row.seed = seed;
      row.determined = a && a->determined;
      if (g.name == "loose") {
        row.parameter = "sigmaA_kPa[loose]";
        row.truth = truth.sigmaA_kPa;
        row.value = g.preparation.sigmaA_kPa;
        if (a && std::isfinite(a->sigma)) row.sd = a->sigma * g.knob.sigmaA_max_kPa;
      } else {
        row.parameter = "phi_c_comp_deg[dense]";
        row.truth = truth.phi_c_comp_deg;
        row.value = g.preparation.phi_c_comp_deg;
        if (a && std::isfinite(a->sigma)) row.sd = a->sigma * (r.phi_c_deg - g.knob.phi_c_comp_min_deg);
      }
      rows.push_back(row);
    }
  }
  std::ofstream csv(out / "coverage.csv");
  csv << "seed,parameter,truth,value,sd,determined,covered_1sd,covered_2sd\n";
  struct Tally {
    int n = 0, determined = 0, with_sd = 0, c1 = 0, c2 = 0, det_with_sd = 0, dc1 = 0, dc2 = 0;
    std::vector<double> err;
  };
  std::map<std::string, Tally> tally;
  for (const Row& r : rows) {
    const bool c1 = std::isfinite(r.sd) && std::abs(r.value - r.truth) <= r.sd;
    const bool c2 = std::isfinite(r.sd) && std::abs(r.value - r.truth) <= 2 * r.sd;
    csv << r.seed << ',' << r.parameter << ',' << num(r.truth) << ',' << num(r.value) << ',' << num(r.sd) << ','
        << r.determined << ',' << c1 << ',' << c2 << '\n';
    Tally& t = tally[r.parameter];
    ++t.n;
    t.determined += r.determined;
    if (std::isfinite(r.sd)) ++t.with_sd, t.c1 += c1, t.c2 += c2;
    if (r.determined && std::isfinite(r.sd)) ++t.det_with_sd, t.dc1 += c1, t.dc2 += c2;
    t.err.push_back(r.value - r.truth);
  }
  std::ofstream md(out / "summary.md");
  md << "| parameter | truth | calibrations | reported determined | truth within ±1 sd | within ±2 sd | "
        "of the determined: ±1 sd, ±2 sd | mean error | rms error | mean stated sd |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, t] : tally) {
    double m = 0, q = 0;
    for (double e : t.err) m += e / t.err.size(), q += e * e / t.err.size();
    double truth_value = 0;
    for (const Row& r : rows)
      if (r.parameter == name) truth_value = r.truth;
    double sd_mean = 0;
    int sd_n = 0;
    for (const Row& r : rows)
      if (r.parameter == name && std::isfinite(r.sd)) sd_mean += r.sd, ++sd_n;
    md << "| " << name << " | " << num(truth_value) << " | " << t.n << " | " << t.determined << " | " << t.c1 << " of "
       << t.with_sd << " | " << t.c2 << " of " << t.with_sd << " | " << t.dc1 << ", " << t.dc2 << " of " << t.det_with_sd
       << " | " << num(m, "%+.3g") << " | " << num(std::sqrt(q), "%.3g") << " | "
       << num(sd_n ? sd_mean / sd_n : std::nan(""), "%.3g") << " |\n";
  }
  md << "\n(N = " << o.n << ", I = " << o.inertia << ", " << o.seeds
     << " independent sample seeds; an honest ±1 sd covers about 68 % of the time, ±2 sd about 95 %)\n";
  std::fprintf(stderr, "coverage_study: wrote %s/{coverage.csv,summary.md}\n", o.out.c_str());
  std::ifstream in(out / "summary.md");
  std::stringstream ss;
  ss << in.rdbuf();
  std::printf("%s", ss.str().c_str());
  return 0;
}
