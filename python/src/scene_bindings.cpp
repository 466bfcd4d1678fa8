// grainfit.run_scene and grainfit.load_history: one `dem run` from Python, and its file read back.
#include <pybind11/pybind11.h>

#include <cmath>
#include <string>

#include "bindings.hpp"
#include "convert.hpp"
#include "interrupt.hpp"
#include "grainfit/scene/run_outputs.hpp"
#include "grainfit/scene/run_scene.hpp"

namespace py = pybind11;

namespace grainfit::python {
namespace {

const char* stage_name(SceneStage s) {
  switch (s) {
    case SceneStage::kSetup: return "setup";
    case SceneStage::kPreparation: return "preparation";
    case SceneStage::kPath: return "path";
    case SceneStage::kDone: return "done";
  }
  return "?";
}

/// The numbers `dem run` prints and writes (curves.csv's header, history.h5's /metadata), with
/// units in their names as in curves.csv.
py::dict summary_of(const SceneRun& run) {
  py::dict s;
  if (run.prepared) {
    s["porosity_after_compaction"] = run.preparation.porosity_after_compaction;
    s["n0"] = run.preparation.porosity;
    s["compaction_steps"] = run.preparation.compaction_steps;
    s["release_steps"] = run.preparation.release_steps;
    s["preparation_wall_s"] = run.preparation.wall_time_s;
  }
  if (run.path) {
    const PathSummary& m = run.path->summary;
    s["n0"] = m.n0;
    s["phi_peak_deg"] = m.phi_peak_deg;
    s["eps_a_at_peak_pct"] = 100 * m.eps_a_at_peak;
    s["phi_residual_deg"] = m.phi_residual_deg;
    s["max_contraction_pct"] = 100 * m.max_contraction;
    s["dilatancy_end"] = m.dilatancy_end;
    s["q_peak_kPa"] = m.q_peak_Pa / 1e3;
    s["failed"] = m.failed;
    if (m.failed) {
      s["failure_p_kPa"] = m.failure_p_Pa / 1e3;
      s["failure_q_kPa"] = m.failure_q_Pa / 1e3;
      s["failure_eps_a_pct"] = 100 * m.failure_eps_a;
    }
    s["path_steps"] = run.path->steps;
    s["path_wall_s"] = run.path->wall_time_s;
  }
  s["wall_time_s"] = run.wall_time_s;
  return s;
}

py::dict result_of(const Scene& scene, const SceneRun& run, bool written) {
  py::dict r;
  r["ok"] = run.ok();
  r["error"] = run.status.message();
  r["stage"] = stage_name(run.stage);
  r["summary"] = summary_of(run);
  const Table history = history_table(run.path ? run.path->history : std::vector<HistoryRow>{});
  r["history"] = table_columns(history);
  r["history_units"] = table_units(history);
  const Table prep = preparation_table(run.preparation);
  r["preparation"] = table_columns(prep);
  r["preparation_units"] = table_units(prep);
  r["output_dir"] = scene.output_dir;
  r["outputs_written"] = written;
  return r;
}

/// Runs a parsed scene without the GIL, Ctrl-C checked between steps.
py::dict run(Result<Scene> scene_or, const std::string& name, int threads, bool write) {
  if (!scene_or.ok()) throw py::value_error(scene_or.status().message());
  Scene scene = std::move(scene_or).value();
  if (threads < 0 || threads > 1024)
    throw py::value_error("threads = " + std::to_string(threads) + " is out of range; expected a whole number of threads in [0, 1024] (0: all cores)");
  if (threads > 0) scene.numerics.threads = threads;
  InterruptCheck interrupt;
  SceneRunCallbacks callbacks;
  callbacks.preparation = [&](const PreparationRecord&) { return interrupt.keep_going(); };
  callbacks.path = [&](const HistoryRow&) { return interrupt.keep_going(); };
  SceneRun result;
  Status written = Status::Error(ErrorCode::kIo, "not written");
  {
    py::gil_scoped_release nogil;
    result = run_scene(scene, name, callbacks);
    if (write && result.ok() && !interrupt.interrupted()) written = write_outputs(scene, result);
  }
  interrupt.rethrow_if_interrupted();
  if (result.bad_input()) throw py::value_error(result.status.message());
  if (write && result.ok() && !written.ok()) {
    PyErr_SetString(PyExc_OSError, written.message().c_str());
    throw py::error_already_set();
  }
  return result_of(scene, result, write && written.ok());
}

py::dict load_history(const std::string& path) {
  Result<Attributes> meta = Status::Invalid("unset");
  Result<Table> history = Status::Invalid("unset"), prep = Status::Invalid("unset");
  {
    py::gil_scoped_release nogil;
    meta = load_attributes(path, "/metadata");
    if (meta.ok()) history = load_table(path, "/history");
    if (meta.ok()) prep = load_table(path, "/preparation");
  }
  if (!meta.ok()) throw py::value_error(path + ": not a history.h5 of `dem run` (" + meta.status().message() + ")");
  const Attributes& a = meta.value();
  py::dict metadata;
  for (const auto& [k, v] : a.text) metadata[py::str(k)] = v;
  for (const auto& [k, v] : a.number) metadata[py::str(k)] = v;
  // The summary under the names run_scene gives it (max_contraction is a fraction in /metadata).
  py::dict s;
  const auto copy = [&](const char* from, const char* to, double scale = 1) {
    if (auto it = a.number.find(from); it != a.number.end()) s[to] = scale * it->second;
  };
  // Step counts are stored as doubles (HDF5 attributes of one type): whole numbers again.
  const auto copy_count = [&](const char* from, const char* to) {
    if (auto it = a.number.find(from); it != a.number.end()) s[to] = static_cast<std::uint64_t>(it->second);
  };
  copy("porosity_after_compaction", "porosity_after_compaction");
  copy("n0", "n0");
  copy_count("compaction_steps", "compaction_steps");
  copy_count("release_steps", "release_steps");
  copy("phi_peak_deg", "phi_peak_deg");
  copy("phi_residual_deg", "phi_residual_deg");
  copy("max_contraction", "max_contraction_pct", 100);
  copy("dilatancy_end", "dilatancy_end");
  copy_count("path_steps", "path_steps");
  copy("path_wall_s", "path_wall_s");
  copy("wall_time_s", "wall_time_s");
  py::dict r;
  // A preparation-only run has no /history, a loaded packing no /preparation: empty tables.
  const Table none;
  const Table& h = history.ok() ? history.value() : none;
  const Table& p = prep.ok() ? prep.value() : none;
  if (!s.contains("n0") && !h.columns.empty()) {
    // As the path's summary: the porosity at the start of the path (the packing was loaded).
    for (std::size_t c = 0; c < h.names.size(); ++c)
      if (h.names[c] == "porosity" && !h.columns[c].empty()) s["n0"] = h.columns[c].front();
  }
  r["summary"] = s;
  r["metadata"] = metadata;
  r["history"] = table_columns(h);
  r["history_units"] = table_units(h);
  r["preparation"] = table_columns(p);
  r["preparation_units"] = table_units(p);
  return r;
}

}  // namespace

void add_scene_bindings(py::module_& m) {
  m.def(
      "_run_scene_file",
      [](const std::string& path, int threads, bool write) { return run(load_scene(path), path, threads, write); },
      py::arg("path"), py::arg("threads"), py::arg("write_outputs"),
      "Runs the scene file at `path` as `dem run` does (see grainfit.run_scene).");
  m.def(
      "_run_scene_text",
      [](const std::string& text, const std::string& name, const std::string& base_dir, int threads, bool write) {
        return run(parse_scene_text(text, name, base_dir), name, threads, write);
      },
      py::arg("text"), py::arg("name"), py::arg("base_dir"), py::arg("threads"), py::arg("write_outputs"),
      "Runs a scene given as JSON text; `name` stands for the file in messages, relative paths "
      "resolve against `base_dir` (see grainfit.run_scene).");
  m.def("_load_history", &load_history, py::arg("path"), "Reads a history.h5 (see grainfit.load_history).");
}

}  // namespace grainfit::python
