// Tests of the PNG line-chart renderer: tick selection, text and stroke primitives, and whole
// figures written to disk and read back with libpng.
#include <gtest/gtest.h>
#include <png.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "triaxial_figure.hpp"
#include "grainfit/plot/png_plot.hpp"

namespace fs = std::filesystem;
using namespace grainfit;
using namespace grainfit::plot;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A fresh directory under the system temp folder, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ =
        fs::temp_directory_path() / ("grainfit_plot_test_" + std::to_string(stamp) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct DecodedPng {
  bool ok = false;
  int width = 0, height = 0;
  bool rgb8 = false;  // stored as 8-bit colour without alpha
  std::vector<std::uint8_t> rgb;
  Rgb at(int x, int y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

DecodedPng read_png(const std::string& path) {
  DecodedPng out;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return out;
  out.rgb8 = (image.format & PNG_FORMAT_FLAG_COLOR) && !(image.format & PNG_FORMAT_FLAG_ALPHA) &&
             !(image.format & PNG_FORMAT_FLAG_LINEAR);
  image.format = PNG_FORMAT_RGB;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  out.ok = png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr) != 0;
  return out;
}

// Pixels of exactly this colour with x in [x0, x1).
int count_colour(const DecodedPng& png, Rgb c, int x0, int x1) {
  int n = 0;
  for (int y = 0; y < png.height; ++y)
    for (int x = x0; x < x1; ++x) n += png.at(x, y) == c;
  return n;
}

int count_colour(const Image& image, Rgb c) {
  int n = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) n += image.at(x, y) == c;
  return n;
}

bool is_one_two_five(double step) {
  const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  for (double m : {1.0, 2.0, 5.0})
    if (std::fabs(mantissa - m) < 1e-9) return true;
  return false;
}

Figure two_panel_figure() { return grainfit::testing::triaxial_figure(200, "lab"); }

}  // namespace

TEST(NiceTicks, UnitInterval) {
  const std::vector<double> t = nice_ticks(0.0, 1.0, 5);
  const std::vector<double> expected = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0};
  ASSERT_EQ(t.size(), expected.size());
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], expected[i], 1e-12);
  EXPECT_EQ(t.front(), 0.0);  // exactly zero, so its label is "0" and not "-0" or "1e-17"
}

TEST(NiceTicks, TypicalRanges) {
  EXPECT_EQ(nice_ticks(0.0, 347.0, 6), (std::vector<double>{0, 50, 100, 150, 200, 250, 300}));
  EXPECT_EQ(nice_ticks(-3.7, 12.1, 5), (std::vector<double>{-2, 0, 2, 4, 6, 8, 10, 12}));
  const std::vector<double> reversed = nice_ticks(12.1, -3.7, 5);
  EXPECT_EQ(reversed, nice_ticks(-3.7, 12.1, 5));
  EXPECT_DOUBLE_EQ(nice_step(1.0, 5), 0.2);
  EXPECT_NEAR(nice_step(1e-6, 4), 2e-7, 1e-20);
  EXPECT_DOUBLE_EQ(nice_step(1000.0, 3), 500.0);  // 333 is nearer 500 than 200 on a log scale
  // The nearest step (5) would leave one tick in this short interval; two are always given.
  EXPECT_EQ(nice_ticks(30.56, 38.85, 2), (std::vector<double>{32, 34, 36, 38}));
}

TEST(NiceTicks, DegenerateInput) {
  EXPECT_TRUE(nice_ticks(kNaN, 1.0, 5).empty());
  EXPECT_TRUE(nice_ticks(0.0, std::numeric_limits<double>::infinity(), 5).empty());
  EXPECT_EQ(nice_ticks(3.0, 3.0, 5), std::vector<double>{3.0});
  EXPECT_FALSE(nice_ticks(0.0, 1.0, 0).empty());  // a non-positive target is treated as one
  EXPECT_LE(nice_ticks(0.0, 1.0, 1 << 30).size(), 2001u);
}

TEST(NiceTicks, RandomRangesGiveOneTwoFiveMultiples) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> exponent(-8.0, 8.0), offset(-5.0, 5.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const double span = std::pow(10.0, exponent(rng));
    const double lo = offset(rng) * span, hi = lo + span;
    const int target = 2 + trial % 8;
    const std::vector<double> t = nice_ticks(lo, hi, target);
    ASSERT_GE(t.size(), 2u) << lo << " " << hi;
    ASSERT_LE(t.size(), static_cast<std::size_t>(2 * target + 2)) << lo << " " << hi;
    const double step = t[1] - t[0];
    EXPECT_TRUE(is_one_two_five(step)) << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_GE(t[i], lo - 1e-9 * span);
      EXPECT_LE(t[i], hi + 1e-9 * span);
      EXPECT_NEAR(t[i] / step, std::round(t[i] / step), 1e-6);
      if (i > 0) {
        EXPECT_NEAR(t[i] - t[i - 1], step, 1e-6 * step);
      }
    }
  }
}

TEST(DecadeTicks, PowersOfTen) {
  const std::vector<double> t = decade_ticks(0.003, 2000.0);
  const std::vector<double> expected = {0.01, 0.1, 1, 10, 100, 1000};
  ASSERT_EQ(t.size(), expected.size());
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i] / expected[i], 1.0, 1e-12);
  EXPECT_TRUE(decade_ticks(-1.0, 10.0).empty());
  EXPECT_EQ(decade_ticks(1.0, 1.0).size(), 1u);
}

TEST(FormatTick, LabelsAreShortAndClean) {
  EXPECT_EQ(format_tick(0.2, 0.2), "0.2");
  EXPECT_EQ(format_tick(0.25, 0.05), "0.25");
  EXPECT_EQ(format_tick(300.0, 50.0), "300");
  EXPECT_EQ(format_tick(-1e-17, 0.1), "0");
  EXPECT_EQ(format_tick(-0.4, 0.2), "-0.4");
  EXPECT_EQ(format_tick(1.5e6, 5e5), "1.5e6");
  EXPECT_EQ(format_tick(2e6, 5e5), "2e6");
  EXPECT_EQ(format_tick(2e-5, 1e-5), "2e-5");
  EXPECT_EQ(format_tick(0.001, 0.001), "0.001");
  EXPECT_EQ(format_tick(kNaN, 1.0), "nan");
}

TEST(Palette, TenDistinctColoursThatWrap) {
  std::set<std::tuple<int, int, int>> seen;
  for (int k = 0; k < 10; ++k) seen.insert({palette(k).r, palette(k).g, palette(k).b});
  EXPECT_EQ(seen.size(), 10u);
  EXPECT_EQ(palette(10), palette(0));
  EXPECT_EQ(palette(-1), palette(9));
}

TEST(Font, MeasuresCodePointsNotBytes) {
  EXPECT_EQ(text_width("", 2), 0);
  EXPECT_EQ(text_width("εa", 2), text_width("ab", 2));  // ε is two bytes of UTF-8, one glyph
  EXPECT_EQ(text_width("p′", 1), text_width("pq", 1));
  EXPECT_EQ(text_width("ab", 2), 2 * text_width("ab", 1));
  EXPECT_GT(text_height(2), 0);
  // Malformed UTF-8 is drawn as replacement boxes, one per bad byte, without reading past the end.
  Image image(80, 30, {255, 255, 255});
  draw_text(image, 2, 2, std::string("a\xCE"), {0, 0, 0}, 2);
  draw_text(image, 2, 2, std::string("\xFF\x80z"), {0, 0, 0}, 1);
  EXPECT_EQ(text_width(std::string("a\xCE"), 1), text_width("ab", 1));
}

TEST(Font, DrawsGlyphsHorizontallyAndVertically) {
  Image flat(100, 40, {255, 255, 255}), upright(40, 100, {255, 255, 255});
  draw_text(flat, 1, 1, "σ′ φ=30°", {0, 0, 0}, 2);
  draw_text_vertical(upright, 1, 1, "σ′ φ=30°", {0, 0, 0}, 2);
  const int ink = count_colour(flat, {0, 0, 0});
  EXPECT_GT(ink, 50);
  EXPECT_EQ(count_colour(upright, {0, 0, 0}), ink);  // the same glyphs, turned
}

TEST(Stroke, StaysInsideTheClipRectangle) {
  Image image(60, 60, {255, 255, 255});
  const Rect clip{10, 10, 50, 50};
  stroke_polyline(image, {{-100, 30}, {200, 30}, {30, -1e300}}, {255, 0, 0}, 3.0, false, clip);
  draw_markers(image, {{9, 9}, {30, 30}}, {0, 0, 255}, 4.0, clip);
  int inside = 0;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 60; ++x) {
      const bool white = image.at(x, y) == Rgb{255, 255, 255};
      if (!clip.contains(x, y)) {
        EXPECT_TRUE(white) << x << "," << y;
      } else {
        inside += !white;
      }
    }
  EXPECT_GT(inside, 3 * 40);  // the horizontal line crosses the whole clip box
}

TEST(Stroke, DashedLineHasGaps) {
  Image image(200, 20, {255, 255, 255});
  stroke_polyline(image, {{0, 10}, {200, 10}}, {0, 0, 0}, 2.0, true, {0, 0, 200, 20});
  int runs = 0;
  bool previous = false;
  for (int x = 0; x < 200; ++x) {
    const bool dark = image.at(x, 10).r < 128;
    runs += dark && !previous;
    previous = dark;
  }
  EXPECT_GE(runs, 8);  // a 16 px period over 200 px
}

TEST(WritePng, TwoPanelFigureReadsBack) {
  TempDir dir;
  const std::string path = dir.file("triaxial.png");
  Figure fig = two_panel_figure();
  for (Panel& p : fig.panels) p.legend = false;  // every pixel of a series colour is then data
  ASSERT_TRUE(write_png(fig, path).ok());
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  const DecodedPng png = read_png(path);
  ASSERT_TRUE(png.ok);
  EXPECT_TRUE(png.rgb8);
  EXPECT_EQ(png.width, 1200);
  EXPECT_EQ(png.height, 500);
  // Panel 0 fills the left half, panel 1 the right half; each series shows in its own panel.
  EXPECT_GT(count_colour(png, palette(0), 0, 600), 200);
  EXPECT_GT(count_colour(png, palette(1), 0, 600), 100);  // dashed
  EXPECT_EQ(count_colour(png, palette(2), 0, 600), 0);
  EXPECT_GT(count_colour(png, palette(2), 600, 1200), 200);
  EXPECT_EQ(count_colour(png, palette(0), 600, 1200), 0);
}

TEST(WritePng, OverwritesAnExistingFileAndKeepsTheLegend) {
  TempDir dir;
  const std::string path = dir.file("figure.png");
  Figure fig = two_panel_figure();
  fig.width_px = 800;
  fig.height_px = 600;
  fig.columns = 1;  // two rows
  ASSERT_TRUE(write_png(fig, path).ok());
  ASSERT_TRUE(write_png(fig, path).ok());
  const DecodedPng png = read_png(path);
  ASSERT_TRUE(png.ok);
  EXPECT_EQ(png.width, 800);
  EXPECT_EQ(png.height, 600);
  EXPECT_GT(count_colour(png, palette(2), 0, 800), 200);
}

TEST(WritePng, NanPointsBreakTheLine) {
  // A horizontal line across x in [0, 1] with the points in (0.4, 0.6) missing.
  std::vector<double> x, y;
  for (int i = 0; i <= 100; ++i) {
    x.push_back(i / 100.0);
    y.push_back(i > 40 && i < 60 ? kNaN : 0.5);
  }
  y[10] = std::numeric_limits<double>::infinity();
  Figure fig;
  fig.width_px = 600;
  fig.height_px = 400;
  fig.panels.push_back({.title = "gap",
                        .series = {{.label = "broken", .x = x, .y = y, .color = palette(3)},
                                   {.label = "empty", .color = palette(4)},
                                   {.label = "all NaN", .x = {1, 2}, .y = {kNaN, kNaN}, .color = palette(5)}},
                        .x_range = std::pair{0.0, 1.0},
                        .legend = false});
  TempDir dir;
  const std::string path = dir.file("gap.png");
  ASSERT_TRUE(write_png(fig, path).ok());
  const DecodedPng png = read_png(path);
  ASSERT_TRUE(png.ok);
  // Columns with the series colour form two runs (and a dot at the lone point 9/11 around the Inf
  // is part of the first run), separated by a gap of roughly a fifth of the plot width.
  std::vector<bool> lit(static_cast<std::size_t>(png.width), false);
  for (int xp = 0; xp < png.width; ++xp)
    for (int yp = 0; yp < png.height; ++yp) lit[xp] = lit[xp] || png.at(xp, yp) == palette(3);
  int first = -1, last = -1, widest_gap = 0, gap = 0;
  for (int xp = 0; xp < png.width; ++xp) {
    if (!lit[xp]) {
      ++gap;
      continue;
    }
    if (first < 0) first = xp;
    if (last >= 0) widest_gap = std::max(widest_gap, gap);
    last = xp;
    gap = 0;
  }
  ASSERT_GT(last, first);
  EXPECT_GT(widest_gap, (last - first) / 8);
  EXPECT_LT(widest_gap, (last - first) / 3);
}

TEST(WritePng, EmptyAndAllNanPanelsAndLogAxes) {
  Figure fig;
  fig.columns = 3;
  fig.panels.push_back({.title = "empty"});
  fig.panels.push_back(
      {.title = "all NaN", .series = {{.label = "nan", .x = {kNaN}, .y = {kNaN}, .color = palette(0)}}});
  std::vector<double> t, uf;
  for (int i = 0; i < 100; ++i) {
    t.push_back(i);
    uf.push_back(std::pow(10.0, -0.05 * i) * (i == 50 ? -1.0 : 1.0));  // a non-positive value is a gap
  }
  fig.panels.push_back({.title = "Uf",
                        .x_label = "step",
                        .y_label = "Uf",
                        .series = {{.label = "Uf", .x = t, .y = uf, .color = palette(6), .markers = true}},
                        .log_y = true});
  const Result<Image> image = render(fig);
  ASSERT_TRUE(image.ok()) << image.status().message();
  EXPECT_GT(count_colour(image.value(), palette(6)), 100);

  TempDir dir;
  EXPECT_TRUE(write_png(fig, dir.file("mixed.png")).ok());
}

TEST(WritePng, TinyFigureDoesNotCrash) {
  Figure fig = two_panel_figure();
  fig.width_px = 30;
  fig.height_px = 20;
  EXPECT_TRUE(render(fig).ok());
}

TEST(WritePng, InvalidFiguresAreErrors) {
  TempDir dir;
  Figure fig = two_panel_figure();
  fig.panels[0].series[0].y.pop_back();
  const Status mismatch = write_png(fig, dir.file("bad.png"));
  EXPECT_EQ(mismatch.code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(dir.file("bad.png")));

  Figure log_fig = two_panel_figure();
  log_fig.panels[1].log_y = true;
  log_fig.panels[1].y_range = std::pair{-1.0, 1.0};
  EXPECT_EQ(render(log_fig).status().code(), ErrorCode::kInvalidArgument);

  Figure empty_size = two_panel_figure();
  empty_size.width_px = 0;
  EXPECT_EQ(render(empty_size).status().code(), ErrorCode::kInvalidArgument);
}

TEST(WritePng, DirectoryPathIsAnIoErrorAndLeavesNoTemporary) {
  TempDir dir;
  const std::string target = dir.file("a_directory");
  fs::create_directories(target);
  const Status status = write_png(two_panel_figure(), target);
  EXPECT_EQ(status.code(), ErrorCode::kIo);
  EXPECT_NE(status.message().find(target), std::string::npos) << status.message();
  EXPECT_FALSE(fs::exists(target + ".tmp"));
  EXPECT_TRUE(fs::is_directory(target));
}

TEST(WritePng, MissingParentFolderIsAnIoError) {
  TempDir dir;
  const std::string target = dir.file("no/such/folder/figure.png");
  const Status status = write_png(two_panel_figure(), target);
  EXPECT_EQ(status.code(), ErrorCode::kIo);
  EXPECT_NE(status.message().find(target), std::string::npos) << status.message();
  EXPECT_TRUE(fs::is_empty(dir.path()));
}
