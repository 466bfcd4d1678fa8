#pragma once
// The two-panel triaxial chart the plot tests draw (a DEM curve and a dashed reference curve of
// q, and εv): one definition for test_png_plot and test_chart_content.
#include <cmath>
#include <string>
#include <vector>

#include "grainfit/plot/png_plot.hpp"

namespace grainfit::testing {

inline plot::Figure triaxial_figure(int points, const std::string& reference_label) {
  using namespace plot;
  std::vector<double> strain, q, qv, ev;
  for (int i = 0; i <= points; ++i) {
    const double ea = 0.2 * i / points;
    strain.push_back(ea);
    q.push_back(300.0 * ea / (0.01 + ea));
    qv.push_back(250.0 * ea / (0.02 + ea));
    ev.push_back(-0.02 * std::sin(30.0 * ea) + 0.05 * ea);
  }
  Figure fig;
  fig.title = "Triaxial test";
  fig.panels.push_back({.title = "Deviator stress",
                        .x_label = "εa [-]",
                        .y_label = "q [kPa]",
                        .series = {{.label = "DEM", .x = strain, .y = q, .color = palette(0)},
                                   {.label = reference_label, .x = strain, .y = qv, .color = palette(1), .dashed = true}}});
  fig.panels.push_back({.title = "Volumetric strain",
                        .x_label = "εa",
                        .y_label = "εv",
                        .series = {{.label = "εv", .x = strain, .y = ev, .color = palette(2)}}});
  return fig;
}

}  // namespace grainfit::testing
