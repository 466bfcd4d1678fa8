// The cairo canvas: the figure layout of render.cpp drawn with cairo, into an RGB image surface
// (render_cairo, then png_writer.cpp writes the PNG) or into an SVG surface (write_svg_cairo).
// Built only when CMake finds cairo (core/CMakeLists.txt); without it the bitmap canvas draws.
//
// Type is DejaVu Sans (Debian's fonts-dejavu-core) through cairo's toy font API, which asks
// fontconfig for the family; DejaVu Sans has every Greek letter and symbol the labels use, and
// superscript digits for the log-axis labels. Hinting of metrics is off so that the layout is
// the same on the image and the SVG surface.
#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>
#include <system_error>

#include "../canvas.hpp"

namespace grainfit::plot::detail {
namespace {

constexpr const char* kFontFamily = "DejaVu Sans";

double font_size_px(int font_scale) { return 6.0 + 5.0 * font_scale; }

bool finite(PointPx p) { return std::isfinite(p.x) && std::isfinite(p.y); }

void set_source(cairo_t* cr, Rgb c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, alpha);
}

class CairoCanvas final : public Canvas {
 public:
  CairoCanvas(cairo_t* cr, int font_scale) : cr_(cr) {
    cairo_select_font_face(cr_, kFontFamily, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, font_size_px(font_scale));
    cairo_font_options_t* options = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(options, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(options, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_antialias(options, CAIRO_ANTIALIAS_GRAY);
    cairo_set_font_options(cr_, options);
    cairo_font_options_destroy(options);
    cairo_font_extents_t fe;
    cairo_font_extents(cr_, &fe);
    ascent_ = fe.ascent;
    height_ = static_cast<int>(std::ceil(fe.ascent + fe.descent));
    cairo_text_extents_t te;
    cairo_text_extents(cr_, "H", &te);
    cap_height_ = -te.y_bearing;
  }

  void fill_rect(Rect r, Rgb c, double alpha) override {
    if (r.width() <= 0 || r.height() <= 0 || !(alpha > 0.0)) return;
    cairo_save(cr_);
    cairo_set_antialias(cr_, CAIRO_ANTIALIAS_NONE);  // whole pixels: crisp grid lines and ticks
    cairo_rectangle(cr_, r.x0, r.y0, r.width(), r.height());
    set_source(cr_, c, std::min(alpha, 1.0));
    cairo_fill(cr_);
    cairo_restore(cr_);
  }

  void polyline(const std::vector<PointPx>& points, Rgb c, double width_px, bool dashed, Rect clip) override {
    if (!(width_px > 0.0) || !std::isfinite(width_px) || clip.width() <= 0 || clip.height() <= 0) return;
    cairo_save(cr_);
    clip_to(clip);
    // Segments are cut to the clip box grown by the line's reach before cairo sees them: its
    // fixed-point coordinates cannot hold a point far outside a fixed axis range.
    const double reach = width_px + 4.0;
    const double bx0 = clip.x0 - reach, by0 = clip.y0 - reach, bx1 = clip.x1 + reach, by1 = clip.y1 + reach;
    bool open = false;  // a sub-path is being built and ends at the current point
    for (std::size_t i = 0; i < points.size(); ++i) {
      const PointPx a = points[i];
      if (!finite(a)) {
        open = false;
        continue;
      }
      const bool has_next = i + 1 < points.size() && finite(points[i + 1]);
      const bool isolated = !has_next && (i == 0 || !finite(points[i - 1]));
      if (isolated) {  // a lone valid point between gaps shows as a dot (a round cap)
        if (a.x >= bx0 && a.x <= bx1 && a.y >= by0 && a.y <= by1) {
          cairo_move_to(cr_, a.x, a.y);
          cairo_line_to(cr_, a.x, a.y);
        }
        open = false;
        continue;
      }
      if (!has_next) continue;
      const PointPx b = points[i + 1];
      double t0 = 0.0, t1 = 1.0;
      if (!clip_segment(a, b, bx0, by0, bx1, by1, t0, t1)) {
        open = false;
        continue;
      }
      const PointPx p0{a.x + t0 * (b.x - a.x), a.y + t0 * (b.y - a.y)};
      const PointPx p1{a.x + t1 * (b.x - a.x), a.y + t1 * (b.y - a.y)};
      if (!open || t0 > 0.0) cairo_move_to(cr_, p0.x, p0.y);
      cairo_line_to(cr_, p1.x, p1.y);
      open = t1 >= 1.0;
    }
    cairo_set_line_width(cr_, width_px);
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr_, dashed ? CAIRO_LINE_CAP_BUTT : CAIRO_LINE_CAP_ROUND);
    if (dashed) {
      // The bitmap renderer's dash pattern, so both renderers draw a data curve alike.
      const double pattern[2] = {std::max(6.0, 5.0 * width_px), std::max(4.0, 3.0 * width_px)};
      cairo_set_dash(cr_, pattern, 2, 0.0);
    }
    set_source(cr_, c);
    cairo_stroke(cr_);
    cairo_restore(cr_);
  }

  void markers(const std::vector<PointPx>& points, Rgb c, double radius_px, Rect clip) override {
    if (!(radius_px > 0.0) || !std::isfinite(radius_px) || clip.width() <= 0 || clip.height() <= 0) return;
    cairo_save(cr_);
    clip_to(clip);
    for (const PointPx& p : points) {
      if (!finite(p) || p.x < clip.x0 - radius_px - 1 || p.x > clip.x1 + radius_px + 1 ||
          p.y < clip.y0 - radius_px - 1 || p.y > clip.y1 + radius_px + 1)
        continue;
      cairo_new_sub_path(cr_);
      cairo_arc(cr_, p.x, p.y, radius_px, 0.0, 2.0 * std::numbers::pi);
    }
    set_source(cr_, c);
    cairo_fill(cr_);
    cairo_restore(cr_);
  }

  int text_width(std::string_view utf8) const override {
    if (utf8.empty()) return 0;
    const std::string s(utf8);
    cairo_text_extents_t te;
    cairo_text_extents(cr_, s.c_str(), &te);
    return static_cast<int>(std::ceil(te.x_advance));
  }
  int text_height() const override { return height_; }
  double cap_middle() const override { return ascent_ - cap_height_ / 2.0; }
  bool superscripts() const override { return true; }

  void text(int x, int y, std::string_view utf8, Rgb c) override {
    if (utf8.empty()) return;
    const std::string s(utf8);
    set_source(cr_, c);
    cairo_move_to(cr_, x, y + ascent_);
    cairo_show_text(cr_, s.c_str());
    cairo_new_path(cr_);
  }
  void text_vertical(int x, int y, std::string_view utf8, Rgb c) override {
    if (utf8.empty()) return;
    const std::string s(utf8);
    cairo_save(cr_);
    // Baseline on the right of the ascent, read bottom to top; the box is text_height wide.
    cairo_translate(cr_, x + ascent_, y + text_width(utf8));
    cairo_rotate(cr_, -std::numbers::pi / 2.0);
    set_source(cr_, c);
    cairo_move_to(cr_, 0.0, 0.0);
    cairo_show_text(cr_, s.c_str());
    cairo_new_path(cr_);
    cairo_restore(cr_);
  }

 private:
  void clip_to(Rect r) {
    cairo_rectangle(cr_, r.x0, r.y0, r.width(), r.height());
    cairo_clip(cr_);
  }
  cairo_t* cr_;
  double ascent_ = 0.0, cap_height_ = 0.0;
  int height_ = 0;
};

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

// Draws the figure on a white surface; cairo's first error, or Ok.
Status draw_on(cairo_surface_t* surface, const Figure& figure) {
  Context cr(cairo_create(surface));
  cairo_set_source_rgb(cr.get(), 1.0, 1.0, 1.0);
  cairo_paint(cr.get());
  CairoCanvas canvas(cr.get(), figure.font_scale);
  draw_figure(canvas, figure);
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
    return Status::Error(ErrorCode::kIo, std::string("cairo: ") + cairo_status_to_string(cairo_status(cr.get())));
  return Status::Ok();
}

Status io_error(const std::string& path, const std::string& why) {
  return Status::Error(ErrorCode::kIo, "cannot write SVG '" + path + "': " + why);
}

}  // namespace

Result<Image> render_cairo(const Figure& figure) {
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, figure.width_px, figure.height_px));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
    return Status::Error(ErrorCode::kIo,
                         std::string("cairo: ") + cairo_status_to_string(cairo_surface_status(surface.get())));
  if (Status s = draw_on(surface.get(), figure); !s.ok()) return s;
  cairo_surface_flush(surface.get());
  // RGB24 keeps each pixel in a native-endian 32-bit word, 0x00RRGGBB.
  const unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(figure.width_px) * figure.height_px * 3);
  std::size_t k = 0;
  for (int y = 0; y < figure.height_px; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(data + static_cast<std::size_t>(y) * stride);
    for (int x = 0; x < figure.width_px; ++x) {
      const std::uint32_t p = row[x];
      rgb[k++] = static_cast<std::uint8_t>(p >> 16);
      rgb[k++] = static_cast<std::uint8_t>(p >> 8);
      rgb[k++] = static_cast<std::uint8_t>(p);
    }
  }
  return Image::from_rgb(figure.width_px, figure.height_px, std::move(rgb));
}

Status write_svg_cairo(const Figure& figure, const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty()) return Status::Error(ErrorCode::kIo, "cannot write SVG: the path is empty");
  std::error_code ec;
  if (fs::is_directory(path, ec)) return io_error(path, "it is a directory");
  // As write_png: written next to the target and renamed once complete.
  const std::string temporary = path + ".tmp";
  Status drawn = Status::Ok();
  cairo_status_t finished = CAIRO_STATUS_SUCCESS;
  {
    Surface surface(cairo_svg_surface_create(temporary.c_str(), figure.width_px, figure.height_px));
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
      fs::remove(temporary, ec);
      return io_error(path, "cannot create '" + temporary + "': " +
                                cairo_status_to_string(cairo_surface_status(surface.get())));
    }
    cairo_svg_surface_restrict_to_version(surface.get(), CAIRO_SVG_VERSION_1_1);
    cairo_svg_surface_set_document_unit(surface.get(), CAIRO_SVG_UNIT_PX);  // width="1200px", as the PNG
    drawn = draw_on(surface.get(), figure);
    cairo_surface_finish(surface.get());  // writes and closes the file
    finished = cairo_surface_status(surface.get());
  }
  if (!drawn.ok() || finished != CAIRO_STATUS_SUCCESS) {
    fs::remove(temporary, ec);
    return io_error(path, drawn.ok() ? std::string(cairo_status_to_string(finished)) : drawn.message());
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(temporary, ec);
    return io_error(path, "cannot rename '" + temporary + "' onto it: " + why);
  }
  return Status::Ok();
}

}  // namespace grainfit::plot::detail
