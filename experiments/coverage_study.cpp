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
//   mpirun -np K coverage_study ...   (the seeds' calibrations spread over K − 1 workers)
//
// Writes <out>/truth/*.csv (the synthetic tests), <out>/runs/seed<k>/ (each calibration's report),
// <out>/coverage.csv (one row per seed and parameter) and <out>/summary.md. Evaluations are
// cached, so a rerun costs nothing. Exit status: 0 done, 1 a run failed, 2 bad input.
#include <CLI/CLI.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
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
#include "grainfit/calibrate/mpi_pool.hpp"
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

// One independent case of the study: the calibration from sample seed `seed`, into
// <out>/runs/seed<k>/. Its rows: the fitted value and interval of every parameter.
Result<std::vector<Row>> calibrate_seed(const Options& o, const Truth& truth, const fs::path& out, int seed) {
  std::vector<Row> rows;
  const fs::path dir = out / "runs" / ("seed" + std::to_string(seed));
  fs::create_directories(dir);
  std::ofstream(dir / "sand.json") << sand_json(o, seed).dump(2);
  auto config = load_calibration_config((dir / "sand.json").string());
  if (!config.ok()) return config.status();
  std::fprintf(stderr, "coverage_study: calibration %d of %d (sample seed %d)\n", seed, o.seeds, seed);
  Evaluator e(config.value(), config.value().output_dir + "/evaluations");
  auto result = run_calibration(config.value(), e);
  if (!result.ok()) return Status::Error(result.status().code(), "seed " + std::to_string(seed) + ": " + result.status().message());
  RunInfo info;
  if (Status s = write_report(config.value(), result.value(), e, info); !s) return s;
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
  return rows;
}

// A case's rows as a message of the MPI pool (doubles as their bit patterns: exact), or its error.
std::string rows_to_text(const Result<std::vector<Row>>& rows) {
  nlohmann::json j;
  if (!rows.ok()) {
    j["error"] = rows.status().message();
    j["code"] = static_cast<int>(rows.status().code());
    return j.dump();
  }
  j["rows"] = nlohmann::json::array();
  for (const Row& r : rows.value())
    j["rows"].push_back({r.seed, r.parameter, std::bit_cast<std::uint64_t>(r.truth), std::bit_cast<std::uint64_t>(r.value),
                         std::bit_cast<std::uint64_t>(r.sd), r.determined});
  return j.dump();
}

Result<std::vector<Row>> rows_from_text(const std::string& text) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.contains("error"))
      return Status::Error(static_cast<ErrorCode>(j.at("code").get<int>()), j.at("error").get<std::string>());
    std::vector<Row> rows;
    for (const auto& r : j.at("rows"))
      rows.push_back({r.at(0).get<int>(), r.at(1).get<std::string>(), std::bit_cast<double>(r.at(2).get<std::uint64_t>()),
                      std::bit_cast<double>(r.at(3).get<std::uint64_t>()), std::bit_cast<double>(r.at(4).get<std::uint64_t>()),
                      r.at(5).get<bool>()});
    return rows;
  } catch (const std::exception& e) {
    return Status::Error(ErrorCode::kIo, std::string("a worker's rows could not be read: ") + e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  MpiPool pool(&argc, &argv);  // a pool of one unless launched by mpirun or srun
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
    const int code = pool.rank() == 0 ? app.exit(e) : e.get_exit_code();
    return code == 0 ? 0 : 2;
  }
  const Truth truth;
  const fs::path out(o.out);
  if (pool.distributed()) o.parallel = 1;  // the ranks are the parallelism: one core each
  // Rank 0 makes the synthetic tests first; the workers wait for it, then take seeds.
  bool truth_ok = true;
  if (pool.rank() == 0) {
    if (Status s = make_truth(o, truth, out / "truth"); !s) {
      std::fprintf(stderr, "coverage_study: %s\n", s.message().c_str());
      truth_ok = false;
    }
  }
  if (!pool.agree(truth_ok)) return 1;
  if (pool.rank() != 0) {
    pool.serve([&](const std::string& job) { return rows_to_text(calibrate_seed(o, truth, out, std::stoi(job))); });
    return 0;
  }
  pool.open();
  // Under mpirun the seeds are the pool's jobs: each worker runs whole calibrations (one core
  // each), rank 0 collects their rows. The per-seed folders are written by whichever rank ran
  // the seed, so several nodes need a shared file system for them (the rows come back anyway).
  std::vector<Result<std::vector<Row>>> per_seed;
  if (pool.distributed()) {
    std::vector<std::string> jobs;
    for (int seed = 1; seed <= o.seeds; ++seed) jobs.push_back(std::to_string(seed));
    std::fprintf(stderr, "coverage_study: %d calibrations over %d MPI workers\n", o.seeds, pool.size() - 1);
    for (const std::string& text : pool.run(jobs, [&](std::size_t j, const std::string&) {
           std::fprintf(stderr, "coverage_study: calibration %zu of %d done\n", j + 1, o.seeds);
         }))
      per_seed.push_back(rows_from_text(text));
  } else {
    for (int seed = 1; seed <= o.seeds; ++seed) {
      per_seed.push_back(calibrate_seed(o, truth, out, seed));
      if (!per_seed.back().ok()) break;
    }
  }
  std::vector<Row> rows;
  for (const auto& r : per_seed) {
    if (!r.ok()) {
      std::fprintf(stderr, "coverage_study: %s\n", r.status().message().c_str());
      return r.status().code() == ErrorCode::kInvalidArgument ? 2 : 1;
    }
    rows.insert(rows.end(), r.value().begin(), r.value().end());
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
