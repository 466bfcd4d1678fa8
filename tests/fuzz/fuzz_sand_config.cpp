// Fuzzes load_calibration_config (sand.json). The config loads its curve files relative to its
// own folder, so the work folder holds copies of the shipped curves (the table 2 twin CSVs and the
// Karlsruhe STDB file): a config that names them gets through the curve loading, the replicate
// averaging and the cross-field checks.
//
// Input format: the config, optionally followed by a line "=====fuzz.csv=====" and the text of
// a curve file written as fuzz.csv next to it, so the curves a config loads are fuzzed too.
#include <cstdlib>
#include <filesystem>

#include "fuzz_util.hpp"
#include "grainfit/calibrate/config.hpp"

namespace {
constexpr std::string_view kSeparator = "\n=====fuzz.csv=====\n";
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  for (const char* f : {"data/table2-twin/drained_100kPa.csv", "data/table2-twin/drained_200kPa.csv",
                        "data/table2-twin/drained_200kPa_seed2.csv", "data/table2-twin/drained_400kPa.csv",
                        "data/table2-twin/undrained_200kPa.csv",
                        "data/karlsruhe/karlsruhe_fine_sand_loose_TMD1-5.csv"})
    grainfit::fuzz::copy_from_source(f);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text = grainfit::fuzz::as_text(data, size);
  const auto cut = text.find(kSeparator);
  if (cut != std::string_view::npos) {
    grainfit::fuzz::write_file("fuzz.csv", text.substr(cut + kSeparator.size()));
    text = text.substr(0, cut);
  } else {
    std::error_code ec;  // no stale curve from an earlier input: each run depends on its input only
    std::filesystem::remove(grainfit::fuzz::work_dir() / "fuzz.csv", ec);
  }
  const std::string path = grainfit::fuzz::write_file("sand.json", text);
  auto config = grainfit::calibrate::load_calibration_config(path);
  grainfit::fuzz::explain("load_calibration_config", config.status().message());
  if (!config.ok()) {
    if (config.status().message().empty()) std::abort();
    return 0;
  }
  grainfit::calibrate::CalibrationConfig c = std::move(config).value();
  // What the pipeline relies on in an accepted config.
  bool drained_calibration = false;
  for (const grainfit::calibrate::LabTest& t : c.tests) {
    if (t.replicates.empty() || t.eps_a_pct.size() != t.q_kPa.size() || t.group >= c.groups.size()) std::abort();
    if (t.calibration() && t.drained() && !t.eps_v_pct.empty()) drained_calibration = true;
  }
  for (const grainfit::calibrate::DensityGroup& g : c.groups)
    if (g.tests.empty()) std::abort();
  if (!drained_calibration) std::abort();
  grainfit::calibrate::apply_quick_preset(c);
  return 0;
}
