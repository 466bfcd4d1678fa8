// Benchmark of one DEM step on a dense, stressed packing at the Table 2 parameters
// (Ec = 2e5 kPa, αs = 0.2, φc = 25°, αr = 7.5, ηr = 0.22, p ≈ 200 kPa): ns per particle-step,
// median of several runs, for several N and thread counts. cpu_ns: median process CPU time per
// particle-step and thread (the robust figure on a busy machine, for one thread).
//   bench_step [--n 2000,10000,50000] [--threads 1,2] [--steps 2000] [--repeats 5] [--export DIR]
//              [--hash 1] [--min-rows R] [--adaptive 0|1] [--exchange auto|in-place|mirror]
//              [--skin S] [--thread-times 1] [--step-times 1]
// --export writes each prepared packing as DIR/packing_<N>.txt (cell lengths, then x y z r in
// m), so that another code (experiments/vs_yade, vs_lammps) can time its step on the very same
// state, and DIR/first_step_<N>.txt: the time step and the Love-Weber stress of one step from
// that packing at rest with no contact history (normal forces only), to check another code's
// first-step stress against.
// --hash 1 prints (stderr), after the timed steps of the first repeat, a hash of the state (the
// bytes of positions, velocities, spins, Fs, Mr and the cell: grainfit/state_hash.hpp, as
// tests/core/test_determinism)
// and p, q, porosity: two builds whose hashes agree ran bit-identical trajectories.
// --min-rows R sets SimulationOptions::min_rows_for_threads for the timed steps (0: the
// threaded pass at every size, to measure where threads start to pay); --adaptive 0 turns off
// SimulationOptions::adaptive_threads (always the team above min-rows), 1 (default) keeps it.
// The "team" column says on how many of the timed steps the team ran, "mirror" on how many
// of them its first thread read its own copy of the state (--exchange auto, the default:
// SimulationOptions::team_exchange's probe chooses; in-place or mirror: that way on every team
// step, from the preparation on; README, "Two threads").
// --skin S sets SimulationOptions::skin_per_diameter (the Verlet skin, in mean diameters) from the
// start, preparation included: fewer rows per particle against more frequent rebuilds. Another
// skin puts the rows into other reduction blocks, so the hash differs in its last bits.
// --thread-times 1 prints (stderr), for each N and thread count, the time each thread spent on
// its rows of the contact pass per step (ForceWorkspace::rows_seconds; team steps only when
// threads > 1; median over the repeats): on one thread the whole pass, on the team how far
// each half is from half of it (README, "Two threads").
// --step-times 1 also times each step on its own and prints (stderr), over all repeats, the
// steps' percentiles and mean, and what lifts the mean above the median: the steps more than
// 100 µs above it (list rebuilds, eq. 20's updates, each timed copy's first step), those 20–100
// µs above it, and the rest. The figure above stays the mean (wall time over steps), which
// includes all of them; this says where the difference between two means comes from.
// Before the timed runs of each N with more than one thread, it prints (stderr) the one-way
// cache-line transfer time between the first two CPUs the process may use (core_latency's
// measure): on a virtual machine the two vCPUs may share a cache (tens of ns) or not (a few
// hundred), and the two-thread figures depend on it (README, "Two threads").
#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <string>
#include <vector>

#include "grainfit/preparation.hpp"
#include "grainfit/sample.hpp"
#include "grainfit/servo.hpp"
#include "grainfit/state_hash.hpp"
#include "line_transfer.hpp"

using namespace grainfit;

namespace {

// The placement of a two-thread team: the first two CPUs this process may run on and the
// one-way line transfer between them (stderr). Nothing where there is one CPU.
void print_placement() {
  const auto [first, second] = grainfit::experiments::first_two_allowed_cpus();
  if (second < 0) return;
  const double ns = grainfit::experiments::median_line_transfer_ns(first, second, 20000, 5);
  if (ns > 0) std::fprintf(stderr, "CPUs %d and %d: one-way line transfer %.1f ns\n", first, second, ns);
}

ContactModel table2_model() {
  ContactModel m;
  m.Ec_Pa = 2e8;
  m.alpha_s = 0.2;
  m.friction_angle_rad = deg_to_rad(25);
  m.alpha_r = 7.5;
  m.eta_r = 0.22;
  return m;
}

// CPU seconds of the whole process (all threads): on a shared machine a pinned single-thread run's
// CPU time leaves out the time it waited for the core, which the wall time does not.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// One step from the exported state at rest, without history: what another code computes in its
// first force evaluation from the same positions.
bool export_first_step(const std::string& dir, const Simulation& sim) {
  Particles p = sim.particles();
  for (auto& v : p.velocity) v = {};
  for (auto& w : p.angular_velocity) w = {};
  PeriodicCell cell = sim.cell();
  cell.velocity_gradient = {0, 0, 0};
  auto fresh = Simulation::create(p, cell, sim.model(), sim.options());
  if (!fresh.ok()) { std::fprintf(stderr, "%s\n", fresh.status().message().c_str()); return false; }
  Simulation s = std::move(fresh).value();
  if (Status st = s.step(); !st) { std::fprintf(stderr, "%s\n", st.message().c_str()); return false; }
  const Sym3 sg = s.stress();
  const std::string path = dir + "/first_step_" + std::to_string(p.size()) + ".txt";
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) { std::fprintf(stderr, "cannot write %s\n", path.c_str()); return false; }
  std::fprintf(f, "# dt_s contacts sxx syy szz syz sxz sxy (Pa, compression positive) after one step at rest\n");
  std::fprintf(f, "%.17g %zu %.17g %.17g %.17g %.17g %.17g %.17g\n", sim.dt(), s.last_force_pass().touching, sg.xx, sg.yy,
               sg.zz, sg.yz, sg.xz, sg.xy);
  return std::fclose(f) == 0;
}

bool export_packing(const std::string& dir, const Simulation& sim) {
  const std::string path = dir + "/packing_" + std::to_string(sim.particles().size()) + ".txt";
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) { std::fprintf(stderr, "cannot write %s\n", path.c_str()); return false; }
  const Vec3 L = sim.cell().length;
  std::fprintf(f, "# periodic cell lengths (m), then x y z r (m) per sphere; Table 2 model, p = 200 kPa\n");
  std::fprintf(f, "%.17g %.17g %.17g\n", L.x, L.y, L.z);
  const Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) std::fprintf(f, "%.17g %.17g %.17g %.17g\n", p.position[i].x, p.position[i].y, p.position[i].z, p.radius[i]);
  return std::fclose(f) == 0;
}

// --step-times: the distribution of the steps' wall times (µs), and the mean's excess over the
// median by class of step.
void print_step_times(long n, long t, std::vector<double> us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  double mean = 0;
  for (const double u : us) mean += u / static_cast<double>(us.size());
  auto at = [&](double q) { return us[static_cast<std::size_t>(q * static_cast<double>(us.size() - 1))]; };
  const double median = at(0.5);
  double far_above = 0, above = 0;  // per step: the excess of steps > median + 100 µs, and of those 20–100 µs above
  std::size_t n_far = 0, n_above = 0;
  for (const double u : us) {
    const double e = (u - median) / static_cast<double>(us.size());
    if (u > median + 100) far_above += e, ++n_far;
    else if (u > median + 20) above += e, ++n_above;
  }
  std::fprintf(stderr,
               "N=%ld threads=%ld: step times, us: p10 %.1f p50 %.1f p90 %.1f p99 %.1f mean %.1f; mean - median = %.1f:"
               " %zu steps > median + 100 us give %.1f, %zu steps 20-100 us above give %.1f, the rest %.1f\n",
               n, t, at(0.1), median, at(0.9), at(0.99), mean, mean - median, n_far, far_above, n_above, above,
               mean - median - far_above - above);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes{2000, 10000, 50000}, threads{1, 2};
  long steps = 2000, repeats = 5;
  std::string export_dir;
  bool hash = false;
  long min_rows = -1, adaptive = 1;
  double skin = -1;
  bool thread_times = false, step_times = false;
  TeamExchange exchange = TeamExchange::kAutomatic;
  // Every option takes a value (`--hash 1`, as the README's commands write them); a bad or
  // unknown one is refused with its name and range, exit status 2; --help prints them all.
  CLI::App app{"bench_step: ns per particle-step of the DEM step on a stressed Table 2 packing"};
  app.add_option("--n", sizes, "spheres per packing, comma-separated")->delimiter(',')->check(CLI::Range(100L, 1000000L));
  app.add_option("--threads", threads, "thread counts to time, comma-separated")->delimiter(',')->check(CLI::Range(1L, 256L));
  app.add_option("--steps", steps, "timed steps per repeat")->check(CLI::Range(1L, 100000000L));
  app.add_option("--repeats", repeats, "timed runs per N and thread count (the median is printed)")->check(CLI::Range(1L, 1000L));
  app.add_option("--export", export_dir, "folder to write each prepared packing and its first-step stress to");
  app.add_option("--hash", hash, "1: print the state's hash after the first repeat")->check(CLI::Range(0, 1));
  app.add_option("--min-rows", min_rows, "SimulationOptions::min_rows_for_threads for the timed steps")->check(CLI::Range(0L, 1000000000L));
  app.add_option("--adaptive", adaptive, "SimulationOptions::adaptive_threads (0 or 1)")->check(CLI::Range(0L, 1L));
  app.add_option("--skin", skin, "Verlet skin in mean diameters, preparation included")->check(CLI::Range(1e-3, 10.0));
  app.add_option("--thread-times", thread_times, "1: each thread's time on its rows")->check(CLI::Range(0, 1));
  app.add_option("--step-times", step_times, "1: percentiles of the steps' times")->check(CLI::Range(0, 1));
  const std::map<std::string, TeamExchange> exchanges{
      {"auto", TeamExchange::kAutomatic}, {"in-place", TeamExchange::kInPlace}, {"mirror", TeamExchange::kMirror}};
  app.add_option("--exchange", exchange, "the two-thread exchange: auto, in-place or mirror")
      ->transform(CLI::CheckedTransformer(exchanges, CLI::ignore_case))
      ->option_text("auto|in-place|mirror");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  std::printf("%8s %7s %10s %10s %12s %10s %8s %10s %6s %6s\n", "N", "threads", "ns/p-step", "min", "wall/step_us",
              "contacts/N", "rows/N", "cpu_ns", "team", "mirror");
  for (long n : sizes) {
    SampleOptions so;
    so.n_particles = static_cast<std::size_t>(n);
    so.seed = 7;
    auto cloud = make_cloud(so);
    if (!cloud.ok()) { std::fprintf(stderr, "%s\n", cloud.status().message().c_str()); return 1; }
    SimulationOptions opt;
    if (skin > 0) opt.skin_per_diameter = skin;
    opt.team_exchange = exchange;  // from the preparation on
    auto sim_or = Simulation::create(cloud.value().particles, cloud.value().cell, table2_model(), opt);
    if (!sim_or.ok()) { std::fprintf(stderr, "%s\n", sim_or.status().message().c_str()); return 1; }
    Simulation sim = std::move(sim_or).value();
    CompactionOptions co;
    co.Pc_Pa = 200e3;
    co.uf_tolerance = 1e-2;   // a stressed packing near equilibrium is all the benchmark needs
    co.stress_tolerance = 1e-2;
    const auto t0 = std::chrono::steady_clock::now();
    auto prep = prepare_sample(sim, co);
    if (!prep.ok()) { std::fprintf(stderr, "%s\n", prep.status().message().c_str()); return 1; }
    const double tprep = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Measurements m0 = sim.measure();
    std::fprintf(stderr, "N=%ld prepared in %.1f s (%llu+%llu steps), n=%.4f p=%.1f kPa Z=%.2f dt=%.3g\n", n, tprep,
                 (unsigned long long)prep.value().compaction_steps, (unsigned long long)prep.value().release_steps,
                 m0.porosity, m0.p_Pa / 1e3, m0.coordination, sim.dt());
    if (!export_dir.empty() && !(export_packing(export_dir, sim) && export_first_step(export_dir, sim))) return 1;
    if (std::any_of(threads.begin(), threads.end(), [](long t) { return t > 1; })) print_placement();
    for (long t : threads) {
      std::vector<double> ns, cpu_ns;
      std::vector<std::vector<double>> rows_us(static_cast<std::size_t>(t));  // per thread, one per repeat
      std::vector<double> step_us;  // --step-times: every timed step, all repeats
      long team_steps = 0, mirrored_steps = 0;
      for (long r = 0; r < repeats; ++r) {
        Simulation copy = sim;
        // A servo of its own for each timed run: the servo keeps state (its integral term), and
        // one shared across runs made each thread count start from another state, so their
        // hashes differed although the engine is bit-identical on any thread count.
        CellServo servo({AxisTarget{AxisControl::kStress, 200e3}, AxisTarget{AxisControl::kStress, 200e3},
                         AxisTarget{AxisControl::kStress, 200e3}}, ServoOptions{});
        SimulationOptions o = copy.options();
        if (min_rows >= 0 || adaptive == 0 || exchange != TeamExchange::kAutomatic) {
          if (min_rows >= 0) o.min_rows_for_threads = static_cast<std::size_t>(min_rows);
          o.adaptive_threads = adaptive != 0;
          o.team_exchange = exchange;
          if (Status s = copy.set_options(o); !s) { std::fprintf(stderr, "%s\n", s.message().c_str()); return 1; }
        }
        const std::uint64_t mirrored0 = copy.mirrored_steps();
        omp_set_num_threads(static_cast<int>(t));
        const auto s0 = std::chrono::steady_clock::now();
        const double c0 = process_cpu_s();
        std::vector<double> busy(static_cast<std::size_t>(t), 0.0);
        long counted = 0;
        for (long k = 0; k < steps; ++k) {
          const auto k0 = step_times ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
          if (Status s = copy.step(); !s) { std::fprintf(stderr, "%s\n", s.message().c_str()); return 1; }
          if (step_times)
            step_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - k0).count());
          team_steps += copy.threaded_last_step() ? 1 : 0;
          const std::vector<double>& rs = copy.force_workspace().rows_seconds;
          if (thread_times && rs.size() == static_cast<std::size_t>(t)) {
            for (std::size_t u = 0; u < rs.size(); ++u) busy[u] += rs[u];
            ++counted;
          }
          servo.apply(copy);
        }
        mirrored_steps += static_cast<long>(copy.mirrored_steps() - mirrored0);
        if (counted > 0)
          for (std::size_t u = 0; u < busy.size(); ++u) rows_us[u].push_back(busy[u] * 1e6 / static_cast<double>(counted));
        const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
        ns.push_back(sec * 1e9 / (static_cast<double>(steps) * n));
        cpu_ns.push_back((process_cpu_s() - c0) * 1e9 / (static_cast<double>(steps) * n) / static_cast<double>(t));
        if (hash && r == 0) {
          const Measurements m = copy.measure();
          std::fprintf(stderr, "N=%ld threads=%ld after %ld steps: hash %016llx p=%.17g q=%.17g porosity=%.17g\n", n, t,
                       steps, (unsigned long long)state_hash(copy), m.p_Pa, m.q_Pa, m.porosity);
        }
      }
      std::sort(ns.begin(), ns.end());
      std::sort(cpu_ns.begin(), cpu_ns.end());
      const double median = ns[ns.size() / 2];
      std::printf("%8ld %7ld %10.1f %10.1f %12.1f %10.2f %8.2f %10.1f %5.0f%% %5.0f%%\n", n, t, median, ns.front(),
                  median * n / 1e3, static_cast<double>(sim.pairs().touching_count()) / n,
                  static_cast<double>(sim.pairs().size()) / n, cpu_ns[cpu_ns.size() / 2],
                  100.0 * static_cast<double>(team_steps) / static_cast<double>(steps * repeats),
                  team_steps > 0 ? 100.0 * static_cast<double>(mirrored_steps) / static_cast<double>(team_steps) : 0.0);
      std::fflush(stdout);
      if (thread_times) {
        std::fprintf(stderr, "N=%ld threads=%ld: contact-pass rows per thread, us/step:", n, t);
        for (std::size_t u = 0; u < rows_us.size(); ++u) {
          std::vector<double>& v = rows_us[u];
          if (v.empty()) { std::fprintf(stderr, " t%zu -", u); continue; }
          std::sort(v.begin(), v.end());
          std::fprintf(stderr, " t%zu %.1f", u, v[v.size() / 2]);
        }
        std::fprintf(stderr, "\n");
      }
      if (step_times) print_step_times(n, t, step_us);
    }
  }
  return 0;
}
