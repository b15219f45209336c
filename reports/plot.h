#pragma once
// A small headless plotting module on OpenCV (core, imgproc, imgcodecs): line series, interval
// bands and boxes on linear axes with ticks, labels and a legend, written as PNG. No windows.

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace vnmpc::reports {

struct Color {
  unsigned char r = 0, g = 0, b = 0;
};

struct Series {
  std::string label;
  std::vector<double> x, y;
  Color color{31, 119, 180};
  int thickness = 2;
};

/// A band between lo(x) and hi(x) (an interval-valued signal).
struct Band {
  std::string label;
  std::vector<double> x, lo, hi;
  Color color{255, 127, 14};
};

/// Axis-aligned rectangles [x0, x1] x [y0, y1] (e.g. a projection of a paving).
struct Boxes {
  std::string label;
  std::vector<std::array<double, 4>> boxes;  // x0, x1, y0, y1
  Color color{44, 160, 44};
  bool filled = true;
};

struct Figure {
  std::string title, x_label, y_label;
  int width = 900, height = 560;
  /// A fixed y range (both finite and y_min < y_max); otherwise the range of the content.
  /// Content outside the range is clipped to the plot area.
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  std::vector<Band> bands;
  std::vector<Boxes> boxes;
  std::vector<Series> series;
};

/// Renders the figure to PNG bytes. Throws std::runtime_error if encoding fails.
std::vector<unsigned char> render_png(const Figure& figure);

/// "Nice" tick positions covering [lo, hi] (about `target` of them).
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

}  // namespace vnmpc::reports
