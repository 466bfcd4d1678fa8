#pragma once
// HDF5 files for DEM packings (restart checkpoints) and run histories (column tables).
//
// One file may hold many groups: save_* opens the file read-write when it exists (creating it
// otherwise) and replaces only the named group, so a run's history.h5 can carry its histories,
// its metadata and its final packing side by side. Every function returns its errors as values
// naming the file, the group and the dataset; HDF5's own error printing is silenced while a
// call runs. Calls are serialised on a process-wide lock (the HDF5 library is not reentrant).
//
// Layout of a packing group G (h5py: f["/packing/particles/position"][:]):
//   G                 attrs: format = "grainfit.packing", format_version = 1, the user's
//                     text_attributes (strings) and number_attributes (doubles)
//   G/particles/      position, velocity, angular_velocity, force, torque (N×3 double),
//                     radius, mass, inv_mass, inv_inertia (N double), id (N uint32)
//   G/cell/           length, reference_length, velocity_gradient (3 double)
//   G/contacts/       i, j (M uint32), image (M×3 int8), flags (M uint8),
//                     shear_force, rolling_moment (M×3 double), twisting_moment (M double)
//   G/model           one attribute per ContactModel field, named as the field
// Every dataset carries a `unit` string attribute ("m", "m/s", "N·m", "1" for pure numbers).
//
// Layout of a table group T: attrs format = "grainfit.table", format_version = 1,
// columns = [names in order] and the caller's attributes; one 1-D double dataset per column,
// named as the column, with its `unit`.
#include <map>
#include <string>
#include <vector>

#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/material.hpp"
#include "grainfit/particles.hpp"
#include "grainfit/status.hpp"

namespace grainfit {

/// Everything needed to restart a simulation exactly.
struct Packing {
  Particles particles;  ///< all arrays
  PeriodicCell cell;
  /// Only rows with kTouching are stored (the others carry no history and the next list
  /// rebuild recreates them). Loaded tables hold identity and history; force_on_j and torque
  /// are zero and the gather index is empty until the engine's next pass and rebuild.
  PairTable contacts;
  ContactModel model;
  /// Provenance: scene JSON, grainfit version, seed, stage name, ... (no NUL characters).
  std::map<std::string, std::string> text_attributes;
  /// e.g. n0, Pc_Pa, time_s, step. The engine's clock and switches (time, step count,
  /// adhesion on) are not part of Particles/PairTable, so a caller that restarts must put them
  /// here.
  std::map<std::string, double> number_attributes;
};

inline constexpr const char* kDefaultPackingGroup = "/packing";

/// Writes `p` to `group` (e.g. "/packing" or "/packings/after_release"; parents are created) of
/// the HDF5 file at `path`, replacing whatever the group held. Validates `p` first, so an
/// invalid packing leaves the file untouched. Replacing a group inside an existing file is not
/// atomic; use save_packing_file_atomic for checkpoints.
Status save_packing(const std::string& path, const std::string& group, const Packing& p);

/// Reads a packing written by save_packing and checks it: array lengths agree, radii and masses
/// positive, contact rows touching, i < j < N and sorted by (i, j) without repeats.
Result<Packing> load_packing(const std::string& path, const std::string& group = kDefaultPackingGroup);

/// Writes a fresh file holding only `p` (at `group`) to path + ".tmp", flushes it to disk and
/// renames it over `path`, so a crash never leaves a half-written checkpoint at `path`.
/// On failure the .tmp file is removed and `path` is unchanged.
Status save_packing_file_atomic(const std::string& path, const Packing& p,
                                const std::string& group = kDefaultPackingGroup);

/// A column-major time series: columns[k] holds the values of names[k], in units[k].
struct Table {
  std::vector<std::string> names;
  std::vector<std::string> units;
  std::vector<std::vector<double>> columns;
};

/// Writes `t` to `group`, replacing it. Names must be unique, non-empty, without '/', and not
/// "."; names, units and columns must have the same count and all columns the same length.
/// `attrs` become string attributes of the group (read them back with load_attributes).
Status save_table(const std::string& path, const std::string& group, const Table& t,
                  const std::map<std::string, std::string>& attrs = {});
Result<Table> load_table(const std::string& path, const std::string& group);

/// The user attributes of a group (text and number), e.g. a run's metadata.
struct Attributes {
  std::map<std::string, std::string> text;
  std::map<std::string, double> number;
};

/// Writes a group holding only attributes (format = "grainfit.attributes"), replacing it.
Status save_attributes(const std::string& path, const std::string& group, const Attributes& a);
/// Reads the scalar string and number attributes of any group (a packing's, a table's, or a
/// metadata group's), leaving out the format markers (format, format_version, columns).
/// Integer attributes (as written by other tools) come back as doubles.
Result<Attributes> load_attributes(const std::string& path, const std::string& group);

}  // namespace grainfit
