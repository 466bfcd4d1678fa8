// A ten-colour cycle with well separated hues (the "tab10" values), so that up to ten series on
// one panel stay distinguishable, also for the common forms of colour blindness.
#include <array>

#include "grainfit/plot/png_plot.hpp"

namespace grainfit::plot {

Rgb palette(int k) {
  static constexpr std::array<Rgb, 10> kColors = {{
      {31, 119, 180},   // blue
      {255, 127, 14},   // orange
      {44, 160, 44},    // green
      {214, 39, 40},    // red
      {148, 103, 189},  // purple
      {140, 86, 75},    // brown
      {227, 119, 194},  // pink
      {127, 127, 127},  // grey
      {188, 189, 34},   // olive
      {23, 190, 207},   // cyan
  }};
  const int n = static_cast<int>(kColors.size());
  return kColors[static_cast<std::size_t>(((k % n) + n) % n)];
}

}  // namespace grainfit::plot
