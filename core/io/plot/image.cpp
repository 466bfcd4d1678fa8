// The raster the renderer draws on, and the two rectangle primitives everything else builds on.
#include <algorithm>
#include <cmath>
#include <utility>

#include "grainfit/plot/png_plot.hpp"

namespace grainfit::plot {

Image::Image(int width, int height, Rgb background) : width_(std::max(width, 0)), height_(std::max(height, 0)) {
  rgb_.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 3);
  for (std::size_t i = 0; i < rgb_.size(); i += 3) {
    rgb_[i] = background.r;
    rgb_[i + 1] = background.g;
    rgb_[i + 2] = background.b;
  }
}

Image Image::from_rgb(int width, int height, std::vector<std::uint8_t> rgb) {
  Image image;
  if (width <= 0 || height <= 0 ||
      rgb.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3)
    return image;
  image.width_ = width;
  image.height_ = height;
  image.rgb_ = std::move(rgb);
  return image;
}

Rgb Image::at(int x, int y) const {
  if (!contains(x, y)) return {};
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + x) * 3;
  return {rgb_[i], rgb_[i + 1], rgb_[i + 2]};
}

void Image::set(int x, int y, Rgb c) { blend(x, y, c, 1.0); }

void Image::blend(int x, int y, Rgb c, double alpha) {
  if (!contains(x, y) || !(alpha > 0.0)) return;  // also rejects a NaN alpha
  alpha = std::min(alpha, 1.0);
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + x) * 3;
  auto mix = [alpha](std::uint8_t under, std::uint8_t over) {
    return static_cast<std::uint8_t>(std::lround(under + alpha * (over - under)));
  };
  rgb_[i] = mix(rgb_[i], c.r);
  rgb_[i + 1] = mix(rgb_[i + 1], c.g);
  rgb_[i + 2] = mix(rgb_[i + 2], c.b);
}

void fill_rect(Image& image, Rect r, Rgb c, double alpha) {
  const int x0 = std::max(r.x0, 0), x1 = std::min(r.x1, image.width());
  const int y0 = std::max(r.y0, 0), y1 = std::min(r.y1, image.height());
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) image.blend(x, y, c, alpha);
}

void draw_rect_outline(Image& image, Rect r, Rgb c) {
  if (r.width() <= 0 || r.height() <= 0) return;
  fill_rect(image, {r.x0, r.y0, r.x1, r.y0 + 1}, c);
  fill_rect(image, {r.x0, r.y1 - 1, r.x1, r.y1}, c);
  fill_rect(image, {r.x0, r.y0, r.x0 + 1, r.y1}, c);
  fill_rect(image, {r.x1 - 1, r.y0, r.x1, r.y1}, c);
}

}  // namespace grainfit::plot
