#pragma once
// What the figure layout (render.cpp) draws on: a Canvas with rectangles, strokes, markers and
// text. Two implement it: the bitmap canvas (render.cpp: the raster primitives of this folder
// and the embedded 5x9 font) and the cairo canvas (cairo/cairo_canvas.cpp, built when cairo is
// found: anti-aliased paths, DejaVu Sans, PNG and SVG surfaces). The layout asks the canvas for
// its text metrics, so one layout serves both fonts.
#include <string>
#include <string_view>
#include <vector>

#include "grainfit/plot/png_plot.hpp"

namespace grainfit::plot::detail {

class Canvas {
 public:
  virtual ~Canvas() = default;
  /// Integer rectangles land on whole pixels in both canvases: grid lines, ticks and frames are
  /// crisp one-pixel lines.
  virtual void fill_rect(Rect r, Rgb c, double alpha = 1.0) = 0;
  void rect_outline(Rect r, Rgb c) {
    if (r.width() <= 0 || r.height() <= 0) return;
    fill_rect({r.x0, r.y0, r.x1, r.y0 + 1}, c);
    fill_rect({r.x0, r.y1 - 1, r.x1, r.y1}, c);
    fill_rect({r.x0, r.y0, r.x0 + 1, r.y1}, c);
    fill_rect({r.x1 - 1, r.y0, r.x1, r.y1}, c);
  }
  /// A polyline (NaN points break it, a lone point between gaps shows as a dot), clipped to clip.
  virtual void polyline(const std::vector<PointPx>& points, Rgb c, double width_px, bool dashed, Rect clip) = 0;
  /// Filled discs centred on the points, clipped to clip.
  virtual void markers(const std::vector<PointPx>& points, Rgb c, double radius_px, Rect clip) = 0;

  virtual int text_width(std::string_view utf8) const = 0;
  virtual int text_height() const = 0;  ///< the line box, ascender to descender
  /// From the top of the line box to the middle of the capitals: what a label is centred on.
  virtual double cap_middle() const = 0;
  /// (x, y) is the top-left corner of the line box.
  virtual void text(int x, int y, std::string_view utf8, Rgb c) = 0;
  /// A quarter turn counter-clockwise; (x, y) is the top-left corner of the turned box.
  virtual void text_vertical(int x, int y, std::string_view utf8, Rgb c) = 0;
  /// Whether the font has superscript digits and minus (log-axis labels "10⁻⁵" instead of "1e-5").
  virtual bool superscripts() const { return false; }
};

/// Checks a figure before anything is drawn (sizes, ranges, series lengths).
Status validate(const Figure& figure);
/// Lays the figure out and draws it; the canvas is white and figure-sized, the figure valid.
void draw_figure(Canvas& canvas, const Figure& figure);

/// Liang-Barsky: the parameter interval [t0, t1] of a->b inside the box, or false (stroke.cpp).
bool clip_segment(PointPx a, PointPx b, double x0, double y0, double x1, double y1, double& t0, double& t1);

#ifdef GRAINFIT_HAS_CAIRO
/// The figure drawn by cairo into a raster (cairo/cairo_canvas.cpp).
Result<Image> render_cairo(const Figure& figure);
/// The figure drawn by cairo's SVG surface into path (atomically, as write_png).
Status write_svg_cairo(const Figure& figure, const std::string& path);
#endif

}  // namespace grainfit::plot::detail
