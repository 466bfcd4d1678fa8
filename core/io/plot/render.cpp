// Figure layout: panels in a grid, each with a framed plot area, light grid lines at the ticks,
// tick labels, axis labels, a title and a legend placed in the corner where it hides the fewest
// data points. Series are drawn clipped to the inside of the frame. The layout draws on a
// Canvas (canvas.hpp) and takes its text metrics from it; the bitmap canvas is here, the cairo
// one in cairo/cairo_canvas.cpp.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "canvas.hpp"
#include "grainfit/plot/png_plot.hpp"

namespace grainfit::plot {
namespace detail {
namespace {

constexpr Rgb kBackground{255, 255, 255};
constexpr Rgb kInk{30, 30, 30};
constexpr Rgb kFrame{70, 70, 70};
constexpr Rgb kGrid{226, 226, 226};
constexpr Rgb kMuted{150, 150, 150};
constexpr int kTickLength = 5;
constexpr int kPad = 8;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One axis after range and tick selection. Values are in data units.
struct Axis {
  bool log = false;
  double lo = 0.0, hi = 1.0;
  std::vector<double> ticks;
  std::vector<std::string> labels;  // one per tick, "" for an unlabelled (minor) tick
  std::vector<double> minor;        // log axes: 2..9 x 10^k, drawn as short ticks without grid

  double scaled(double v) const { return log ? (v > 0.0 ? std::log10(v) : kNaN) : v; }
  // Position along the axis, 0 at lo and 1 at hi; NaN where v cannot be shown on this scale.
  double unit(double v) const {
    if (!std::isfinite(v)) return kNaN;
    return (scaled(v) - scaled(lo)) / (scaled(hi) - scaled(lo));
  }
  bool valid(double v) const { return std::isfinite(v) && (!log || v > 0.0); }
};

struct Extent {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  bool empty() const { return !(lo <= hi); }
};

bool point_valid(const Panel& panel, double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && (!panel.log_x || x > 0.0) && (!panel.log_y || y > 0.0);
}

Extent data_extent(const Panel& panel, bool along_x) {
  Extent e;
  for (const Series& s : panel.series)
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (point_valid(panel, s.x[i], s.y[i])) {
        const double v = along_x ? s.x[i] : s.y[i];
        e.lo = std::min(e.lo, v);
        e.hi = std::max(e.hi, v);
      }
  return e;
}

Axis linear_axis(const std::optional<std::pair<double, double>>& fixed, Extent data, int target) {
  Axis axis;
  double step = 0.0;
  if (fixed) {
    axis.lo = fixed->first;
    axis.hi = fixed->second;
    axis.ticks = nice_ticks(axis.lo, axis.hi, target);
    step = axis.ticks.size() > 1 ? axis.ticks[1] - axis.ticks[0] : nice_step(axis.hi - axis.lo, target);
  } else {
    double lo = data.empty() ? 0.0 : data.lo, hi = data.empty() ? 1.0 : data.hi;
    if (lo == hi) {  // a constant series: open a window around the value
      const double pad = lo == 0.0 ? 1.0 : std::fabs(lo) * 0.1;
      lo -= pad;
      hi += pad;
    }
    step = nice_step(hi - lo, target);
    if (!(step > 0.0) || !std::isfinite(step)) step = (hi - lo) / 4.0;  // span overflow; rare
    // Widen to whole steps so that the frame starts and ends on a labelled tick.
    const double first = std::floor(lo / step + 1e-9), last = std::ceil(hi / step - 1e-9);
    axis.lo = first * step;
    axis.hi = last * step;
    for (double k = first; k <= last && axis.ticks.size() < 200; k += 1.0)
      axis.ticks.push_back(std::fabs(k) < 0.5 ? 0.0 : k * step);
  }
  for (double t : axis.ticks) axis.labels.push_back(format_tick(t, step));
  return axis;
}

// "10⁻⁵" where the font has superscripts, "1e-5" otherwise.
std::string decade_label(double v, bool exponent_style, bool superscripts) {
  const int exponent = static_cast<int>(std::lround(std::log10(v)));
  // Plain digits, also for the 2 and 5 ticks of an axis shorter than a decade.
  if (!exponent_style || std::fabs(std::log10(v) - exponent) > 1e-9) return format_tick(v, v);
  if (!superscripts) return "1e" + std::to_string(exponent);
  static const char* const kDigits[10] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string label = exponent < 0 ? "10⁻" : "10";
  for (char d : std::to_string(std::abs(exponent))) label += kDigits[d - '0'];
  return label;
}

// Every decade is labelled; draw_panel thins the labels only where neighbours would overlap.
Axis log_axis(const std::optional<std::pair<double, double>>& fixed, Extent data, bool superscripts) {
  Axis axis;
  axis.log = true;
  if (fixed) {
    axis.lo = fixed->first;
    axis.hi = fixed->second;
  } else if (data.empty()) {
    axis.lo = 1.0;
    axis.hi = 10.0;
  } else {  // whole decades around the data
    const double e0 = std::floor(std::log10(data.lo) + 1e-9);
    double e1 = std::ceil(std::log10(data.hi) - 1e-9);
    if (e1 <= e0) e1 = e0 + 1.0;
    axis.lo = std::pow(10.0, e0);
    axis.hi = std::pow(10.0, e1);
  }
  std::vector<double> decades = decade_ticks(axis.lo, axis.hi);
  const double e_lo = std::floor(std::log10(axis.lo)), e_hi = std::ceil(std::log10(axis.hi));
  if (decades.size() < 2) {  // less than a decade visible: fall back to 1-2-5 ticks
    decades.clear();
    for (double e = e_lo; e <= e_hi; e += 1.0)
      for (double m : {1.0, 2.0, 5.0})
        if (const double v = m * std::pow(10.0, e); v >= axis.lo * (1 - 1e-9) && v <= axis.hi * (1 + 1e-9))
          decades.push_back(v);
  }
  const bool exponent_style = axis.lo < 1e-3 || axis.hi > 1e4;
  for (double d : decades) {
    axis.ticks.push_back(d);
    axis.labels.push_back(decade_label(d, exponent_style, superscripts));
  }
  if (e_hi - e_lo <= 6)
    for (double e = e_lo; e < e_hi; e += 1.0)
      for (int m = 2; m <= 9; ++m)
        if (const double v = m * std::pow(10.0, e); v > axis.lo && v < axis.hi) axis.minor.push_back(v);
  return axis;
}

Axis make_axis(const Panel& panel, bool along_x, int target, bool superscripts) {
  const auto& fixed = along_x ? panel.x_range : panel.y_range;
  const Extent data = data_extent(panel, along_x);
  return (along_x ? panel.log_x : panel.log_y) ? log_axis(fixed, data, superscripts)
                                               : linear_axis(fixed, data, target);
}

// A log axis's labels on every stride-th decade only (the smallest stride whose labels fit).
template <class Fits>
void thin_log_labels(Axis& axis, Fits fits) {
  if (!axis.log) return;
  const std::vector<std::string> all = axis.labels;
  for (std::size_t stride = 1; stride < all.size(); ++stride) {
    for (std::size_t i = 0; i < all.size(); ++i) axis.labels[i] = i % stride == 0 ? all[i] : "";
    if (fits(axis)) return;
  }
}

int widest_label(const Axis& axis, const Canvas& canvas) {
  int w = 0;
  for (const std::string& l : axis.labels) w = std::max(w, canvas.text_width(l));
  return w;
}

// Pixel geometry of a panel's plot area; data maps onto pixel centres from edge to edge.
struct PlotArea {
  Rect frame;
  double px(const Axis& a, double v) const { return frame.x0 + 0.5 + a.unit(v) * (frame.width() - 1); }
  double py(const Axis& a, double v) const { return frame.y1 - 0.5 - a.unit(v) * (frame.height() - 1); }
};

std::vector<PointPx> project(const Series& s, const Panel& panel, const PlotArea& area, const Axis& ax,
                             const Axis& ay) {
  std::vector<PointPx> points(s.x.size());
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!point_valid(panel, s.x[i], s.y[i])) {
      points[i] = {kNaN, kNaN};  // a gap: the stroke breaks here
      continue;
    }
    // Finite data far outside a fixed range may overflow to inf in pixels; keep it finite so the
    // segment still heads off the plot in the right direction.
    points[i] = {std::clamp(area.px(ax, s.x[i]), -1e9, 1e9), std::clamp(area.py(ay, s.y[i]), -1e9, 1e9)};
  }
  return points;
}

double marker_radius(const Series& s) { return s.line_width_px > 0.0 ? std::max(2.5, 1.25 * s.line_width_px) : 3.0; }

void draw_series(Canvas& canvas, const Series& s, const std::vector<PointPx>& points, Rect clip) {
  if (s.line_width_px > 0.0) canvas.polyline(points, s.color, s.line_width_px, s.dashed, clip);
  if (s.markers || !(s.line_width_px > 0.0)) canvas.markers(points, s.color, marker_radius(s), clip);
}

void draw_legend(Canvas& canvas, const Panel& panel, const std::vector<std::vector<PointPx>>& projected, Rect plot,
                 int scale) {
  std::vector<std::size_t> entries;
  int label_width = 0;
  for (std::size_t i = 0; i < panel.series.size(); ++i)
    if (!panel.series[i].label.empty()) {
      entries.push_back(i);
      label_width = std::max(label_width, canvas.text_width(panel.series[i].label));
    }
  if (entries.empty()) return;
  const int sample = 14 * scale, row = canvas.text_height() + 3 * scale, inset = 3 * scale;
  const int box_w = inset + sample + inset + label_width + inset;
  const int box_h = inset + static_cast<int>(entries.size()) * row - 3 * scale + inset;
  if (box_w > plot.width() - 2 * kPad || box_h > plot.height() - 2 * kPad) return;  // would hide the plot

  // Score the four corners by how much of the data the box would cover: points and samples
  // along each segment (so a long straight segment counts too), tested against the box grown
  // by a few pixels so that a line just brushing its edge also counts.
  const Rect corners[4] = {
      {plot.x1 - kPad - box_w, plot.y0 + kPad, plot.x1 - kPad, plot.y0 + kPad + box_h},  // top right first
      {plot.x0 + kPad, plot.y0 + kPad, plot.x0 + kPad + box_w, plot.y0 + kPad + box_h},
      {plot.x1 - kPad - box_w, plot.y1 - kPad - box_h, plot.x1 - kPad, plot.y1 - kPad},
      {plot.x0 + kPad, plot.y1 - kPad - box_h, plot.x0 + kPad + box_w, plot.y1 - kPad}};
  std::size_t best = 0, best_hits = std::numeric_limits<std::size_t>::max();
  for (std::size_t c = 0; c < 4; ++c) {
    const Rect zone{corners[c].x0 - 6, corners[c].y0 - 6, corners[c].x1 + 6, corners[c].y1 + 6};
    std::size_t hits = 0;
    for (const auto& points : projected)
      for (std::size_t i = 0; i < points.size(); ++i) {
        hits += zone.contains(points[i].x, points[i].y);
        if (i + 1 == points.size()) continue;
        const PointPx a = points[i], b = points[i + 1];
        const double length = std::hypot(b.x - a.x, b.y - a.y);  // NaN across a gap: no samples
        const int samples = length > 0.0 ? static_cast<int>(std::min(std::ceil(length / 6.0), 64.0)) : 0;
        for (int k = 1; k < samples; ++k) {
          const double t = static_cast<double>(k) / samples;
          hits += zone.contains(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
        }
      }
    if (hits < best_hits) {
      best = c;
      best_hits = hits;
    }
  }
  const Rect box = corners[best];
  canvas.fill_rect(box, kBackground, 0.88);  // mostly opaque: data under it stays faintly visible
  canvas.rect_outline(box, kMuted);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const Series& s = panel.series[entries[k]];
    const int top = box.y0 + inset + static_cast<int>(k) * row;
    const double mid = top + canvas.cap_middle();
    const std::vector<PointPx> line = {{box.x0 + inset + 0.5, mid}, {box.x0 + inset + sample - 0.5, mid}};
    const std::vector<PointPx> marker = {{box.x0 + inset + sample / 2.0, mid}};
    if (s.line_width_px > 0.0) canvas.polyline(line, s.color, s.line_width_px, s.dashed, box);
    if (s.markers || !(s.line_width_px > 0.0)) canvas.markers(marker, s.color, marker_radius(s), box);
    canvas.text(box.x0 + 2 * inset + sample, top, s.label, kInk);
  }
}

void draw_panel(Canvas& canvas, const Panel& panel, Rect cell, int scale) {
  const int th = canvas.text_height();
  const int digit = canvas.text_width("0");
  const int top = cell.y0 + kPad + (panel.title.empty() ? 0 : th + kPad);
  const int bottom = cell.y1 - kPad - (panel.x_label.empty() ? 0 : th + kPad / 2) - th - kTickLength - 4;
  const int plot_h = bottom - top;
  if (plot_h < 16) return;  // no room for a plot; a figure that small draws nothing rather than garbage
  Axis ay = make_axis(panel, false, std::clamp(plot_h / 60, 2, 10), canvas.superscripts());
  // Decade labels of a log y axis one line apart at least (positions as PlotArea::py places them).
  thin_log_labels(ay, [&](const Axis& axis) {
    double previous = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < axis.ticks.size(); ++i) {
      if (axis.labels[i].empty()) continue;
      const double y = bottom - 0.5 - axis.unit(axis.ticks[i]) * (plot_h - 1);
      if (previous - y < th + 2) return false;
      previous = y;
    }
    return true;
  });
  const int left = cell.x0 + kPad + (panel.y_label.empty() ? 0 : th + kPad) + widest_label(ay, canvas) + kTickLength + 4;
  const int right = cell.x1 - std::max(2 * kPad, 3 * digit);  // room for half the last x label
  const int plot_w = right - left;
  if (plot_w < 16) return;

  const PlotArea area{{left, top, right, bottom}};
  // Fewer x ticks until neighbouring labels leave a gap of at least two characters.
  const auto x_labels_fit = [&](const Axis& axis) {
    double previous_end = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < axis.ticks.size(); ++i) {
      if (axis.labels[i].empty()) continue;
      const double centre = area.px(axis, axis.ticks[i]), half = canvas.text_width(axis.labels[i]) / 2.0;
      if (centre - half < previous_end + 2 * digit) return false;
      previous_end = centre + half;
    }
    return true;
  };
  Axis ax;
  for (int target = std::clamp(plot_w / 90, 2, 10);; --target) {
    ax = make_axis(panel, true, target, canvas.superscripts());
    if (ax.log || target <= 2 || x_labels_fit(ax)) break;
  }
  thin_log_labels(ax, x_labels_fit);
  const Rect inside{left + 1, top + 1, right - 1, bottom - 1};

  // Pixel row / column of a tick; ticks, grid lines and labels all use this one rounding.
  const auto tick_x = [&](double t) { return static_cast<int>(std::floor(area.px(ax, t))); };
  const auto tick_y = [&](double t) { return static_cast<int>(std::floor(area.py(ay, t))); };
  for (double t : ay.ticks)  // grid first, so that everything else is drawn over it
    canvas.fill_rect({inside.x0, tick_y(t), inside.x1, tick_y(t) + 1}, kGrid);
  for (double t : ax.ticks) canvas.fill_rect({tick_x(t), inside.y0, tick_x(t) + 1, inside.y1}, kGrid);

  std::vector<std::vector<PointPx>> projected;
  for (const Series& s : panel.series) {
    projected.push_back(project(s, panel, area, ax, ay));
    draw_series(canvas, s, projected.back(), inside);
  }
  if (data_extent(panel, true).empty()) {
    const std::string note = "no data";
    canvas.text(left + (plot_w - canvas.text_width(note)) / 2, top + (plot_h - th) / 2, note, kMuted);
  }
  canvas.rect_outline(area.frame, kFrame);

  const auto draw_x_tick = [&](double t, int length) {
    canvas.fill_rect({tick_x(t), bottom, tick_x(t) + 1, bottom + length}, kFrame);
    return tick_x(t);
  };
  const auto draw_y_tick = [&](double t, int length) {
    canvas.fill_rect({left - length, tick_y(t), left, tick_y(t) + 1}, kFrame);
    return tick_y(t);
  };
  const int cap_middle = static_cast<int>(std::floor(canvas.cap_middle()));
  for (std::size_t i = 0; i < ax.ticks.size(); ++i) {
    const int x = draw_x_tick(ax.ticks[i], kTickLength);
    if (!ax.labels[i].empty())
      canvas.text(x - canvas.text_width(ax.labels[i]) / 2, bottom + kTickLength + 4, ax.labels[i], kInk);
  }
  for (std::size_t i = 0; i < ay.ticks.size(); ++i) {
    const int y = draw_y_tick(ay.ticks[i], kTickLength);
    // Vertically centred on the capitals rather than on the line box.
    if (!ay.labels[i].empty())
      canvas.text(left - kTickLength - 4 - canvas.text_width(ay.labels[i]), y - cap_middle, ay.labels[i], kInk);
  }
  for (double t : ax.minor) draw_x_tick(t, kTickLength / 2 + 1);
  for (double t : ay.minor) draw_y_tick(t, kTickLength / 2 + 1);

  if (!panel.title.empty())
    canvas.text(left + (plot_w - canvas.text_width(panel.title)) / 2, cell.y0 + kPad, panel.title, kInk);
  if (!panel.x_label.empty())
    canvas.text(left + (plot_w - canvas.text_width(panel.x_label)) / 2, bottom + kTickLength + 4 + th + kPad / 2,
                panel.x_label, kInk);
  if (!panel.y_label.empty())
    canvas.text_vertical(cell.x0 + kPad, top + (plot_h - canvas.text_width(panel.y_label)) / 2, panel.y_label, kInk);
  if (panel.legend) draw_legend(canvas, panel, projected, inside, scale);
}

Status validate_range(const std::optional<std::pair<double, double>>& range, bool log, const std::string& what) {
  if (!range) return Status::Ok();
  const auto [lo, hi] = *range;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    return Status::Invalid(what + " range must be finite with lo < hi");
  if (log && lo <= 0.0) return Status::Invalid(what + " range must be positive on a log axis");
  return Status::Ok();
}

// The raster primitives and the embedded font behind the Canvas interface.
class BitmapCanvas final : public Canvas {
 public:
  BitmapCanvas(Image& image, int scale) : image_(image), scale_(scale) {}
  void fill_rect(Rect r, Rgb c, double alpha) override { plot::fill_rect(image_, r, c, alpha); }
  void polyline(const std::vector<PointPx>& points, Rgb c, double width_px, bool dashed, Rect clip) override {
    stroke_polyline(image_, points, c, width_px, dashed, clip);
  }
  void markers(const std::vector<PointPx>& points, Rgb c, double radius_px, Rect clip) override {
    draw_markers(image_, points, c, radius_px, clip);
  }
  int text_width(std::string_view utf8) const override { return plot::text_width(utf8, scale_); }
  int text_height() const override { return plot::text_height(scale_); }
  double cap_middle() const override { return 3.5 * scale_; }  // rows 0-6 of the 9-row cell hold the capitals
  void text(int x, int y, std::string_view utf8, Rgb c) override { draw_text(image_, x, y, utf8, c, scale_); }
  void text_vertical(int x, int y, std::string_view utf8, Rgb c) override {
    draw_text_vertical(image_, x, y, utf8, c, scale_);
  }

 private:
  Image& image_;
  int scale_;
};

}  // namespace

Status validate(const Figure& figure) {
  if (figure.width_px <= 0 || figure.height_px <= 0 || figure.width_px > 16384 || figure.height_px > 16384)
    return Status::Invalid("figure size must be 1 to 16384 pixels each way");
  if (figure.columns < 1) return Status::Invalid("figure needs at least one column");
  if (figure.font_scale < 1 || figure.font_scale > 8) return Status::Invalid("font_scale must be 1 to 8");
  for (std::size_t p = 0; p < figure.panels.size(); ++p) {
    const Panel& panel = figure.panels[p];
    const std::string name = "panel " + std::to_string(p) + " '" + panel.title + "'";
    if (Status s = validate_range(panel.x_range, panel.log_x, name + " x"); !s.ok()) return s;
    if (Status s = validate_range(panel.y_range, panel.log_y, name + " y"); !s.ok()) return s;
    for (const Series& s : panel.series)
      if (s.x.size() != s.y.size())
        return Status::Invalid(name + " series '" + s.label + "': x has " + std::to_string(s.x.size()) +
                               " values but y has " + std::to_string(s.y.size()));
  }
  return Status::Ok();
}

void draw_figure(Canvas& canvas, const Figure& figure) {
  const int scale = figure.font_scale;
  int top = 0;
  if (!figure.title.empty()) {
    canvas.text((figure.width_px - canvas.text_width(figure.title)) / 2, kPad, figure.title, kInk);
    top = kPad + canvas.text_height();
  }
  const int n = static_cast<int>(figure.panels.size());
  if (n == 0) return;
  const int columns = std::min(figure.columns, n);
  const int rows = (n + columns - 1) / columns;
  for (int i = 0; i < n; ++i) {
    const int c = i % columns, r = i / columns;
    const Rect cell{figure.width_px * c / columns, top + (figure.height_px - top) * r / rows,
                    figure.width_px * (c + 1) / columns, top + (figure.height_px - top) * (r + 1) / rows};
    draw_panel(canvas, figure.panels[static_cast<std::size_t>(i)], cell, scale);
  }
}

}  // namespace detail

#ifdef GRAINFIT_HAS_CAIRO
Renderer default_renderer() { return Renderer::kCairo; }
bool renderer_available(Renderer) { return true; }
#else
Renderer default_renderer() { return Renderer::kBitmap; }
bool renderer_available(Renderer r) { return r == Renderer::kBitmap; }
#endif

const char* renderer_name(Renderer r) { return r == Renderer::kCairo ? "cairo" : "bitmap"; }

Result<Image> render(const Figure& figure, Renderer renderer) {
  if (Status s = detail::validate(figure); !s.ok()) return s;
  if (!renderer_available(renderer))
    return Status::Invalid(std::string("this build has no ") + renderer_name(renderer) +
                           " renderer (cairo was not found when it was configured)");
#ifdef GRAINFIT_HAS_CAIRO
  if (renderer == Renderer::kCairo) return detail::render_cairo(figure);
#endif
  Image image(figure.width_px, figure.height_px, detail::kBackground);
  detail::BitmapCanvas canvas(image, figure.font_scale);
  detail::draw_figure(canvas, figure);
  return image;
}

Result<Image> render(const Figure& figure) { return render(figure, default_renderer()); }

namespace {
bool ends_with_svg(const std::string& path) {
  if (path.size() < 4) return false;
  std::string tail = path.substr(path.size() - 4);
  for (char& ch : tail) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return tail == ".svg";
}
}  // namespace

Status write_svg(const Figure& figure, const std::string& path) {
  if (Status s = detail::validate(figure); !s.ok()) return s;
#ifdef GRAINFIT_HAS_CAIRO
  return detail::write_svg_cairo(figure, path);
#else
  return Status::Invalid("cannot write SVG '" + path + "': this build has no cairo (install libcairo2-dev and "
                         "reconfigure); PNG output works");
#endif
}

Status write_figure(const Figure& figure, const std::string& path) {
  if (ends_with_svg(path)) return write_svg(figure, path);
  Result<Image> image = render(figure);
  if (!image.ok()) return image.status();
  return write_png(image.value(), path);
}

Status write_png(const Figure& figure, const std::string& path) { return write_figure(figure, path); }

}  // namespace grainfit::plot
