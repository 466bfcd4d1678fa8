#pragma once
// Experimental triaxial curves: loading, validation and resampling.
//
// Two file formats are read:
//  - the grainfit CSV (design.md §5): '#' metadata lines "key: value; key: value", a header of
//    columns whose names carry their unit (eps_a_pct, q_kPa, and eps_v_pct for drained or p_kPa
//    for undrained tests), then one line of numbers per point;
//  - the Sand Triaxial Test Database (STDB) format: one file per material, with sections
//    "# ===== [k] NAME =====" (FILE_INFO, SOURCES, INDEX_PROPERTIES, PARTICLE_SIZE_DISTRIBUTION,
//    TEST_PROGRAMME, TEST_DATA), each a CSV table with quoted fields; one test is picked by id.
//
// Every message names the file and, where it applies, the line and column, so the user can fix
// the file without reading code. Errors are values: nothing here throws or aborts.
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "grainfit/status.hpp"

namespace grainfit::calibrate {

/// How a file's strains are defined. Laboratory curves use conventional strains (ΔH/H0, ΔV/V0);
/// the DEM cell (and YADE) integrate logarithmic ones (−ln(H/H0), −ln(V/V0)). At 20 % the two
/// differ by 2.3 %, so a curve must say which it holds before it is compared with a simulation
/// (conversions: grainfit/calibrate/strain_measure.hpp).
enum class StrainMeasure { kEngineering, kLog };

/// One triaxial test: its curves and what is known of the sample before shearing.
/// Units are in the field names; soil mechanics signs (compression and contraction positive).
struct Curve {
  std::string file;     ///< the file it was read from
  std::string test_id;  ///< STDB test id ("TMD3"); grainfit CSV: metadata 'test_id', else the file's stem
  std::string kind;     ///< "drained" or "undrained"
  double Pc_kPa = 0.0;  ///< confining pressure (STDB: sigma_r0, the radial stress before shearing)
  /// Void ratio and porosity before shearing. When the file gives only one of them the other is
  /// derived (n = e / (1 + e)), since they describe the same state.
  std::optional<double> e0;
  std::optional<double> n0;
  std::vector<double> eps_a_pct;  ///< axial strain, %, strictly increasing
  std::vector<double> q_kPa;      ///< deviator stress sigma_1 - sigma_3, kPa
  std::vector<double> eps_v_pct;  ///< volumetric strain, %, contraction positive; empty if not given
  std::vector<double> p_kPa;      ///< mean effective stress, kPa; empty if not given
  /// Measured radial (cell) stress per point, kPa; empty when the file has none (then Pc holds).
  /// grainfit CSV: column sigma3_kPa; STDB: sigma_r[kPa].
  std::vector<double> sigma3_kPa;
  /// The measure of eps_a_pct and eps_v_pct. Engineering unless the file says otherwise, since
  /// that is laboratory practice; grainfit CSV: metadata '# strain: log' or '# strain: engineering'.
  StrainMeasure strain_measure = StrainMeasure::kEngineering;
  std::map<std::string, std::string> metadata;  ///< every metadata entry of the file, as text
  std::string source;  ///< citation, DOI and licence: keep it with the data wherever it goes
  /// Unusual but possible values, found by check_plausible (each names the file and column).
  std::vector<std::string> warnings;

  std::size_t size() const { return eps_a_pct.size(); }
  bool drained() const { return kind == "drained"; }
};

/// Reads a grainfit CSV curve. Rejects (file, line and column in the message): a missing file, a
/// directory, an empty file, no or duplicate 'Pc_kPa' metadata, unknown column names (with the
/// allowed list and a suggestion), missing required columns, a line whose number of fields differs
/// from the header's, an empty or non-finite value, axial strain that does not increase strictly,
/// fewer than 3 points, a sigma3_kPa value that is not > 0 and <= 1e9, and a metadata 'strain'
/// whose first word is not log, engineering or conventional (or that appears twice).
Result<Curve> load_curve_csv(const std::string& path);

// --- Sand Triaxial Test Database ------------------------------------------------------------

struct GradationPoint {
  double diameter_mm;
  double finer_pct;  ///< percentage by weight finer than diameter_mm
};

/// A row of INDEX_PROPERTIES ("median grain size, d50, 0.14, mm").
struct IndexProperty {
  std::string name;
  std::string text;             ///< the value as written ("" when not available)
  std::optional<double> value;  ///< the value when it is a number
  std::string unit;
};

/// A row of SOURCES.
struct StdbSource {
  std::string id, role, citation, doi_or_url, type;
};

/// A row of TEST_PROGRAMME. Empty cells (not available) are empty optionals.
struct StdbTest {
  std::string id;
  std::string drainage;  ///< "drained" or "undrained" in the database
  std::string test_type, loading, consolidation, source_id, notes;
  std::optional<double> sigma_r0_kPa;  ///< radial effective stress before shearing
  std::optional<double> sigma_v0_kPa;  ///< vertical effective stress before shearing
  std::optional<double> e0;            ///< void ratio before shearing
  std::optional<double> Dr0_pct;       ///< relative density before shearing
  std::optional<std::size_t> n_points;  ///< points the programme announces
  std::size_t data_rows = 0;           ///< rows this file's TEST_DATA holds for the test
  std::size_t line = 0;                ///< line of the row in the file
};

/// Everything an STDB file says about its material, without the curves themselves.
struct StdbMaterial {
  std::string file;
  std::string name;     ///< FILE_INFO material_name
  std::string license;  ///< FILE_INFO license
  std::map<std::string, std::string> info;  ///< FILE_INFO, key -> value
  std::vector<StdbSource> sources;
  std::map<std::string, IndexProperty> index_properties;  ///< by symbol: d50, Cu, Gs, e_max, e_min, phi_c, ...
  /// Grain size distribution (the first sieving when the file has several), diameter increasing.
  std::vector<GradationPoint> psd;
  std::vector<StdbTest> tests;        ///< TEST_PROGRAMME, in file order
  std::vector<std::string> preamble;  ///< '#' lines before the first section (provenance notes)

  /// The numeric value of an index property, e.g. index("e_max").
  std::optional<double> index(const std::string& symbol) const;
  const StdbTest* find_test(const std::string& id) const;
  /// Ids of the tests that have rows in TEST_DATA (a subset file may list more in its programme).
  std::vector<std::string> tests_with_data() const;
  /// Citation line for a test: its source's citation and DOI, the database and the licence.
  std::string citation(const StdbTest& test) const;
};

/// Reads the material sections of an STDB file (and counts the TEST_DATA rows of each test).
Result<StdbMaterial> load_stdb(const std::string& path);

/// Reads one test of an STDB file as a Curve: q = sigma_v - sigma_r, p = (sigma_v + 2 sigma_r) / 3,
/// sigma3_kPa = sigma_r, Pc_kPa = sigma_r0, e0 (and n0) from the programme, engineering strains. An unknown test_id is an error that lists
/// the tests available.
Result<Curve> load_stdb_test(const std::string& path, const std::string& test_id);

/// Whether the file looks like an STDB file (a "# ===== [k] NAME" section line near the top), so
/// one 'file' key can accept either format. False for a file that cannot be read.
bool is_stdb_file(const std::string& path);

/// The values' plausibility for a triaxial compression test, which the readers cannot judge:
/// errors for what cannot be meant (axial strains all <= 0 or below -0.05 %, a largest axial
/// strain below 1 % or a drained |eps_v| below 0.1 % up to >= 5 % axial strain, both the mark of
/// a column of fractions; q never positive or flat within 1 % of Pc; a drained peak beyond a
/// 60 deg friction angle), warnings appended to `warnings` for the unusual (a drained peak below
/// 10 deg). load_curve applies it to both formats.
Status check_plausible(Curve& curve);

/// Either format: an STDB file needs `test_id`; a grainfit CSV holds one curve and accepts an
/// empty `test_id` or its own.
Result<Curve> load_curve(const std::string& path, const std::string& test_id = {});

/// y(x) linearly interpolated at each grid value; NaN outside [x.front(), x.back()] (no
/// extrapolation) and for a NaN grid value. x must be strictly increasing (as every loaded curve
/// is) and as long as y; otherwise the result is all NaN.
std::vector<double> resample(const std::vector<double>& x, const std::vector<double>& y,
                             const std::vector<double>& grid);

}  // namespace grainfit::calibrate
