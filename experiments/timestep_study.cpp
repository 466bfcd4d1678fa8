// Time step: where it fails (issue 6). The paper (§2.2 and its appendix) argues that with
// rolling stiffness the critical step must include the rotational stiffness (eq. 20), and that a
// step taken from Kn alone leaves spurious angular velocities that hardly show in q.
//
// For each material (αs, αr) one sample is compacted isotropically to Pc with the safe step
// (eq. 20, safety 0.8). From copies of that state a short drained triaxial shear is run for
// each time step method (eq. 20, Kn only) and each ratio Δt/Δt_crit of that method. Every run
// is a row of summary.csv, diverged runs included; preparation.csv holds the critical steps of
// the prepared samples and series.csv the sampled curves (q, spin ratio against εa) of the
// Table 2 material, or of every material with --series-all 1.
//
//   timestep_study [--n 500] [--out experiments/results/timestep] [--threads 1]
//                  [--eps-a-pct 3] [--inertia 1e-2] [--seed 1] [--series-all 0]
//   mpirun -np K timestep_study ...   (the six materials spread over K − 1 workers)
#include <algorithm>
#include <cstdarg>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "grainfit/paths.hpp"
#include "grainfit/preparation.hpp"
#include "grainfit/sample.hpp"
#include "grainfit/timestep.hpp"
#ifdef GRAINFIT_STUDY_POOL
#include <nlohmann/json.hpp>

#include "grainfit/calibrate/mpi_pool.hpp"
#endif

using namespace grainfit;

namespace {

constexpr double kConfiningStress_Pa = 200e3;      // Pc of Table 2
constexpr double kSpinSampleEveryEps = 1e-4;       // axial strain between spin samples (30 per 0.3 %)
// The shear starts from rest, where rms|ω| and rms|v| are both residual noise: the mean spin
// ratio is taken once the first tenth of the axial strain has built the shear flow.
constexpr double kSpinWarmUpFraction = 0.1;
// q is compared at the end, at its peak, and averaged over the last third of the strain (the
// average smooths the stick-slip fluctuations of a fast shear, large without rolling resistance).
constexpr double kLateWindowFraction = 2.0 / 3.0;
const std::vector<double> kStepRatios{0.25, 0.5, 0.8, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0};
constexpr double kReferenceRatio = 0.25;           // the eq. 20 run every q error is measured against

struct Material {
  double alpha_s;
  double alpha_r;
  bool operator==(const Material&) const = default;
};
constexpr Material kTable2{0.2, 7.5};
// αs ∈ {0.2, 0.8} × αr ∈ {0, 1.25, 7.5}.
const std::vector<Material> kMaterials{{0.2, 0.0}, {0.2, 1.25}, kTable2, {0.8, 0.0}, {0.8, 1.25}, {0.8, 7.5}};

struct StudyOptions {
  std::size_t n_particles = 500;
  std::filesystem::path out_dir = "experiments/results/timestep";
  int threads = 1;
  double eps_a_max = 0.03;
  double inertia_number = 1e-2;  // I of the shear (§3): 1e-2 is fast, the study is about Δt
  std::uint64_t seed = 1;
  bool series_all = false;  // curves of every run, not only of the Table 2 material (≈ 1 MB)
};

// Table 2 with αs and αr replaced: Ec = 2e5 kPa, φc = 25°, ηr = 0.22, no adhesion.
ContactModel table2_like(const Material& material) {
  ContactModel model;
  model.Ec_Pa = 2e8;
  model.alpha_s = material.alpha_s;
  model.alpha_r = material.alpha_r;
  model.eta_r = 0.22;
  model.friction_angle_rad = deg_to_rad(25);
  model.sigmaA_Pa = 0;
  return model;
}

const char* method_name(TimestepMethod method) {
  return method == TimestepMethod::kEq20 ? "eq20" : "kn_only";
}

// How strongly the particles spin compared with how fast they move, both velocities being
// fluctuations (v is stored relative to the cell's affine field). In a stable shear rolling
// keeps rms|ω|·r̄ / rms|v| of order one; an unstable rotational mode (Δt above the rotational
// part of eq. 20) drives ω alone and the ratio grows. The paper (§2.2) expects the spurious
// spins on "few particles" first, so the fastest single surface speed max|ω|·r is kept too.
struct SpinMeasure {
  double rms_ratio = 0;       // rms|ω|·r̄ / rms|v|
  double particle_ratio = 0;  // max over particles of |ω|·r, over rms|v|
};

SpinMeasure measure_spin(const Particles& particles) {
  double sum_omega2 = 0, sum_v2 = 0, sum_radius = 0, fastest_surface_speed = 0;
  for (std::size_t b = 0; b < particles.size(); ++b) {
    const double omega2 = dot(particles.angular_velocity[b], particles.angular_velocity[b]);
    sum_omega2 += omega2;
    sum_v2 += dot(particles.velocity[b], particles.velocity[b]);
    sum_radius += particles.radius[b];
    fastest_surface_speed = std::max(fastest_surface_speed, std::sqrt(omega2) * particles.radius[b]);
  }
  const double n = static_cast<double>(particles.size());
  const double rms_v = std::sqrt(sum_v2 / n);
  if (rms_v == 0) return {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  return {std::sqrt(sum_omega2 / n) * (sum_radius / n) / rms_v, fastest_surface_speed / rms_v};
}

struct PreparedSample {
  Material material;
  Simulation sim;
  double porosity = 0;
  double coordination = 0;
  double dt_eq20_s = 0;             // eq. 20 critical step of the prepared state
  double dt_normal_only_s = 0;      // Kn-only estimate of the same state
  bool eq20_rotational = false;     // rotation (eq. 18) sets the eq. 20 bound
  std::uint64_t steps = 0;
  double wall_s = 0;
};

Result<PreparedSample> prepare(const Material& material, const StudyOptions& study) {
  SampleOptions sample_options;  // uniform radii 0.014-0.026 m, 2650 kg/m³ (the defaults, §3)
  sample_options.n_particles = study.n_particles;
  sample_options.radius_min_m = 0.014;
  sample_options.radius_max_m = 0.026;
  sample_options.density_kg_m3 = 2650;
  sample_options.seed = study.seed;
  auto cloud = make_cloud(sample_options);
  if (!cloud.ok()) return cloud.status();
  SimulationOptions sim_options;  // the safe step: eq. 20, safety 0.8
  sim_options.dt_safety = 0.8;
  sim_options.timestep_method = TimestepMethod::kEq20;
  sim_options.threads = study.threads;
  auto created = Simulation::create(cloud.value().particles, cloud.value().cell, table2_like(material), sim_options);
  if (!created.ok()) return created.status();
  PreparedSample prepared{material, std::move(created).value()};
  CompactionOptions compaction;
  compaction.Pc_Pa = kConfiningStress_Pa;
  auto result = prepare_sample(prepared.sim, compaction);
  if (!result.ok()) return result.status();
  const Simulation& sim = prepared.sim;
  const Measurements m = sim.measure();
  const CriticalTimestep eq20 = critical_timestep(sim.particles(), sim.cell(), sim.pairs(), sim.model());
  const CriticalTimestep normal_only =
      critical_timestep(sim.particles(), sim.cell(), sim.pairs(), sim.model(), TimestepMethod::kNormalOnly);
  prepared.porosity = m.porosity;
  prepared.coordination = m.coordination;
  prepared.dt_eq20_s = eq20.dt_critical_s;
  prepared.dt_normal_only_s = normal_only.dt_critical_s;
  prepared.eq20_rotational = eq20.rotational;
  prepared.steps = result.value().compaction_steps + result.value().release_steps;
  prepared.wall_s = result.value().wall_time_s;
  return prepared;
}

struct SeriesPoint {
  double eps_a = 0, q_Pa = 0, spin_ratio = 0, dt_over_eq20 = 0;
};

struct ShearRun {
  Material material;
  TimestepMethod method = TimestepMethod::kEq20;
  double step_ratio = 0;           // Δt / Δt_crit of the run's own method (its dt_safety)
  Status status;
  std::uint64_t steps = 0;
  double wall_s = 0;
  double dt_s = 0;                 // the step at the start of the shear
  double eps_a_reached = 0;
  double q_end_Pa = std::nan("");
  double q_peak_Pa = std::nan("");
  double q_late_mean_Pa = std::nan("");   // mean q over the last third of the axial strain
  double spin_ratio_end = std::nan("");
  double spin_ratio_max = std::nan("");
  double spin_ratio_mean = std::nan("");
  double particle_spin_max = std::nan("");  // max over the run of SpinMeasure::particle_ratio
  double dt_over_eq20_mean = std::nan("");  // the true ratio: Δt used / eq. 20 bound of the same state
  double dt_over_eq20_max = std::nan("");
  std::vector<SeriesPoint> series;
};

ShearRun shear(const PreparedSample& prepared, TimestepMethod method, double step_ratio, const StudyOptions& study) {
  ShearRun run;
  run.material = prepared.material;
  run.method = method;
  run.step_ratio = step_ratio;
  Simulation sim = prepared.sim;  // every run starts from the same prepared state
  SimulationOptions options = sim.options();
  options.timestep_method = method;
  options.dt_safety = step_ratio;
  if (Status s = sim.set_options(options); !s) {
    run.status = s;
    return run;
  }
  sim.refresh_timestep();  // from this state, also where the method and ratio are the preparation's
  run.dt_s = sim.dt();

  PathOptions path;
  path.kind = PathKind::kDrained;
  path.Pc_Pa = kConfiningStress_Pa;
  path.inertia_number = study.inertia_number;
  path.eps_a_max = study.eps_a_max;
  path.damping = 0;
  path.record_every_eps = kSpinSampleEveryEps;

  // Sampled at every record of the path (by strain, so runs with different Δt are sampled at
  // the same strains). The first record is the prepared state at rest: no spin ratio there.
  double spin_sum = 0, ratio_sum = 0, q_late_sum = 0;
  int spin_samples = 0, ratio_samples = 0, q_late_samples = 0;
  const std::uint64_t first_step = sim.step_count();
  auto sample = [&](const HistoryRow& row) {
    run.eps_a_reached = row.eps_a;
    run.q_end_Pa = row.q_Pa;
    run.q_peak_Pa = std::isnan(run.q_peak_Pa) ? row.q_Pa : std::max(run.q_peak_Pa, row.q_Pa);
    if (row.eps_a >= kLateWindowFraction * study.eps_a_max) {
      q_late_sum += row.q_Pa;
      run.q_late_mean_Pa = q_late_sum / ++q_late_samples;
    }
    if (row.step == first_step) return true;
    SeriesPoint point;
    point.eps_a = row.eps_a;
    point.q_Pa = row.q_Pa;
    const SpinMeasure spin = measure_spin(sim.particles());
    point.spin_ratio = spin.rms_ratio;
    const CriticalTimestep eq20 = critical_timestep(sim.particles(), sim.cell(), sim.pairs(), sim.model());
    point.dt_over_eq20 = sim.dt() / eq20.dt_critical_s;
    run.series.push_back(point);
    run.dt_over_eq20_max = ratio_samples == 0 ? point.dt_over_eq20 : std::max(run.dt_over_eq20_max, point.dt_over_eq20);
    ratio_sum += point.dt_over_eq20;
    run.dt_over_eq20_mean = ratio_sum / ++ratio_samples;
    run.spin_ratio_end = point.spin_ratio;
    // The maximum counts from the first step on: an unstable rotational mode grows fastest
    // while the translational fluctuations are still small (the first 0.1-0.3 % of strain).
    run.spin_ratio_max = ratio_samples == 1 ? point.spin_ratio : std::max(run.spin_ratio_max, point.spin_ratio);
    run.particle_spin_max =
        ratio_samples == 1 ? spin.particle_ratio : std::max(run.particle_spin_max, spin.particle_ratio);
    if (row.eps_a >= kSpinWarmUpFraction * study.eps_a_max) {
      spin_sum += point.spin_ratio;
      run.spin_ratio_mean = spin_sum / ++spin_samples;
    }
    return true;
  };

  const auto start = std::chrono::steady_clock::now();
  auto result = run_path(sim, path, /*residual_from_eps=*/study.eps_a_max, sample);
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.steps = sim.step_count() - first_step;
  if (!result.ok()) run.status = result.status();  // a diverged run is a data point, not an abort
  // A run that stops before its first record still has a true ratio: that of its starting state.
  if (ratio_samples == 0) {
    const CriticalTimestep eq20 =
        critical_timestep(prepared.sim.particles(), prepared.sim.cell(), prepared.sim.pairs(), prepared.sim.model());
    run.dt_over_eq20_mean = run.dt_over_eq20_max = run.dt_s / eq20.dt_critical_s;
  }
  return run;
}

const char* status_name(const Status& s) {
  switch (s.code()) {
    case ErrorCode::kOk: return "ok";
    case ErrorCode::kInvalidArgument: return "kInvalidArgument";
    case ErrorCode::kDiverged: return "kDiverged";
    case ErrorCode::kNotConverged: return "kNotConverged";
    case ErrorCode::kIo: return "kIo";
  }
  return "?";
}

std::string csv_quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += "\"\"";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out + "\"";
}

std::string number(double v) {
  if (std::isnan(v)) return "";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

double relative_error(double value, double reference) {
  return (std::isnan(value) || std::isnan(reference) || reference == 0) ? std::nan("") : (value - reference) / reference;
}

bool parse_arguments(int argc, char** argv, StudyOptions& study) {
  for (int a = 1; a < argc; ++a) {
    const std::string key = argv[a];
    if (a + 1 >= argc) {
      std::fprintf(stderr, "option %s needs a value\n", key.c_str());
      return false;
    }
    const std::string value = argv[++a];
    try {
      if (key == "--n") study.n_particles = std::stoul(value);
      else if (key == "--out") study.out_dir = value;
      else if (key == "--threads") study.threads = std::stoi(value);
      else if (key == "--eps-a-pct") study.eps_a_max = std::stod(value) / 100.0;
      else if (key == "--inertia") study.inertia_number = std::stod(value);
      else if (key == "--seed") study.seed = std::stoull(value);
      else if (key == "--series-all") study.series_all = std::stoi(value) != 0;
      else {
        std::fprintf(stderr, "unknown option %s (known: --n --out --threads --eps-a-pct --inertia --seed --series-all)\n", key.c_str());
        return false;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "bad value for %s: %s\n", key.c_str(), value.c_str());
      return false;
    }
  }
  if (study.n_particles < 50 || study.threads < 1 || !(study.eps_a_max > 0 && study.eps_a_max <= 0.3) ||
      !(study.inertia_number > 0 && study.inertia_number <= 1)) {
    std::fprintf(stderr, "need --n >= 50, --threads >= 1, 0 < --eps-a-pct <= 30, 0 < --inertia <= 1\n");
    return false;
  }
  return true;
}

/// What one material adds to the study's outputs, as text, so that a worker rank can compute it
/// and send it back: the printed lines and its rows of preparation.csv, summary.csv, series.csv.
struct MaterialOutput {
  bool prepared = true;
  std::string log, preparation, summary, series;
};

void appendf(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& out, const char* format, ...) {
  char buf[1024];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  if (n > 0) out.append(buf, std::min<std::size_t>(static_cast<std::size_t>(n), sizeof buf - 1));
}

/// One independent case of the study: a material's preparation and all its shears (each q error
/// is measured against this material's own reference run, so a material is the unit).
MaterialOutput run_material(const Material& material, const StudyOptions& study) {
  MaterialOutput o;
  std::ostringstream preparation, summary, series;
  auto prepared_or = prepare(material, study);
  if (!prepared_or.ok()) {
    appendf(o.log, "alpha_s=%.2f alpha_r=%.2f: preparation failed: %s\n", material.alpha_s, material.alpha_r,
            prepared_or.status().message().c_str());
    o.prepared = false;
    return o;
  }
  const PreparedSample& prepared = prepared_or.value();
  appendf(o.log, "alpha_s=%.2f alpha_r=%.2f prepared: n0 = %.4f, Z = %.2f, dt_eq20 = %.3g s (%s), dt_kn_only = %.3g s "
              "(%.2fx), %llu steps, %.1f s\n",
              material.alpha_s, material.alpha_r, prepared.porosity, prepared.coordination, prepared.dt_eq20_s,
              prepared.eq20_rotational ? "rotation" : "translation", prepared.dt_normal_only_s,
              prepared.dt_normal_only_s / prepared.dt_eq20_s, static_cast<unsigned long long>(prepared.steps),
              prepared.wall_s);
  preparation << material.alpha_s << ',' << material.alpha_r << ',' << study.n_particles << ','
              << number(prepared.porosity) << ',' << number(prepared.coordination) << ','
              << number(prepared.dt_eq20_s) << ',' << number(prepared.dt_normal_only_s) << ','
              << (prepared.eq20_rotational ? 1 : 0) << ',' << prepared.steps << ',' << number(prepared.wall_s)
              << '\n';

  double q_end_reference = std::nan(""), q_peak_reference = std::nan(""), q_late_reference = std::nan("");
  for (TimestepMethod method : {TimestepMethod::kEq20, TimestepMethod::kNormalOnly}) {
    for (double ratio : kStepRatios) {
      const ShearRun run = shear(prepared, method, ratio, study);
      if (method == TimestepMethod::kEq20 && ratio == kReferenceRatio && run.status.ok()) {
        q_end_reference = run.q_end_Pa;
        q_peak_reference = run.q_peak_Pa;
        q_late_reference = run.q_late_mean_Pa;
      }
      const double q_end_error = relative_error(run.q_end_Pa, q_end_reference);
      const double q_peak_error = relative_error(run.q_peak_Pa, q_peak_reference);
      const double q_late_error = relative_error(run.q_late_mean_Pa, q_late_reference);
      appendf(o.log, "  %-7s ratio %4.2f (x%5.2f of eq20)  %-9s %6llu steps %6.2f s  eps_a %5.2f %%  q_late %7.1f kPa "
                  "(%+7.2f %%)  q_peak %7.1f  spin ratio mean %7.3g max %7.3g particle %7.3g\n",
                  method_name(method), ratio, run.dt_over_eq20_mean, status_name(run.status),
                  static_cast<unsigned long long>(run.steps), run.wall_s, run.eps_a_reached * 100,
                  run.q_late_mean_Pa / 1e3, q_late_error * 100, run.q_peak_Pa / 1e3, run.spin_ratio_mean,
                  run.spin_ratio_max, run.particle_spin_max);
      if (!run.status.ok()) appendf(o.log, "          %s\n", run.status.message().c_str());
      summary << study.n_particles << ',' << study.inertia_number << ',' << material.alpha_s << ','
              << material.alpha_r << ',' << method_name(method) << ',' << ratio << ','
              << number(run.dt_over_eq20_mean) << ',' << number(run.dt_over_eq20_max) << ','
              << number(run.dt_s) << ',' << status_name(run.status) << ',' << run.steps << ','
              << number(run.wall_s) << ',' << number(run.eps_a_reached * 100) << ','
              << number(run.q_end_Pa / 1e3) << ',' << number(run.q_peak_Pa / 1e3) << ','
              << number(run.q_late_mean_Pa / 1e3) << ',' << number(q_end_error) << ',' << number(q_peak_error)
              << ',' << number(q_late_error) << ',' << number(run.spin_ratio_end) << ','
              << number(run.spin_ratio_mean) << ',' << number(run.spin_ratio_max) << ','
              << number(run.particle_spin_max) << ','
              << csv_quoted(run.status.message()) << '\n';
      if (material == kTable2 || study.series_all) {
        for (const SeriesPoint& point : run.series)
          series << material.alpha_s << ',' << material.alpha_r << ',' << method_name(method) << ',' << ratio
                 << ',' << number(point.eps_a * 100) << ',' << number(point.q_Pa / 1e3) << ','
                 << number(point.spin_ratio) << ',' << number(point.dt_over_eq20) << '\n';
      }
    }
  }
  o.preparation = preparation.str();
  o.summary = summary.str();
  o.series = series.str();
  return o;
}

#ifdef GRAINFIT_STUDY_POOL
std::string output_to_text(const MaterialOutput& o) {
  return nlohmann::json{{"prepared", o.prepared}, {"log", o.log}, {"preparation", o.preparation}, {"summary", o.summary},
                        {"series", o.series}}
      .dump();
}

MaterialOutput output_from_text(const std::string& text) {
  MaterialOutput o;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    o.prepared = j.at("prepared").get<bool>();
    o.log = j.at("log").get<std::string>();
    o.preparation = j.at("preparation").get<std::string>();
    o.summary = j.at("summary").get<std::string>();
    o.series = j.at("series").get<std::string>();
  } catch (const std::exception& e) {
    o.prepared = false;
    o.log = std::string("a worker's result could not be read: ") + e.what() + "\n";
  }
  return o;
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifdef GRAINFIT_STUDY_POOL
  grainfit::calibrate::MpiPool pool(&argc, &argv);  // a pool of one unless launched by mpirun or srun
#endif
  StudyOptions study;
  if (!parse_arguments(argc, argv, study)) return 2;
#ifdef GRAINFIT_STUDY_POOL
  if (pool.rank() != 0) {
    pool.serve([&](const std::string& job) { return output_to_text(run_material(kMaterials.at(std::stoul(job)), study)); });
    return 0;
  }
  pool.open();
#endif
  std::error_code ec;
  std::filesystem::create_directories(study.out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "cannot create %s: %s\n", study.out_dir.c_str(), ec.message().c_str());
    return 2;
  }
  std::ofstream summary(study.out_dir / "summary.csv"), series(study.out_dir / "series.csv"),
      preparation(study.out_dir / "preparation.csv");
  if (!summary || !series || !preparation) {
    std::fprintf(stderr, "cannot write into %s\n", study.out_dir.c_str());
    return 2;
  }
  summary << "n_particles,inertia_number,alpha_s,alpha_r,method,step_ratio,dt_over_eq20,dt_over_eq20_max,dt_s,status,"
             "steps,wall_s,eps_a_pct,q_end_kPa,q_peak_kPa,q_late_kPa,q_end_error,q_peak_error,q_late_error,"
             "spin_ratio_end,spin_ratio_mean,spin_ratio_max,particle_spin_max,message\n";
  series << "alpha_s,alpha_r,method,step_ratio,eps_a_pct,q_kPa,spin_ratio,dt_over_eq20\n";
  preparation << "alpha_s,alpha_r,n_particles,porosity,coordination,dt_eq20_s,dt_kn_only_s,eq20_set_by_rotation,"
                 "steps,wall_s\n";
  std::printf("timestep study: N = %zu, seed %llu, drained shear to eps_a = %.3g %% at I = %g, %d thread(s)\n",
              study.n_particles, static_cast<unsigned long long>(study.seed), study.eps_a_max * 100,
              study.inertia_number, study.threads);
  const auto study_start = std::chrono::steady_clock::now();
  int failures_to_prepare = 0;

  // Materials are independent cases: under mpirun they go to the workers of calibrate's MPI pool
  // (one core each), and come back in the order of kMaterials, so the files are the same.
  std::vector<MaterialOutput> outputs;
#ifdef GRAINFIT_STUDY_POOL
  if (pool.distributed()) {
    std::vector<std::string> jobs;
    for (std::size_t m = 0; m < kMaterials.size(); ++m) jobs.push_back(std::to_string(m));
    std::printf("  %zu materials over %d MPI workers\n", kMaterials.size(), pool.size() - 1);
    for (const std::string& text : pool.run(jobs, nullptr)) outputs.push_back(output_from_text(text));
  }
#endif
  auto emit = [&](const MaterialOutput& o) {
    std::printf("%s", o.log.c_str());
    std::fflush(stdout);
    preparation << o.preparation << std::flush;
    summary << o.summary << std::flush;
    series << o.series;
  };
  for (const MaterialOutput& o : outputs) emit(o);
  for (std::size_t m = outputs.size(); m < kMaterials.size(); ++m) {
    outputs.push_back(run_material(kMaterials[m], study));
    emit(outputs.back());
  }
  for (const MaterialOutput& o : outputs)
    if (!o.prepared) ++failures_to_prepare;
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - study_start).count();
  std::printf("done in %.1f s; wrote %s\n", total_s, (study.out_dir / "summary.csv").c_str());
  return failures_to_prepare == 0 ? 0 : 1;
}
