#include "reports/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vnmpc::reports {

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step; t += step)
    ticks.push_back(std::fabs(t) < 1e-12 * step ? 0.0 : t);
  return ticks;
}

namespace {

cv::Scalar bgr(Color c) { return cv::Scalar(c.b, c.g, c.r); }

std::string tick_label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::vector<unsigned char> render_png(const Figure& f) {
  cv::Mat img(f.height, f.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 90, right = 20, top = 40, bottom = 60;
  const int pw = f.width - left - right, ph = f.height - top - bottom;
  // Data range.
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto take = [&](double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  };
  for (const auto& s : f.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) take(s.x[i], s.y[i]);
  }
  for (const auto& b : f.bands) {
    for (std::size_t i = 0; i < b.x.size(); ++i) {
      take(b.x[i], b.lo[i]);
      take(b.x[i], b.hi[i]);
    }
  }
  for (const auto& bx : f.boxes) {
    for (const auto& r : bx.boxes) {
      take(r[0], r[2]);
      take(r[1], r[3]);
    }
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (x1 == x0) x0 -= 0.5, x1 += 0.5;
  if (y1 == y0) y0 -= 0.5, y1 += 0.5;
  const double ypad = 0.05 * (y1 - y0);
  y0 -= ypad;
  y1 += ypad;
  if (std::isfinite(f.y_min) && std::isfinite(f.y_max) && f.y_min < f.y_max) {
    y0 = f.y_min;
    y1 = f.y_max;
  }
  // Pixel coordinates, clipped to the plot area (a little outside it for lines that leave).
  auto px = [&](double x) {
    const double v = left + (x - x0) / (x1 - x0) * pw;
    return static_cast<int>(std::lround(std::clamp(v, left - 1.0, left + pw + 1.0)));
  };
  auto py = [&](double y) {
    const double v = top + ph - (y - y0) / (y1 - y0) * ph;
    return static_cast<int>(std::lround(std::clamp(v, top - 1.0, top + ph + 1.0)));
  };
  const cv::Scalar grid(225, 225, 225), axis(60, 60, 60);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  for (double t : nice_ticks(x0, x1)) {
    cv::line(img, {px(t), top}, {px(t), top + ph}, grid, 1);
    const std::string s = tick_label(t);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, font, 0.45, 1, &base);
    cv::putText(img, s, {px(t) - sz.width / 2, top + ph + 18}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  for (double t : nice_ticks(y0, y1)) {
    cv::line(img, {left, py(t)}, {left + pw, py(t)}, grid, 1);
    const std::string s = tick_label(t);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, font, 0.45, 1, &base);
    cv::putText(img, s, {left - 8 - sz.width, py(t) + 5}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  // Content: bands, boxes, then series on top.
  cv::Mat overlay = img.clone();
  for (const auto& b : f.bands) {
    std::vector<cv::Point> poly;
    for (std::size_t i = 0; i < b.x.size(); ++i) poly.emplace_back(px(b.x[i]), py(b.hi[i]));
    for (std::size_t i = b.x.size(); i-- > 0;) poly.emplace_back(px(b.x[i]), py(b.lo[i]));
    if (!poly.empty())
      cv::fillPoly(overlay, std::vector<std::vector<cv::Point>>{poly}, bgr(b.color), cv::LINE_AA);
  }
  for (const auto& bx : f.boxes) {
    for (const auto& r : bx.boxes) {
      const cv::Rect rect(
          cv::Point(px(r[0]), py(r[3])),
          cv::Point(std::max(px(r[1]), px(r[0]) + 1), std::max(py(r[2]), py(r[3]) + 1)));
      if (bx.filled) cv::rectangle(overlay, rect, bgr(bx.color), cv::FILLED);
      cv::rectangle(img, rect, bgr(bx.color), 1);
    }
  }
  cv::addWeighted(overlay, 0.45, img, 0.55, 0.0, img);
  img(cv::Rect(0, 0, f.width, top)).setTo(cv::Scalar(255, 255, 255));
  for (const auto& s : f.series) {
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      pts.emplace_back(px(s.x[i]), py(s.y[i]));
    if (pts.size() > 1) cv::polylines(img, pts, false, bgr(s.color), s.thickness, cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, axis, 1);
  // Title and labels.
  cv::putText(img, f.title, {left, 26}, font, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  int base = 0;
  const cv::Size xs = cv::getTextSize(f.x_label, font, 0.5, 1, &base);
  cv::putText(img, f.x_label, {left + pw / 2 - xs.width / 2, f.height - 15}, font, 0.5, axis, 1,
              cv::LINE_AA);
  {
    const cv::Size ys = cv::getTextSize(f.y_label, font, 0.5, 1, &base);
    cv::Mat label(ys.height + 10, ys.width + 10, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label, f.y_label, {5, ys.height + 2}, font, 0.5, axis, 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int ry = std::max(0, top + ph / 2 - rotated.rows / 2);
    if (ry + rotated.rows <= img.rows && rotated.cols + 5 <= img.cols)
      rotated.copyTo(img(cv::Rect(5, ry, rotated.cols, rotated.rows)));
  }
  // Legend, right-aligned to its widest entry.
  int widest = 0, entries = 0;
  auto measure = [&](const std::string& text) {
    int b = 0;
    widest = std::max(widest, cv::getTextSize(text, font, 0.45, 1, &b).width);
    entries += !text.empty();
  };
  for (const auto& b : f.bands) measure(b.label);
  for (const auto& b : f.boxes) measure(b.label);
  for (const auto& s : f.series) measure(s.label);
  // The legend goes in the corner of the plot area where it hides the least of the content
  // (pixels darker than the light bands and the grid), on a white backing; the upper right wins
  // ties.
  const int lw = std::min(widest + 45, pw - 10), lh = std::min(20 * entries + 6, ph - 10);
  int lx0 = left + pw - lw - 5, ly0 = top + 5;
  if (entries > 0 && lw > 0 && lh > 0) {
    long best = -1;
    for (const auto& [cx, cy] :
         {std::pair{left + pw - lw - 5, top + 5}, std::pair{left + 5, top + 5},
          std::pair{left + pw - lw - 5, top + ph - lh - 5},
          std::pair{left + 5, top + ph - lh - 5}}) {
      long hidden = 0;
      const cv::Mat area = img(cv::Rect(cx, cy, lw, lh));
      for (int y = 0; y < area.rows; ++y) {
        for (int x = 0; x < area.cols; ++x) {
          const auto px = area.at<cv::Vec3b>(y, x);
          hidden += std::min({px[0], px[1], px[2]}) < 200;
        }
      }
      if (best < 0 || hidden < best) best = hidden, lx0 = cx, ly0 = cy;
    }
    cv::Mat back = img(cv::Rect(lx0, ly0, lw, lh));
    cv::Mat white(back.size(), back.type(), cv::Scalar(255, 255, 255));
    cv::addWeighted(white, 0.8, back, 0.2, 0.0, back);
  }
  int ly = ly0 + 13;
  auto legend = [&](const std::string& text, Color c, bool patch) {
    if (text.empty()) return;
    const int lx = lx0 + 5;
    if (patch) {
      cv::rectangle(img, {lx, ly - 9}, {lx + 22, ly + 3}, bgr(c), cv::FILLED);
    } else {
      cv::line(img, {lx, ly - 3}, {lx + 22, ly - 3}, bgr(c), 2, cv::LINE_AA);
    }
    cv::putText(img, text, {lx + 30, ly + 2}, font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    ly += 20;
  };
  for (const auto& b : f.bands) legend(b.label, b.color, true);
  for (const auto& b : f.boxes) legend(b.label, b.color, true);
  for (const auto& s : f.series) legend(s.label, s.color, false);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error("PNG encoding failed");
  return png;
}

}  // namespace vnmpc::reports
