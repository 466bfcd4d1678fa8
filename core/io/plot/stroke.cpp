// Anti-aliased strokes and markers. Each pixel's coverage is estimated from the distance between
// its centre and the ideal shape (a capsule around each segment, a disc for a marker), which
// gives smooth lines of any width without supersampling. Coverage is merged per call with max()
// before it is blended, so the joints of a polyline and overlapping dashes are not darker than
// the rest of the line.
#include <algorithm>
#include <cmath>

#include "canvas.hpp"
#include "grainfit/plot/png_plot.hpp"

namespace grainfit::plot {
namespace {

bool finite(PointPx p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// Per-pixel coverage over the clip rectangle (already intersected with the image).
class CoverageMask {
 public:
  CoverageMask(const Image& image, Rect clip)
      : area_{std::max(clip.x0, 0), std::max(clip.y0, 0), std::min(clip.x1, image.width()),
              std::min(clip.y1, image.height())} {
    if (area_.width() > 0 && area_.height() > 0)
      coverage_.assign(static_cast<std::size_t>(area_.width()) * static_cast<std::size_t>(area_.height()), 0.0f);
  }
  bool empty() const { return coverage_.empty(); }
  const Rect& area() const { return area_; }

  // Visits the pixels of the box [x0, x1] x [y0, y1] (pixel units) that lie in the mask and
  // keeps the larger of the old coverage and coverage_at(pixel centre).
  template <class CoverageAt>
  void paint(double x0, double y0, double x1, double y1, CoverageAt coverage_at) {
    if (empty()) return;
    const int ix0 = std::max(area_.x0, static_cast<int>(std::floor(std::max(x0, -1e6))));
    const int iy0 = std::max(area_.y0, static_cast<int>(std::floor(std::max(y0, -1e6))));
    const int ix1 = std::min(area_.x1 - 1, static_cast<int>(std::ceil(std::min(x1, 1e6))));
    const int iy1 = std::min(area_.y1 - 1, static_cast<int>(std::ceil(std::min(y1, 1e6))));
    for (int y = iy0; y <= iy1; ++y) {
      for (int x = ix0; x <= ix1; ++x) {
        const float c = static_cast<float>(coverage_at(x + 0.5, y + 0.5));
        float& cell = coverage_[index(x, y)];
        cell = std::max(cell, c);
      }
    }
  }

  void composite(Image& image, Rgb color) const {
    for (int y = area_.y0; y < area_.y1; ++y)
      for (int x = area_.x0; x < area_.x1; ++x) image.blend(x, y, color, coverage_[index(x, y)]);
  }

 private:
  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y - area_.y0) * static_cast<std::size_t>(area_.width()) +
           static_cast<std::size_t>(x - area_.x0);
  }
  Rect area_;
  std::vector<float> coverage_;
};

}  // namespace

// Liang-Barsky: the parameter interval [t0, t1] of a->b that lies inside the box, or false.
// Shared with the cairo canvas, whose fixed-point coordinates cannot take points far outside.
bool detail::clip_segment(PointPx a, PointPx b, double x0, double y0, double x1, double y1, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a.x - x0, x1 - a.x, a.y - y0, y1 - a.y};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return false;  // parallel to this edge and outside it
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  return true;
}

namespace {

double distance_to_segment(double px, double py, PointPx a, PointPx b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double length2 = dx * dx + dy * dy;
  double t = length2 > 0.0 ? ((px - a.x) * dx + (py - a.y) * dy) / length2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - (a.x + t * dx), py - (a.y + t * dy));
}

// A capsule of the given half width around a->b.
void paint_capsule(CoverageMask& mask, PointPx a, PointPx b, double half_width, double opacity) {
  const double reach = half_width + 1.0;
  mask.paint(std::min(a.x, b.x) - reach, std::min(a.y, b.y) - reach, std::max(a.x, b.x) + reach,
             std::max(a.y, b.y) + reach, [&](double px, double py) {
               return opacity * std::clamp(half_width + 0.5 - distance_to_segment(px, py, a, b), 0.0, 1.0);
             });
}

PointPx lerp(PointPx a, PointPx b, double t) { return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)}; }

}  // namespace

void stroke_polyline(Image& image, const std::vector<PointPx>& points, Rgb c, double width_px, bool dashed, Rect clip) {
  if (!(width_px > 0.0) || !std::isfinite(width_px)) return;
  CoverageMask mask(image, clip);
  if (mask.empty()) return;
  // Lines thinner than a pixel are drawn one pixel wide but proportionally fainter.
  const double half = std::max(width_px, 1.0) / 2.0;
  const double opacity = std::min(width_px, 1.0);
  // Segments are first cut to the clip box grown by the line's reach, so far-away points (a value
  // outside a fixed axis range) neither cost time nor lose precision.
  const Rect& area = mask.area();
  const double reach = half + 2.0;
  const double bx0 = area.x0 - reach, by0 = area.y0 - reach, bx1 = area.x1 + reach, by1 = area.y1 + reach;
  const double dash_on = std::max(6.0, 5.0 * width_px), dash_off = std::max(4.0, 3.0 * width_px);
  const double period = dash_on + dash_off;
  double phase = 0.0;  // distance walked into the current dash period, carried across segments

  for (std::size_t i = 0; i < points.size(); ++i) {
    const PointPx a = points[i];
    if (!finite(a)) {
      phase = 0.0;
      continue;
    }
    const bool has_next = i + 1 < points.size() && finite(points[i + 1]);
    const bool isolated = !has_next && (i == 0 || !finite(points[i - 1]));
    if (isolated) {  // a lone valid point between gaps still shows, as a dot
      if (a.x >= bx0 && a.x <= bx1 && a.y >= by0 && a.y <= by1) paint_capsule(mask, a, a, half, opacity);
      continue;
    }
    if (!has_next) continue;
    const PointPx b = points[i + 1];
    double t0 = 0.0, t1 = 1.0;
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    if (!detail::clip_segment(a, b, bx0, by0, bx1, by1, t0, t1)) {
      phase = std::fmod(phase + length, period);
      continue;
    }
    if (!dashed) {
      paint_capsule(mask, lerp(a, b, t0), lerp(a, b, t1), half, opacity);
      continue;
    }
    // Counted from the start of the visible part, dash k occupies [k * period - local_phase,
    // ... + dash_on]. Indexing the dashes, rather than stepping along, keeps the loop free of
    // round-off that could stall it, and the count is bounded by the size of the clip box.
    const double begin = t0 * length, visible = (t1 - t0) * length;
    const double local_phase = std::fmod(phase + begin, period);
    const int dashes = length > 0.0 ? static_cast<int>(std::floor((visible + local_phase) / period)) : -1;
    for (int k = 0; k <= dashes; ++k) {
      const double on = std::max(0.0, k * period - local_phase);
      const double off = std::min(visible, k * period - local_phase + dash_on);
      if (on < off)
        paint_capsule(mask, lerp(a, b, (begin + on) / length), lerp(a, b, (begin + off) / length), half, opacity);
    }
    phase = std::fmod(phase + length, period);
  }
  mask.composite(image, c);
}

void draw_markers(Image& image, const std::vector<PointPx>& points, Rgb c, double radius_px, Rect clip) {
  if (!(radius_px > 0.0) || !std::isfinite(radius_px)) return;
  CoverageMask mask(image, clip);
  if (mask.empty()) return;
  for (const PointPx& p : points) {
    if (!finite(p)) continue;
    mask.paint(
        p.x - radius_px - 1.0, p.y - radius_px - 1.0, p.x + radius_px + 1.0, p.y + radius_px + 1.0,
        [&](double px, double py) { return std::clamp(radius_px + 0.5 - std::hypot(px - p.x, py - p.y), 0.0, 1.0); });
  }
  mask.composite(image, c);
}

}  // namespace grainfit::plot
