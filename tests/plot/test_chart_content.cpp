// Figures checked by what they show, not by their bytes: the curve's pixels lie where the data
// says, every decade of a log axis carries a label, the background is white, strokes and text
// are anti-aliased (cairo), and an SVG parses as XML with one path per stroke and a glyph for
// every character. The raster checks run for every renderer this build has (the bitmap one
// always, cairo where it was found), so the fallback stays tested in a cairo build too.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "triaxial_figure.hpp"
#include "grainfit/plot/png_plot.hpp"

namespace fs = std::filesystem;
using namespace grainfit;
using namespace grainfit::plot;

namespace {

constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kFrame{70, 70, 70};  // render.cpp's frame and tick colour
constexpr int kTickLength = 5;      // render.cpp's major tick; minor ticks are 3 pixels

class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ = fs::temp_directory_path() /
            ("grainfit_chart_test_" + std::to_string(stamp) + "_" + std::to_string(counter++));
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

std::vector<Renderer> renderers() {
  std::vector<Renderer> r = {Renderer::kBitmap};
  if (renderer_available(Renderer::kCairo)) r.push_back(Renderer::kCairo);
  return r;
}

Image render_with(const Figure& fig, Renderer r) {
  Result<Image> image = render(fig, r);
  EXPECT_TRUE(image.ok()) << image.status().message();
  return image.ok() ? image.value() : Image();
}

int luminance(Rgb c) { return (299 * c.r + 587 * c.g + 114 * c.b) / 1000; }
bool dark(Rgb c) { return luminance(c) < 150; }  // text ink (kInk is 30, 30, 30), not grid or background

// The plot frame of a one-panel figure, found from its one-pixel outline: the outermost columns
// and rows that hold a long run of the frame colour. As render.cpp's Rect: [x0, x1) x [y0, y1).
struct Frame {
  int x0 = -1, y0 = -1, x1 = -1, y1 = -1;
  bool found() const { return x0 >= 0 && y0 >= 0 && x1 > x0 + 20 && y1 > y0 + 20; }
  // Where render.cpp puts a value at fraction u of the axis (pixel centres from edge to edge).
  double px(double u) const { return x0 + 0.5 + u * (x1 - x0 - 1); }
  double py(double u) const { return y1 - 0.5 - u * (y1 - y0 - 1); }
};

Frame find_frame(const Image& image) {
  Frame f;
  const auto longest_run = [&](bool column, int index) {
    int best = 0, run = 0;
    const int n = column ? image.height() : image.width();
    for (int k = 0; k < n; ++k) {
      const Rgb c = column ? image.at(index, k) : image.at(k, index);
      run = c == kFrame ? run + 1 : 0;
      best = std::max(best, run);
    }
    return best;
  };
  for (int x = 0; x < image.width(); ++x)
    if (longest_run(true, x) > image.height() / 3) {
      if (f.x0 < 0) f.x0 = x;
      f.x1 = x + 1;
    }
  for (int y = 0; y < image.height(); ++y)
    if (longest_run(false, y) > image.width() / 3) {
      if (f.y0 < 0) f.y0 = y;
      f.y1 = y + 1;
    }
  return f;
}

// Runs of true values, with gaps of up to max_gap false values bridged; [begin, end) each.
std::vector<std::pair<int, int>> runs(const std::vector<bool>& on, int max_gap) {
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < static_cast<int>(on.size()); ++i) {
    if (!on[static_cast<std::size_t>(i)]) continue;
    if (!out.empty() && i - out.back().second <= max_gap)
      out.back().second = i + 1;
    else
      out.push_back({i, i + 1});
  }
  return out;
}

// How much of colour c a pixel holds over white, if it is a blend of the two (else a negative
// number): the per-channel estimates must agree.
double coverage_of(Rgb pixel, Rgb c) {
  const int p[3] = {pixel.r, pixel.g, pixel.b}, q[3] = {c.r, c.g, c.b};
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k < 3; ++k) {
    if (255 - q[k] < 60) continue;  // a channel the colour hardly darkens says little
    const double a = (255.0 - p[k]) / (255.0 - q[k]);
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  return hi - lo < 0.2 ? std::clamp((lo + hi) / 2, 0.0, 1.0) : -1.0;
}

Figure one_panel(std::vector<double> x, std::vector<double> y) {
  Figure fig;
  fig.width_px = 700;
  fig.height_px = 500;
  fig.panels.push_back({.series = {{.label = "curve", .x = std::move(x), .y = std::move(y), .color = palette(0)}},
                        .legend = false});
  return fig;
}

// --- a small XML well-formedness check, enough for an SVG file

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
};

// Parses the whole text; false with a message on anything that is not well-formed XML.
bool parse_xml(const std::string& text, std::vector<XmlElement>& elements, std::string& error) {
  std::vector<std::string> open;
  std::size_t i = 0, roots = 0;
  const auto fail = [&](const std::string& why) {
    error = why + " at offset " + std::to_string(i);
    return false;
  };
  const auto is_name = [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == ':' || ch == '-' || ch == '_' || ch == '.';
  };
  while (i < text.size()) {
    if (text[i] != '<') {
      if (open.empty() && !std::isspace(static_cast<unsigned char>(text[i]))) return fail("text outside the root");
      ++i;
      continue;
    }
    if (text.compare(i, 4, "<!--") == 0) {
      const std::size_t end = text.find("-->", i);
      if (end == std::string::npos) return fail("unclosed comment");
      i = end + 3;
      continue;
    }
    if (text.compare(i, 2, "<?") == 0) {
      const std::size_t end = text.find("?>", i);
      if (end == std::string::npos) return fail("unclosed declaration");
      i = end + 2;
      continue;
    }
    if (text.compare(i, 2, "</") == 0) {
      std::size_t j = i + 2;
      while (j < text.size() && is_name(text[j])) ++j;
      const std::string name = text.substr(i + 2, j - i - 2);
      while (j < text.size() && std::isspace(static_cast<unsigned char>(text[j]))) ++j;
      if (j >= text.size() || text[j] != '>') return fail("bad end tag");
      if (open.empty() || open.back() != name) return fail("end tag </" + name + "> does not match");
      open.pop_back();
      i = j + 1;
      continue;
    }
    std::size_t j = i + 1;
    while (j < text.size() && is_name(text[j])) ++j;
    XmlElement element{text.substr(i + 1, j - i - 1), {}};
    if (element.name.empty()) return fail("empty element name");
    bool self_closing = false;
    for (;;) {
      while (j < text.size() && std::isspace(static_cast<unsigned char>(text[j]))) ++j;
      if (j >= text.size()) return fail("unterminated tag");
      if (text[j] == '>') break;
      if (text.compare(j, 2, "/>") == 0) {
        self_closing = true;
        ++j;
        break;
      }
      const std::size_t k = j;
      while (j < text.size() && is_name(text[j])) ++j;
      const std::string key = text.substr(k, j - k);
      if (key.empty() || j + 1 >= text.size() || text[j] != '=' || (text[j + 1] != '"' && text[j + 1] != '\''))
        return fail("bad attribute in <" + element.name + ">");
      const char quote = text[j + 1];
      const std::size_t end = text.find(quote, j + 2);
      if (end == std::string::npos) return fail("unterminated attribute value");
      if (!element.attributes.emplace(key, text.substr(j + 2, end - j - 2)).second)
        return fail("attribute " + key + " twice");
      j = end + 1;
    }
    if (open.empty() && ++roots > 1) return fail("a second root element");
    if (!self_closing) open.push_back(element.name);
    elements.push_back(std::move(element));
    i = j + 1;
  }
  if (!open.empty()) return fail("<" + open.back() + "> is never closed");
  if (roots != 1) return fail("no root element");
  return true;
}

std::size_t code_points(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
  return n;
}

Figure legend_figure() { return grainfit::testing::triaxial_figure(100, "YADE"); }

}  // namespace

TEST(ChartRenderers, TheDefaultIsCairoWhereItWasBuilt) {
  EXPECT_TRUE(renderer_available(Renderer::kBitmap));
  EXPECT_TRUE(renderer_available(default_renderer()));
  EXPECT_EQ(default_renderer() == Renderer::kCairo, renderer_available(Renderer::kCairo));
  EXPECT_STREQ(renderer_name(Renderer::kCairo), "cairo");
  EXPECT_STREQ(renderer_name(Renderer::kBitmap), "bitmap");
  if (!renderer_available(Renderer::kCairo)) {
    EXPECT_EQ(render(legend_figure(), Renderer::kCairo).status().code(), ErrorCode::kInvalidArgument);
  }
}

TEST(ChartContent, BackgroundIsWhite) {
  for (Renderer r : renderers()) {
    SCOPED_TRACE(renderer_name(r));
    Figure fig = legend_figure();
    const Image image = render_with(fig, r);
    ASSERT_EQ(image.width(), fig.width_px);
    ASSERT_EQ(image.height(), fig.height_px);
    // The outer border is background everywhere, and most of the figure is too.
    for (int x = 0; x < image.width(); ++x) {
      ASSERT_EQ(image.at(x, 0), kWhite) << x;
      ASSERT_EQ(image.at(x, image.height() - 1), kWhite) << x;
    }
    for (int y = 0; y < image.height(); ++y) {
      ASSERT_EQ(image.at(0, y), kWhite) << y;
      ASSERT_EQ(image.at(image.width() - 1, y), kWhite) << y;
    }
    long white = 0;
    for (int y = 0; y < image.height(); ++y)
      for (int x = 0; x < image.width(); ++x) white += image.at(x, y) == kWhite;
    EXPECT_GT(white, 0.7 * image.width() * image.height());
  }
}

TEST(ChartContent, CurvePixelsLieWhereTheDataSays) {
  // y = 50 + 30 sin(x / 2) on fixed ranges: the frame gives the mapping from data to pixels.
  std::vector<double> x, y;
  for (int i = 0; i <= 400; ++i) {
    x.push_back(10.0 * i / 400);
    y.push_back(50.0 + 30.0 * std::sin(x.back() / 2.0));
  }
  Figure fig = one_panel(x, y);
  fig.panels[0].x_range = std::pair{0.0, 10.0};
  fig.panels[0].y_range = std::pair{0.0, 100.0};
  for (Renderer r : renderers()) {
    SCOPED_TRACE(renderer_name(r));
    const Image image = render_with(fig, r);
    const Frame f = find_frame(image);
    ASSERT_TRUE(f.found());
    int columns = 0, on_curve = 0;
    double worst = 0.0;
    for (int col = f.x0 + 3; col < f.x1 - 3; ++col) {
      ++columns;
      // The coverage-weighted centre of the curve's pixels in this column.
      double weight = 0.0, moment = 0.0;
      for (int row = f.y0 + 1; row < f.y1 - 1; ++row) {
        const double a = coverage_of(image.at(col, row), palette(0));
        if (a < 0.05) continue;
        weight += a;
        moment += a * (row + 0.5);
      }
      if (weight < 1.0) continue;  // a line two pixels wide leaves about two pixels' worth
      ++on_curve;
      const double u = (col + 0.5 - (f.x0 + 0.5)) / (f.x1 - f.x0 - 1);
      const double expected = f.py((50.0 + 30.0 * std::sin(10.0 * u / 2.0)) / 100.0);
      worst = std::max(worst, std::fabs(moment / weight - expected));
    }
    EXPECT_GT(on_curve, 0.95 * columns);
    EXPECT_LT(worst, 1.0) << "pixels, between the drawn curve and the data";
  }
}

TEST(ChartContent, EveryDecadeOfALogAxisIsLabelled) {
  // x over 1 to 1e5 (six decade ticks), y over 1e-6 to 1e2 (nine); no axis titles, so the only
  // text near the axes is the tick labels.
  std::vector<double> x, y;
  for (int i = 0; i <= 100; ++i) {
    x.push_back(std::pow(10.0, 5.0 * i / 100));
    y.push_back(std::pow(10.0, -6.0 + 8.0 * i / 100));
  }
  const Figure fig = one_panel(x, y);
  Figure log_fig = fig;
  log_fig.panels[0].log_x = log_fig.panels[0].log_y = true;
  for (Renderer r : renderers()) {
    SCOPED_TRACE(renderer_name(r));
    const Image image = render_with(log_fig, r);
    const Frame f = find_frame(image);
    ASSERT_TRUE(f.found());

    // Major ticks reach kTickLength pixels out of the frame, minor ones only 3.
    std::vector<int> y_ticks, x_ticks;
    for (int row = f.y0; row < f.y1; ++row)
      if (image.at(f.x0 - kTickLength, row) == kFrame) y_ticks.push_back(row);
    for (int col = f.x0; col < f.x1; ++col)
      if (image.at(col, f.y1 + kTickLength - 1) == kFrame) x_ticks.push_back(col);
    ASSERT_EQ(y_ticks.size(), 9u);
    ASSERT_EQ(x_ticks.size(), 6u);

    // y labels: ink left of the ticks, projected onto rows: one blob per decade, each centred
    // on its tick.
    // (Rows down to just above the x labels, which start kTickLength + 4 below the frame.)
    std::vector<bool> ink_rows(static_cast<std::size_t>(image.height()), false);
    for (int row = 0; row < f.y1 + kTickLength + 3; ++row)
      for (int col = 0; col < f.x0 - kTickLength - 1; ++col) ink_rows[row] = ink_rows[row] || dark(image.at(col, row));
    const auto y_labels = runs(ink_rows, 1);
    ASSERT_EQ(y_labels.size(), y_ticks.size());
    for (std::size_t k = 0; k < y_labels.size(); ++k) {
      const double centre = (y_labels[k].first + y_labels[k].second) / 2.0;
      EXPECT_NEAR(centre, y_ticks[k], 6.0) << "label " << k;
    }

    // x labels: the first band of ink below the ticks (right of the y labels, the lowest of
    // which reaches below the frame), projected onto columns (the gaps between the glyphs of one
    // label are bridged, those between labels are wider).
    int band0 = -1, band1 = -1;
    for (int row = f.y1 + kTickLength; row < image.height(); ++row) {
      bool any = false;
      for (int col = f.x0 - kTickLength - 3; col < image.width(); ++col) any = any || dark(image.at(col, row));
      if (any && band0 < 0) band0 = row;
      if (!any && band0 >= 0) {
        band1 = row;
        break;
      }
    }
    ASSERT_GT(band0, 0);
    ASSERT_GT(band1, band0);
    std::vector<bool> ink_columns(static_cast<std::size_t>(image.width()), false);
    for (int col = 0; col < image.width(); ++col)
      for (int row = band0; row < band1; ++row) ink_columns[col] = ink_columns[col] || dark(image.at(col, row));
    const auto x_labels = runs(ink_columns, 4);
    ASSERT_EQ(x_labels.size(), x_ticks.size());
    for (std::size_t k = 0; k < x_labels.size(); ++k) {
      const double centre = (x_labels[k].first + x_labels[k].second) / 2.0;
      EXPECT_NEAR(centre, x_ticks[k], 4.0) << "label " << k;
    }
  }
}

TEST(ChartContent, CairoStrokesAndTextAreAntiAliased) {
  if (!renderer_available(Renderer::kCairo)) GTEST_SKIP() << "built without cairo";
  std::vector<double> x, y;
  for (int i = 0; i <= 50; ++i) {
    x.push_back(i);
    y.push_back(0.7 * i);
  }
  Figure fig = one_panel(x, y);
  fig.title = "Deviator stress σ1 − σ3";
  const Image image = render_with(fig, Renderer::kCairo);
  const Frame f = find_frame(image);
  ASSERT_TRUE(f.found());
  // Along the slanted line, partly covered pixels: many shades between white and the colour.
  std::set<int> shades;
  for (int row = f.y0 + 2; row < f.y1 - 2; ++row)
    for (int col = f.x0 + 2; col < f.x1 - 2; ++col)
      if (const double a = coverage_of(image.at(col, row), palette(0)); a > 0.05 && a < 0.95)
        shades.insert(static_cast<int>(a * 20));
  EXPECT_GE(shades.size(), 12u);
  // The title's glyphs have grey edges; the bitmap font is ink or background only.
  int grey = 0, ink = 0;
  for (int row = 0; row < f.y0 - 1; ++row)
    for (int col = 0; col < image.width(); ++col) {
      const int l = luminance(image.at(col, row));
      grey += l > 60 && l < 220;
      ink += l <= 60;
    }
  EXPECT_GT(ink, 50);
  EXPECT_GT(grey, ink / 4);
  const Image bitmap = render_with(fig, Renderer::kBitmap);
  int bitmap_grey = 0;
  for (int row = 0; row < f.y0 - 1; ++row)
    for (int col = 0; col < bitmap.width(); ++col) {
      const int l = luminance(bitmap.at(col, row));
      bitmap_grey += l > 60 && l < 220;
    }
  EXPECT_EQ(bitmap_grey, 0);
}

TEST(ChartSvg, ParsesAsXmlWithAPathPerStrokeAndAGlyphPerCharacter) {
  if (!renderer_available(Renderer::kCairo)) GTEST_SKIP() << "built without cairo";
  TempDir dir;
  const std::string path = dir.file("triaxial.svg");
  const Figure fig = legend_figure();
  ASSERT_TRUE(write_png(fig, path).ok());  // the extension picks SVG, whichever writer is called
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();

  std::vector<XmlElement> elements;
  std::string error;
  ASSERT_TRUE(parse_xml(text.str(), elements, error)) << error;
  ASSERT_FALSE(elements.empty());
  EXPECT_EQ(elements[0].name, "svg");
  EXPECT_EQ(elements[0].attributes["width"].rfind("1200", 0), 0u) << elements[0].attributes["width"];
  EXPECT_EQ(elements[0].attributes["height"].rfind("500", 0), 0u) << elements[0].attributes["height"];

  // Strokes: each series is one path, and so is its sample line in the legend; the dashed one
  // (and its sample) carry a dash array. Rectangles, markers and glyphs are fills.
  int strokes = 0, dashed = 0;
  std::set<std::string> symbols;
  std::vector<std::string> uses;
  for (const XmlElement& e : elements) {
    const auto style = e.attributes.find("style");
    if (e.name == "path" && style != e.attributes.end() && style->second.find("fill:none") != std::string::npos) {
      ++strokes;
      dashed += style->second.find("stroke-dasharray") != std::string::npos;
    }
    if (e.name == "symbol") symbols.insert(e.attributes.at("id"));
    if (e.name == "use") uses.push_back(e.attributes.count("xlink:href") ? e.attributes.at("xlink:href") : "");
  }
  EXPECT_EQ(strokes, 6);
  EXPECT_EQ(dashed, 2);
  // Text is drawn as glyph outlines (<use> of a <symbol>), one per character, so the file looks
  // the same without the font: at least the fixed texts' characters, more for the tick labels.
  std::size_t fixed_text = code_points(fig.title);
  for (const Panel& p : fig.panels) {
    fixed_text += code_points(p.title) + code_points(p.x_label) + code_points(p.y_label);
    for (const Series& s : p.series) fixed_text += code_points(s.label);
  }
  EXPECT_GE(uses.size(), fixed_text + 10);
  for (const std::string& href : uses) {
    ASSERT_FALSE(href.empty());
    EXPECT_TRUE(symbols.count(href.substr(1))) << href;
  }
}

TEST(ChartSvg, WriteErrorsNameThePathAndLeaveNoTemporary) {
  TempDir dir;
  const Figure fig = legend_figure();
  if (!renderer_available(Renderer::kCairo)) {
    const Status s = write_figure(fig, dir.file("figure.svg"));
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(s.message().find("cairo"), std::string::npos) << s.message();
    EXPECT_TRUE(fs::is_empty(dir.path()));
    return;
  }
  const std::string folder = dir.file("a_directory.svg");
  fs::create_directories(folder);
  const Status on_folder = write_figure(fig, folder);
  EXPECT_EQ(on_folder.code(), ErrorCode::kIo);
  EXPECT_NE(on_folder.message().find(folder), std::string::npos) << on_folder.message();
  const std::string missing = dir.file("no/such/folder/figure.SVG");
  const Status in_missing = write_figure(fig, missing);
  EXPECT_EQ(in_missing.code(), ErrorCode::kIo);
  EXPECT_NE(in_missing.message().find(missing), std::string::npos) << in_missing.message();
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);  // the folder only
  Figure bad = fig;
  bad.panels[0].series[0].y.pop_back();
  EXPECT_EQ(write_figure(bad, dir.file("bad.svg")).code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(dir.file("bad.svg")));
}
