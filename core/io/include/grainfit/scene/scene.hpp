#pragma once
// A virtual laboratory test as a JSON scene: sample, contact model, preparation (or a saved
// packing), loading path, numerics, output folder. Parsed and validated in one place before
// any simulation starts; keys carry their units (Pc_kPa, phi_c_deg, eps_a_max_pct).
#include <optional>
#include <string>
#include <string_view>

#include "grainfit/config/json_reader.hpp"
#include "grainfit/paths.hpp"
#include "grainfit/preparation.hpp"
#include "grainfit/sample.hpp"
#include "grainfit/simulation.hpp"

namespace grainfit {

struct Scene {
  SampleOptions sample;
  ContactModel model;
  SimulationOptions numerics;
  CompactionOptions preparation;
  std::optional<std::string> packing_file;  ///< start from a saved packing instead of preparing
  /// sample.n_particles when the scene gives it beside packing_file: the packing must hold that
  /// many spheres (a mismatch is an error, not a silent choice of the file's count).
  std::optional<std::size_t> packing_n_particles;
  std::optional<PathOptions> path;          ///< absent: preparation only
  double residual_from_eps = 0.25;          ///< start of the φ0 window (axial strain)
  std::string output_dir;                   ///< absolute, or relative to the scene file
  std::string source_text;                  ///< the scene file as read (stored with the results)
};

/// Upper ends of values given in kPa: far beyond any sand, and low enough that the conversion to
/// Pa stays finite (1e308 kPa would be inf Pa and fail deep inside the engine).
inline constexpr double kMaxModulus_kPa = 1e12;
inline constexpr double kMaxStress_kPa = 1e9;

/// Why `dir` cannot be an output folder ("" if it can): the nearest part of the path that exists
/// must be a folder, or outputs could only fail to be written at the very end of a run.
std::string output_folder_problem(const std::string& dir);

/// Why this sample would be too small for the periodic cell once compacted ("" if it is not):
/// the cell at solid fraction 0.7 against the minimum the neighbour list needs.
std::string cell_size_problem(const SampleOptions& sample, double skin_per_diameter);

/// Reads the sections of a scene from an object reader (shared with sand.json parsing).
SampleOptions read_sample(config::ObjectReader& r);
ContactModel read_material(config::ObjectReader& r);
SimulationOptions read_numerics(config::ObjectReader& r);
CompactionOptions read_preparation(config::ObjectReader& r, double Pc_Pa);

/// Parses and validates a scene file. Relative paths resolve against the file's folder.
Result<Scene> load_scene(const std::string& path);

/// The same for a scene already in memory (from Python, say): `name` stands for the file in
/// messages, and relative paths (output, packing_file) resolve against `base_dir`.
Result<Scene> parse_scene_text(std::string_view text, const std::string& name, const std::string& base_dir);

}  // namespace grainfit
