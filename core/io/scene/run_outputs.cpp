#include "grainfit/scene/run_outputs.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grainfit/build_info.hpp"
#include "grainfit/plot/png_plot.hpp"
#include "grainfit/scene/atomic_file.hpp"

namespace grainfit {
namespace fs = std::filesystem;

Table history_table(const std::vector<HistoryRow>& h) {
  Table t;
  t.names = {"eps_a_pct", "eps_v_pct", "q_kPa", "p_kPa", "sigma1_kPa", "sigma3_kPa", "porosity", "coordination",
             "mechanical_coordination", "unbalanced_force", "inertia_number", "time_s", "wall_s", "step", "stage",
             "servo_error_pct"};
  t.units = {"%", "%", "kPa", "kPa", "kPa", "kPa", "-", "-", "-", "-", "-", "s", "s", "-", "-", "% of Pc"};
  t.columns.assign(t.names.size(), {});
  for (const HistoryRow& r : h) {
    const double v[] = {100 * r.eps_a, 100 * r.eps_v, r.q_Pa / 1e3, r.p_Pa / 1e3, r.sigma1_Pa / 1e3, r.sigma3_Pa / 1e3,
                        r.porosity, r.coordination, r.mechanical_coordination, r.unbalanced_force, r.inertia_number,
                        r.time_s, r.wall_s, static_cast<double>(r.step), static_cast<double>(r.stage),
                        100 * r.servo_error};
    for (std::size_t c = 0; c < t.names.size(); ++c) t.columns[c].push_back(v[c]);
  }
  return t;
}

Table preparation_table(const PreparationResult& p) {
  Table t;
  t.names = {"stage", "step", "time_s", "porosity", "unbalanced_force", "p_kPa", "coordination", "stress_error"};
  t.units = {"-", "-", "s", "-", "-", "kPa", "-", "-"};
  t.columns.assign(t.names.size(), {});
  for (const PreparationRecord& r : p.history) {
    const double v[] = {static_cast<double>(r.stage), static_cast<double>(r.step), r.time_s, r.porosity,
                        r.unbalanced_force, r.p_Pa / 1e3, r.coordination, r.stress_error};
    for (std::size_t c = 0; c < t.names.size(); ++c) t.columns[c].push_back(v[c]);
  }
  return t;
}

namespace {

std::string curves_csv(const Scene& scene, const PathResult& r) {
  std::ostringstream s;
  const PathSummary& m = r.summary;
  s << "# test: " << path_name(scene.path->kind) << "; Pc_kPa: " << scene.path->Pc_Pa / 1e3 << "; n0: " << m.n0
    << "; source: grainfit dem run\n";
  s << "# phi_peak_deg: " << m.phi_peak_deg << "; phi_residual_deg: " << m.phi_residual_deg
    << "; max_contraction_pct: " << 100 * m.max_contraction << "; dilatancy_end: " << m.dilatancy_end
    << "; max_servo_error_pct: " << 100 * m.max_servo_error << "\n";
  // The cell integrates logarithmic strains, laboratory curves are conventional: the file says
  // which it holds, with the grainfit CSV's 'strain' key, so it is never compared unconverted.
  s << "# strain: log (axial and volumetric strains are logarithmic: eps_a = -ln(H/H0), eps_v = -ln(V/V0))\n";
  s << "eps_a_pct,q_kPa,eps_v_pct,p_kPa,porosity\n";
  for (const HistoryRow& h : r.history)
    s << 100 * h.eps_a << "," << h.q_Pa / 1e3 << "," << 100 * h.eps_v << "," << h.p_Pa / 1e3 << "," << h.porosity << "\n";
  return s.str();
}

Status curves_png(const Scene& scene, const SceneRun& run, const fs::path& path) {
  using namespace plot;
  Figure fig;
  fig.width_px = 1500;
  fig.height_px = 900;
  fig.columns = 2;
  std::ostringstream title;
  title << path_name(scene.path->kind) << " triaxial, Pc = " << scene.path->Pc_Pa / 1e3 << " kPa, N = "
        << scene.sample.n_particles << ", n0 = " << run.path->summary.n0;
  fig.title = title.str();
  Series q, ev, pq, por;
  for (const HistoryRow& h : run.path->history) {
    q.x.push_back(100 * h.eps_a);
    q.y.push_back(h.q_Pa / 1e3);
    ev.x.push_back(100 * h.eps_a);
    ev.y.push_back(100 * h.eps_v);
    pq.x.push_back(h.p_Pa / 1e3);
    pq.y.push_back(h.q_Pa / 1e3);
  }
  q.label = ev.label = pq.label = "DEM";
  q.color = ev.color = pq.color = palette(0);
  Panel a{.title = "Deviator stress", .x_label = "εa [%]", .y_label = "q [kPa]", .series = {q}};
  Panel b{.title = "Volumetric strain (contraction +)", .x_label = "εa [%]", .y_label = "εv [%]", .series = {ev}};
  Panel c{.title = "Stress path", .x_label = "p′ [kPa]", .y_label = "q [kPa]", .series = {pq}};
  fig.panels = {a, b, c};
  if (run.prepared) {
    Series n, uf;
    for (const PreparationRecord& r : run.preparation.history) {
      n.x.push_back(static_cast<double>(r.step));
      n.y.push_back(r.porosity);
      uf.x.push_back(static_cast<double>(r.step));
      uf.y.push_back(r.unbalanced_force);
    }
    n.label = "porosity";
    n.color = palette(1);
    uf.label = "Uf";
    uf.color = palette(3);
    // Fig. 6: compaction then release (adhesion off), porosity and unbalanced force.
    Panel d{.title = "Preparation: porosity", .x_label = "step", .y_label = "n [-]", .series = {n}};
    Panel e{.title = "Preparation: unbalanced force", .x_label = "step", .y_label = "Uf [-]", .series = {uf}};
    e.log_y = true;
    fig.panels.push_back(d);
    fig.panels.push_back(e);
    fig.height_px = 1300;
  }
  return write_png(fig, path.string());
}

}  // namespace

Status write_outputs(const Scene& scene, const SceneRun& run) {
  const fs::path dir(scene.output_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::Error(ErrorCode::kIo, "cannot create output folder " + dir.string() + ": " + ec.message());
  // history.h5 is assembled in a temporary file and renamed at the end: never half written.
  const fs::path h5 = dir / "history.h5";
  TemporaryFile temporary{temporary_name(h5)};
  const std::string& tmp = temporary.path;
  fs::remove(tmp, ec);
  Attributes meta;
  meta.text["scene"] = scene.source_text;
  meta.text["software"] = "grainfit dem";
  // Provenance: which code made this file.
  const BuildInfo build = build_info();
  meta.text["grainfit_version"] = build.version;
  meta.text["grainfit_commit"] = build.commit;
  meta.text["build_type"] = build.build_type;
  meta.text["compiler"] = build.compiler;
  meta.text["build_flags"] = build.flags;
  meta.number["wall_time_s"] = run.wall_time_s;
  if (run.prepared) {
    meta.number["porosity_after_compaction"] = run.preparation.porosity_after_compaction;
    meta.number["n0"] = run.preparation.porosity;
    meta.number["compaction_steps"] = static_cast<double>(run.preparation.compaction_steps);
    meta.number["release_steps"] = static_cast<double>(run.preparation.release_steps);
    if (Status s = save_table(tmp, "/preparation", preparation_table(run.preparation)); !s) return s;
    if (Status s = save_packing(tmp, "/packing_prepared", run.prepared_packing); !s) return s;
  }
  if (run.path) {
    const PathSummary& m = run.path->summary;
    meta.number["phi_peak_deg"] = m.phi_peak_deg;
    meta.number["phi_residual_deg"] = m.phi_residual_deg;
    meta.number["max_contraction"] = m.max_contraction;
    meta.number["dilatancy_end"] = m.dilatancy_end;
    meta.number["max_servo_error"] = m.max_servo_error;          // of Pc
    meta.number["max_isochoric_error"] = m.max_isochoric_error;  // |εv|
    meta.number["trajectory_version"] = kTrajectoryVersion;
    meta.number["path_steps"] = static_cast<double>(run.path->steps);
    meta.number["path_wall_s"] = run.path->wall_time_s;
    if (Status s = save_table(tmp, "/history", history_table(run.path->history)); !s) return s;
  }
  if (Status s = save_attributes(tmp, "/metadata", meta); !s) return s;
  if (Status s = save_packing(tmp, "/packing", run.final_packing); !s) return s;
  if (Status s = publish(temporary, h5); !s) return s;
  if (run.path) {
    if (Status s = write_file_atomically(dir / "curves.csv", curves_csv(scene, *run.path)); !s) return s;
    if (Status s = curves_png(scene, run, dir / "curves.png"); !s) return s;
  }
  return Status::Ok();
}

}  // namespace grainfit
