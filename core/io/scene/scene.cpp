#include "grainfit/scene/scene.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <system_error>
#include <vector>

namespace grainfit {

using config::ObjectReader;
using config::Range;

namespace {

namespace fs = std::filesystem;

/// A long name shortened for a message: its start, "...", and how long it was.
std::string shortened(const std::string& s) {
  if (s.size() <= 80) return s;
  return s.substr(0, 60) + "... (" + std::to_string(s.size()) + " characters)";
}

std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

/// Restores a folder's access and modification times after the probe below touched it, so that
/// checking an existing output folder changes nothing in it.
struct TimesKeeper {
  std::string path;
  struct stat st {};
  bool saved = false;
  explicit TimesKeeper(std::string p) : path(std::move(p)) { saved = ::stat(path.c_str(), &st) == 0; }
  ~TimesKeeper() {
    if (!saved) return;
    const struct timespec times[2] = {st.st_atim, st.st_mtim};
    ::utimensat(AT_FDCWD, path.c_str(), times, 0);
  }
};

}  // namespace

std::string output_folder_problem(const std::string& dir) {
  if (dir.empty()) return "is empty; expected the name of an output folder (created if missing), e.g. \"out/case\"";
  if (dir.find('\0') != std::string::npos)
    return "holds a NUL character; expected the name of an output folder without control characters";
  const fs::path target = fs::path(dir).lexically_normal();
  // Find the nearest part of the path that exists, checking the missing ones on the way: a name
  // longer than the file system allows, a dangling symbolic link, a loop of links.
  std::vector<fs::path> missing;  // deepest first
  fs::path existing;
  for (fs::path p = target; !p.empty(); p = p.parent_path()) {
    std::error_code ec;
    const auto st = fs::status(p, ec);
    // A name too long for the file system is reported below, with the limit.
    if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::filename_too_long)
      return "names an output folder, but " + shortened(p.string()) + " cannot be used: " + ec.message() +
             "; expected a folder (created if missing)";
    if (fs::exists(st)) {
      if (!fs::is_directory(st))
        return "names an output folder, but " + shortened(p.string()) +
               " is an existing file; expected a folder (created if missing)";
      existing = p;
      break;
    }
    std::error_code lec;
    if (fs::is_symlink(fs::symlink_status(p, lec))) {
      std::error_code rec;
      const fs::path to = fs::read_symlink(p, rec);
      return "names an output folder, but " + shortened(p.string()) + " is a symbolic link to '" +
             shortened(to.string()) + "', which does not exist; remove the link or create its target folder";
    }
    if (p.has_filename()) missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  if (existing.empty()) existing = target.is_absolute() ? target.root_path() : fs::path(".");
  {
    const long name_max = ::pathconf(existing.c_str(), _PC_NAME_MAX);
    const std::size_t limit = name_max > 0 ? static_cast<std::size_t>(name_max) : 255;
    for (const fs::path& m : missing) {
      const std::string name = m.filename().string();
      if (name.size() > limit)
        return "names an output folder, but its part '" + shortened(name) + "' is longer than the " +
               std::to_string(limit) + " characters a file name may have here; use a shorter name";
    }
  }
  // Prove that the folder can be made and written: create the missing folders, a probe file in
  // the deepest, then remove them all again (nothing is left, and the times of the existing
  // folder are restored). A path under /proc, a read-only file system or a folder without write
  // permission is found here, before any simulation, instead of after the whole run.
  TimesKeeper keep(existing.string());
  std::vector<fs::path> created;
  std::string problem;
  for (auto it = missing.rbegin(); it != missing.rend() && problem.empty(); ++it) {
    if (::mkdir(it->c_str(), 0777) == 0) {
      created.push_back(*it);
    } else if (errno != EEXIST) {
      problem = "names an output folder that cannot be created: " + shortened(it->string()) + ": " + errno_text(errno);
    }
  }
  if (problem.empty()) {
    const fs::path probe = target / (".grainfit-probe." + std::to_string(::getpid()));
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) {
      problem = "names an output folder that cannot be written: " + shortened(target.string()) + ": " +
                errno_text(errno);
    } else {
      const bool wrote = ::write(fd, "probe\n", 6) == 6;
      const int write_errno = errno;
      ::close(fd);
      ::unlink(probe.c_str());
      if (!wrote)
        problem = "names an output folder that cannot be written: " + shortened(target.string()) + ": " +
                  errno_text(write_errno);
    }
  }
  for (auto it = created.rbegin(); it != created.rend(); ++it) ::rmdir(it->c_str());
  return problem;
}

std::string cell_size_problem(const SampleOptions& sample, double skin_per_diameter) {
  auto radii = draw_radii(sample);
  if (!radii.ok()) return radii.status().message();
  double vs = 0, rmax = 0, dsum = 0;
  for (double rr : radii.value()) {
    vs += 4.0 / 3.0 * std::numbers::pi * rr * rr * rr;
    rmax = std::max(rmax, rr);
    dsum += 2 * rr;
  }
  const double l_dense = std::cbrt(vs / 0.7);
  const double need = NeighborList::minimum_cell_length(rmax, skin_per_diameter * dsum / radii.value().size());
  if (l_dense >= need) return {};
  return "= " + std::to_string(sample.n_particles) + " is too small for this size distribution: the compacted cell (~" +
         std::to_string(l_dense) + " m) would be smaller than 2·(2·Rmax + skin) = " + std::to_string(need) +
         " m; use more particles or a narrower gradation";
}

SampleOptions read_sample(ObjectReader& r) {
  SampleOptions s;
  s.n_particles = static_cast<std::size_t>(r.integer_or("n_particles", 1000, 2, 5'000'000));
  s.density_kg_m3 = r.number_or("density_kg_m3", 2650, Range::open(0, 1e5));
  s.seed = static_cast<std::uint64_t>(r.integer_or("seed", 1, 0, std::int64_t{1} << 62));
  s.cloud_solid_fraction = r.number_or("cloud_solid_fraction", 0.25, Range::open_closed(0, 0.35));
  if (auto g = r.optional_object("gradation")) {
    const std::vector<double> d = g->number_list("diameter_mm", Range::above(0), 2);
    const std::vector<double> f = g->number_list("finer_pct", Range::closed(0, 100), 2);
    s.truncate_fine_pct = g->number_or("truncate_fine_pct", 0, Range::closed_open(0, 45));
    s.truncate_coarse_pct = g->number_or("truncate_coarse_pct", 0, Range::closed_open(0, 45));
    s.length_scale = g->number_or("length_scale", 1, Range::open(0, 1e6));
    if (g->ok() && d.size() != f.size()) g->fail("finer_pct", "must have as many entries as diameter_mm");
    for (std::size_t k = 0; g->ok() && k < d.size(); ++k) {
      // Name the array at fault and the entry, so the user need not search for it.
      const std::string at = " (entry " + std::to_string(k) + " after entry " + std::to_string(k - 1) + ")";
      if (k > 0 && d[k] <= d[k - 1]) g->fail("diameter_mm", "must increase strictly" + at);
      else if (k > 0 && f[k] < f[k - 1]) g->fail("finer_pct", "must not decrease" + at);
      s.gradation.push_back({d[k] * 1e-3, f[k]});
    }
    if (r.has("radius_range_m")) r.fail("radius_range_m", "cannot be given together with gradation");
  } else {
    const auto range = r.interval("radius_range_m", Range::above(0));
    s.radius_min_m = range[0];
    s.radius_max_m = range[1];
  }
  if (r.ok()) {
    if (Status st = s.validate(); !st) r.fail("", st.message());
  }
  return s;
}

ContactModel read_material(ObjectReader& r) {
  ContactModel m;
  m.Ec_Pa = 1e3 * r.number("Ec_kPa", Range::open_closed(0, kMaxModulus_kPa));
  m.alpha_s = r.number("alpha_s", Range::closed(0, 1e3));
  m.friction_angle_rad = deg_to_rad(r.number("phi_c_deg", Range::closed_open(0, 90)));
  m.alpha_r = r.number_or("alpha_r", 0, Range::closed(0, 1e3));
  m.eta_r = r.number_or("eta_r", 0, Range::closed(0, 1e3));
  m.alpha_tw = r.number_or("alpha_tw", 0, Range::closed(0, 1e3));
  m.eta_tw = r.number_or("eta_tw", -1, Range::any());
  m.fragile_adhesion = r.boolean_or("fragile_adhesion", true);
  return m;
}

SimulationOptions read_numerics(ObjectReader& r) {
  SimulationOptions o;
  o.dt_safety = r.number_or("dt_safety", 0.8, Range::open_closed(0, 100));
  o.timestep_method = r.choice_or("timestep", "eq20", {"eq20", "normal_only"}) == "eq20" ? TimestepMethod::kEq20
                                                                                        : TimestepMethod::kNormalOnly;
  o.threads = static_cast<int>(r.integer_or("threads", 0, 0, 1024));
  o.skin_per_diameter = r.number_or("skin_per_diameter", 0.1, Range::open_closed(0, 2));
  o.timestep_interval = static_cast<int>(r.integer_or("timestep_interval", 50, 1, 1'000'000));
  return o;
}

CompactionOptions read_preparation(ObjectReader& r, double Pc_Pa) {
  CompactionOptions c;
  c.Pc_Pa = Pc_Pa;
  c.sigmaA_Pa = 1e3 * r.number_or("sigmaA_kPa", 0, Range::closed(0, kMaxStress_kPa));
  if (auto phi = r.optional_number("phi_c_comp_deg", Range::closed_open(0, 90))) c.friction_comp_rad = deg_to_rad(*phi);
  c.uf_tolerance = r.number_or("uf_tolerance", 1e-3, Range::open(0, 1));
  c.stress_tolerance = r.number_or("stress_tolerance", 1e-3, Range::open(0, 1));
  c.damping = r.number_or("damping", 0.2, Range::closed_open(0, 1));
  c.fast_inertia_number = r.number_or("fast_inertia_number", 1e-2, Range::open_closed(0, 1));
  c.slow_inertia_number = r.number_or("slow_inertia_number", 1e-3, Range::open_closed(0, 1));
  c.max_steps = static_cast<std::uint64_t>(r.integer_or("max_steps", 3'000'000, 1, std::int64_t{1} << 40));
  if (r.ok() && c.slow_inertia_number > c.fast_inertia_number)
    r.fail("slow_inertia_number", "must not exceed fast_inertia_number");
  return c;
}

namespace {

/// The scene in `doc`; `path` names it in messages, relative paths resolve against `base`.
Result<Scene> scene_from_json(const nlohmann::json& doc, const std::string& path, const std::filesystem::path& base) {
  ObjectReader r(doc, path);
  Scene s;
  s.source_text = doc.dump(2);
  auto resolve = [&](const std::string& p) {
    const std::filesystem::path q(p);
    return (q.is_absolute() ? q : base / q).lexically_normal().string();
  };
  bool n_particles_given = false;
  {
    ObjectReader sample = r.object("sample");
    n_particles_given = sample.has("n_particles");
    s.sample = read_sample(sample);
  }
  {
    ObjectReader material = r.object("material");
    s.model = read_material(material);
  }
  if (auto numerics = r.optional_object("numerics")) s.numerics = read_numerics(*numerics);
  const double Pc = 1e3 * r.number("Pc_kPa", Range::open_closed(0, kMaxStress_kPa));
  if (auto prep = r.optional_object("preparation")) {
    s.preparation = read_preparation(*prep, Pc);
  } else {
    s.preparation.Pc_Pa = Pc;
  }
  if (r.has("packing_file")) {
    s.packing_file = resolve(r.string("packing_file"));
    if (r.ok() && !std::filesystem::is_regular_file(*s.packing_file))
      r.fail("packing_file", "is not a readable file (" + *s.packing_file +
                                 (std::filesystem::exists(*s.packing_file) ? "" : ": " + config::unreadable_reason(*s.packing_file)) + ")");
    if (n_particles_given) s.packing_n_particles = s.sample.n_particles;
  }
  if (auto p = r.optional_object("path")) {
    PathOptions o;
    const std::string kind = p->choice("kind", {"drained", "undrained", "constant_q"});
    o.kind = kind == "drained" ? PathKind::kDrained : (kind == "undrained" ? PathKind::kUndrained : PathKind::kConstantQ);
    o.Pc_Pa = Pc;
    o.inertia_number = p->number_or("inertia_number", 1.65e-4, Range::open_closed(0, 1));
    o.eps_a_max = 1e-2 * p->number_or("eps_a_max_pct", kind == "undrained" ? 15 : 30, Range::open_closed(0, 100));
    o.record_every_eps = 1e-2 * p->number_or("record_every_pct", 0.1, Range::open_closed(0, 10));
    o.damping = p->number_or("damping", 0, Range::closed_open(0, 1));
    // The stress servo and its health check (PathOptions, DrainedOptions).
    o.lateral_rate_factor = p->number_or("lateral_rate_factor", o.lateral_rate_factor, Range::open_closed(0, 1e6));
    o.lateral_cap_inertia_number =
        p->number_or("lateral_cap_inertia_number", o.lateral_cap_inertia_number, Range::closed(0, 1));
    o.drained.max_confinement_error =
        1e-2 * p->number_or("max_confinement_error_pct", 100 * o.drained.max_confinement_error, Range::open_closed(0, 100));
    if (o.kind == PathKind::kConstantQ) {
      o.constant_q.q_target_Pa = 1e3 * p->number("q_kPa", Range::open_closed(0, kMaxStress_kPa));
      o.constant_q.unloading_rate_factor = p->number_or("unloading_rate_factor", 10, Range::above(0));
      o.constant_q.failure_strain = 1e-2 * p->number_or("failure_strain_pct", 5, Range::open(0, 100));
    }
    s.residual_from_eps = 1e-2 * p->number_or("residual_from_pct", 25, Range::closed_open(0, 100));
    // A residual window that starts beyond the end of the path is empty, and φ0 would be NaN.
    // Written by the user, that is a mistake; left at its default on a short path (an undrained
    // test to 15 %, say), the summary reports no φ0 and says why.
    if (p->ok() && p->has("residual_from_pct") && s.residual_from_eps >= o.eps_a_max) {
      char b[160];
      std::snprintf(b, sizeof b, "must be below eps_a_max_pct = %g: the residual window would be empty",
                    100 * o.eps_a_max);
      p->fail("residual_from_pct", b);
    }
    s.path = o;
  }
  const std::string output = r.string_or("output", "out");
  s.output_dir = resolve(output);
  // "" would resolve to the scene's own folder (or to nothing): say so rather than guess.
  if (r.ok())
    if (const std::string problem = output_folder_problem(output.empty() ? output : s.output_dir); !problem.empty())
      r.fail("output", problem);
  if (Status st = r.finish(); !st) return st;
  // The engine's own checks, should a value get past the reader's ranges: still name the file.
  const auto in_file = [&](const Status& st) { return Status::Invalid(path + ": " + st.message()); };
  if (Status st = s.model.validate(); !st) return in_file(st);
  if (Status st = s.numerics.validate(); !st) return in_file(st);
  if (Status st = s.preparation.validate(); !st) return in_file(st);
  if (s.path)
    if (Status st = s.path->validate(); !st) return in_file(st);
  // A cell too small for the sample is caught before any simulation: estimate the cell of the
  // densest state (solid fraction 0.7) against the minimum the neighbour list needs.
  if (!s.packing_file)
    if (const std::string problem = cell_size_problem(s.sample, s.numerics.skin_per_diameter); !problem.empty())
      return Status::Invalid(path + ": key 'sample.n_particles' " + problem);
  return s;
}

}  // namespace

Result<Scene> load_scene(const std::string& path) {
  auto json = config::read_json_file(path);
  if (!json.ok()) return json.status();
  return scene_from_json(json.value(), path, std::filesystem::path(path).parent_path());
}

Result<Scene> parse_scene_text(std::string_view text, const std::string& name, const std::string& base_dir) {
  auto json = config::parse_json_text(text, name);
  if (!json.ok()) return json.status();
  return scene_from_json(json.value(), name, std::filesystem::path(base_dir));
}

}  // namespace grainfit
