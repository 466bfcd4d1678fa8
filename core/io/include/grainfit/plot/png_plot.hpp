#pragma once
// A small line-chart renderer for result figures (q-εa, εv-εa, p′-q, porosity-time, unbalanced
// force on a log axis, ...) behind one interface, plot::Figure, with two renderers:
//  - cairo (when the build found it, see core/CMakeLists.txt): anti-aliased paths, DejaVu Sans
//    (Debian's fonts-dejavu-core, through fontconfig), PNG and SVG output;
//  - the built-in bitmap renderer (always built, needs only libpng): our own anti-aliased
//    strokes and a hand-drawn 5x9 bitmap font, PNG only. It is the fallback when cairo is absent.
// Both share the layout (panels, ticks, legend placement), so a figure has the same parts in the
// same places either way; only the strokes and the type differ.
//
//   plot::Figure fig;
//   fig.panels.push_back({.title = "Deviator", .x_label = "εa", .y_label = "q [kPa]",
//                         .series = {{.label = "run", .x = ea, .y = q, .color = plot::palette(0)}}});
//   if (auto s = plot::write_figure(fig, "q_ea.png"); !s.ok()) { ... }   // or "q_ea.svg"
//
// Labels are UTF-8. DejaVu Sans covers them all; the bitmap font has glyphs for printable ASCII
// plus the Greek letters and symbols used for soil-mechanics quantities (ε σ φ η ν μ ρ θ τ Δ α β
// γ λ π ω ′ ° ² ³ · × − ≈) and draws anything else as a hollow box, visible but never garbage.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grainfit/status.hpp"

namespace grainfit::plot {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// Every member has a default initialiser so that designated initialisers may leave any of them
// out without -Wmissing-field-initializers noise.
struct Series {
  std::string label{};           ///< shown in the legend; an empty label keeps the series out of it
  std::vector<double> x{}, y{};  ///< same length; a NaN/Inf point (or y <= 0 on a log axis) breaks the line
  Rgb color{};
  double line_width_px = 2.0;  ///< 0 draws markers only, no line
  bool dashed = false;
  bool markers = false;  ///< a dot at every point (always on when line_width_px == 0)
};

struct Panel {
  std::string title{}, x_label{}, y_label{};
  std::vector<Series> series{};
  /// Fixed axis ranges; without one the range is taken from the data and widened to ticks.
  std::optional<std::pair<double, double>> x_range{}, y_range{};
  bool log_x = false;
  bool log_y = false;
  bool legend = true;
};

struct Figure {
  int width_px = 1200, height_px = 500;
  int columns = 2;  ///< panels fill a grid row by row
  std::vector<Panel> panels{};
  std::string title{};
  /// Text size: the bitmap font is magnified by this integer factor (its capitals are 7 x scale
  /// pixels tall); cairo sets DejaVu Sans at 6 + 5 x scale pixels, which reads about as large.
  int font_scale = 2;
};

/// Who draws a figure. kCairo exists only in a build that found cairo (renderer_available).
enum class Renderer { kBitmap, kCairo };
/// kCairo when the build has it, else kBitmap: what render() and write_figure() use.
Renderer default_renderer();
bool renderer_available(Renderer r);
const char* renderer_name(Renderer r);  ///< "cairo" or "bitmap"

/// The k-th colour of a ten-colour cycle (the "tab10" hues), k wraps around; negative k is allowed.
Rgb palette(int k);

/// Tick positions inside [lo, hi] with a 1-2-5 x 10^n step chosen so that about target_count
/// ticks fall in the interval. Empty when lo or hi is not finite; lo > hi is swapped.
std::vector<double> nice_ticks(double lo, double hi, int target_count);
/// The step nice_ticks uses: the 1-2-5 x 10^n value closest to (hi - lo) / target_count.
double nice_step(double span, int target_count);
/// Powers of ten inside [lo, hi] (both > 0), for a logarithmic axis. Empty on bad input.
std::vector<double> decade_ticks(double lo, double hi);
/// A short label for a tick value on an axis whose tick spacing is step: as many decimals as the
/// step needs, exponent notation ("2.5e6", "1e-5") for very large or small magnitudes, no "-0".
std::string format_tick(double value, double step);

/// An 8-bit RGB raster, row-major from the top-left corner.
class Image {
 public:
  Image() = default;
  Image(int width, int height, Rgb background);
  /// Takes 3 x width x height bytes, row-major RGB; a size mismatch gives an empty image.
  static Image from_rgb(int width, int height, std::vector<std::uint8_t> rgb);
  int width() const { return width_; }
  int height() const { return height_; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  Rgb at(int x, int y) const;     ///< black outside the image
  void set(int x, int y, Rgb c);  ///< ignores pixels outside the image
  /// Mixes c over the pixel with opacity alpha in [0, 1] (ignored outside the image).
  void blend(int x, int y, Rgb c, double alpha);
  const std::vector<std::uint8_t>& bytes() const { return rgb_; }  ///< 3 bytes a pixel

 private:
  int width_ = 0, height_ = 0;
  std::vector<std::uint8_t> rgb_;
};

/// Half-open pixel rectangle [x0, x1) x [y0, y1).
struct Rect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool contains(double x, double y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

struct PointPx {
  double x = 0, y = 0;
};

// --- raster primitives of the bitmap renderer (public so other figures and the tests can use them)

void fill_rect(Image& image, Rect r, Rgb c, double alpha = 1.0);
void draw_rect_outline(Image& image, Rect r, Rgb c);
/// Strokes a polyline with an anti-aliased line of the given width, clipped to clip. Overlapping
/// segments of one call do not darken each other (coverage is merged before blending).
void stroke_polyline(Image& image, const std::vector<PointPx>& points, Rgb c, double width_px, bool dashed, Rect clip);
/// Anti-aliased filled discs of the given radius centred on the points, clipped to clip.
void draw_markers(Image& image, const std::vector<PointPx>& points, Rgb c, double radius_px, Rect clip);

/// Text metrics and drawing with the embedded bitmap font; (x, y) is the top-left corner.
int text_width(std::string_view utf8, int scale);
int text_height(int scale);  ///< the full line box: ascender to descender
void draw_text(Image& image, int x, int y, std::string_view utf8, Rgb c, int scale);
/// Text rotated a quarter turn counter-clockwise (read bottom to top), as on a y axis; (x, y) is
/// the top-left corner of the rotated box, which is text_height wide and text_width tall.
void draw_text_vertical(Image& image, int x, int y, std::string_view utf8, Rgb c, int scale);

// --- figures

/// Renders the figure into a raster with the default renderer. Invalid input (a non-positive
/// size, x and y of different lengths, an empty or non-finite fixed range, a non-positive range
/// on a log axis) is an error.
Result<Image> render(const Figure& figure);
/// The same with the given renderer; one this build lacks is a kInvalidArgument error.
Result<Image> render(const Figure& figure, Renderer renderer);

/// Writes the image as an 8-bit RGB PNG. The file is written to path + ".tmp" and renamed onto
/// path only once complete, so a failed write leaves neither a partial file nor the .tmp behind.
Status write_png(const Image& image, const std::string& path);
/// Writes the figure as SVG (cairo's SVG surface: text as glyph outlines, so the file looks the
/// same without the font), atomically as write_png. Without cairo it is a kInvalidArgument error.
Status write_svg(const Figure& figure, const std::string& path);
/// SVG when path ends in ".svg" (any case), else render() then write_png(); a kIo Status names
/// the path that could not be written.
Status write_figure(const Figure& figure, const std::string& path);
/// The same as write_figure (the name is from before SVG output): a ".svg" path gives SVG.
Status write_png(const Figure& figure, const std::string& path);

}  // namespace grainfit::plot
