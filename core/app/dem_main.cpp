// `dem run scene.json`: one virtual laboratory test (preparation and/or loading path), with
// progress on the terminal and results in the scene's output folder. Exit status: 0 done,
// 1 the simulation failed (diverged, no equilibrium), 2 bad input (nothing written).
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <string>

#include "grainfit/scene/run_outputs.hpp"
#include "grainfit/scene/run_scene.hpp"

using namespace grainfit;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Prints "dem: <message>" whole: a NUL byte in it (from a path in the scene) would end it early
/// through printf's %s, so it is shown as \0.
void print_error(const std::string& message) {
  std::string line = "dem: ";
  for (const char ch : message) {
    if (ch == '\0') line += "\\0";
    else line += ch;
  }
  line += '\n';
  std::fwrite(line.data(), 1, line.size(), stderr);
}

/// Progress on stderr: on a terminal one line rewritten in place (\r), once a second; into a
/// file or a pipe plain lines, once every ten seconds, so that a log holds no carriage returns.
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}
  double interval_s() const { return tty_ ? 1.0 : 10.0; }
  /// A progress line, replacing the previous one on a terminal.
  void update(const char* format, ...) __attribute__((format(printf, 2, 3))) {
    if (quiet_) return;
    va_list args;
    va_start(args, format);
    const std::string text = format_text(format, args);
    va_end(args);
    if (tty_) {
      std::fprintf(stderr, "\r%s   ", text.c_str());
      open_ = true;
    } else {
      std::fprintf(stderr, "%s\n", text.c_str());
    }
  }
  /// A line that stays (it overwrites a pending progress line on a terminal).
  void done(const char* format, ...) __attribute__((format(printf, 2, 3))) {
    if (quiet_) return;
    va_list args;
    va_start(args, format);
    const std::string text = format_text(format, args);
    va_end(args);
    if (tty_ && open_) std::fprintf(stderr, "\r%s%30s\n", text.c_str(), "");
    else std::fprintf(stderr, "%s\n", text.c_str());
    open_ = false;
  }
  /// Ends a pending progress line, before a message of another kind.
  void end_line() {
    if (open_) std::fputc('\n', stderr);
    open_ = false;
  }

 private:
  static std::string format_text(const char* format, va_list args) {
    char buf[512];
    std::vsnprintf(buf, sizeof buf, format, args);
    return buf;
  }
  bool quiet_, tty_;
  bool open_ = false;
};

int run_scene_file(const std::string& file, int threads, bool quiet) {
  auto scene_or = load_scene(file);
  if (!scene_or.ok()) {
    print_error(scene_or.status().message());
    return 2;
  }
  Scene scene = std::move(scene_or).value();
  if (threads > 0) scene.numerics.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress_line(quiet);

  SceneRunCallbacks callbacks;
  double last_prep_print = -1e9;
  callbacks.preparation = [&](const PreparationRecord& r) {
    const double t = seconds_since(t0);
    if (t - last_prep_print > progress_line.interval_s()) {
      last_prep_print = t;
      progress_line.update("[%s] step %9llu  n %.4f  p %8.2f kPa  Uf %.2e  stress err %.1e  %6.1f s",
                           r.stage == 0 ? "compaction" : "release   ", static_cast<unsigned long long>(r.step),
                           r.porosity, r.p_Pa / 1e3, r.unbalanced_force, r.stress_error, t);
    }
    return true;
  };
  callbacks.prepared = [&](const PreparationResult& p) {
    progress_line.done("prepared: n after compaction %.4f, n0 %.4f, %llu + %llu steps, %.1f s",
                       p.porosity_after_compaction, p.porosity, static_cast<unsigned long long>(p.compaction_steps),
                       static_cast<unsigned long long>(p.release_steps), p.wall_time_s);
  };
  double last_path_print = -1e9;
  callbacks.path = [&](const HistoryRow& r) {
    const double t = seconds_since(t0);
    if (t - last_path_print > progress_line.interval_s()) {
      last_path_print = t;
      const double eps_max = scene.path->eps_a_max;
      const double frac = std::max(1e-9, r.eps_a / eps_max);
      const double left = r.wall_s * (1 - frac) / frac;
      progress_line.update("[%s] eps_a %6.2f %%  q %8.2f kPa  eps_v %6.2f %%  %.0f steps/s  ~%.0f s left",
                           path_name(scene.path->kind), 100 * r.eps_a, r.q_Pa / 1e3, 100 * r.eps_v,
                           r.wall_s > 0 ? r.step / std::max(1e-9, t) : 0.0, left);
    }
    return true;
  };

  SceneRun run = run_scene(scene, file, callbacks);
  if (run.stage != SceneStage::kSetup) progress_line.end_line();
  // A thread request is a ceiling, not an order: say how much of it the run used.
  if (scene.numerics.threads > 1 && run.steps > 0 && run.threaded_steps < run.steps)
    std::fprintf(stderr,
                 "threads: %d requested; %.0f %% of the %llu steps ran on them (below %zu pair-table rows, or where "
                 "one thread measured faster, a step stays on one thread; the results are the same)\n",
                 scene.numerics.threads, 100.0 * static_cast<double>(run.threaded_steps) / static_cast<double>(run.steps),
                 static_cast<unsigned long long>(run.steps), scene.numerics.min_rows_for_threads);
  if (!run.ok()) {
    print_error(run.status.message());
    return run.bad_input() ? 2 : 1;
  }
  if (run.path) {
    const PathSummary& m = run.path->summary;
    // The servo's health: the stress servo's largest error, or the isochoric constraint's.
    char health[64];
    if (scene.path->kind == PathKind::kUndrained) std::snprintf(health, sizeof health, "|eps_v| max %.1e", m.max_isochoric_error);
    else std::snprintf(health, sizeof health, "servo error max %.2f %% of Pc", 100 * m.max_servo_error);
    std::printf("%s: n0 %.4f  phi_p %.2f deg (eps_a %.2f %%)  phi_0 %.2f deg  max contraction %.2f %%  "
                "dilatancy at end %.3f  %s  %llu steps  %.1f s%s\n",
                path_name(scene.path->kind), m.n0, m.phi_peak_deg, 100 * m.eps_a_at_peak, m.phi_residual_deg,
                100 * m.max_contraction, m.dilatancy_end, health, static_cast<unsigned long long>(run.path->steps),
                run.path->wall_time_s, m.failed ? "  (failed: liquefaction or runaway strain)" : "");
  }
  run.wall_time_s = seconds_since(t0);
  if (Status s = write_outputs(scene, run); !s) {
    print_error(s.message());
    return 1;
  }
  if (!quiet) std::fprintf(stderr, "wrote %s/{history.h5,curves.csv,curves.png} in %.1f s\n", scene.output_dir.c_str(), run.wall_time_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"grainfit dem: a virtual triaxial test from a JSON scene"};
  app.require_subcommand(1);
  auto* run = app.add_subcommand("run", "prepare a sample and/or run a loading path");
  std::string scene;
  int threads = 0;
  bool quiet = false;
  run->add_option("scene", scene, "scene file (JSON)")->required();
  // CLI11's Range would call "abc" "not in range": say first whether it is a number at all.
  const CLI::Validator thread_count(
      [](std::string& text) -> std::string {
        int v = 0;
        const char* end = text.data() + text.size();
        const auto r = std::from_chars(text.data(), end, v);
        if (text.empty() || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range) || r.ptr != end)
          return "'" + text + "' is not a number; expected a whole number of threads in [0, 1024] (0: all cores)";
        if (r.ec == std::errc::result_out_of_range || v < 0 || v > 1024)
          return "'" + text + "' is out of range; expected a whole number of threads in [0, 1024] (0: all cores)";
        return {};
      },
      "INT in [0, 1024]", "thread count");
  run->add_option("--threads", threads, "OpenMP threads (results do not depend on it)")->check(thread_count);
  run->add_flag("--quiet", quiet, "no progress lines");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return run_scene_file(scene, threads, quiet);
}
