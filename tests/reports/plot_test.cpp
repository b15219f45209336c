#include "reports/plot.h"

#include <cmath>

#include "reports/coverage_report.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

namespace vnmpc::reports {
namespace {

TEST(Plot, RendersADecodablePngWithTheContent) {
  Figure f;
  f.title = "test";
  f.x_label = "x";
  f.y_label = "y";
  f.width = 400;
  f.height = 300;
  f.series.push_back({"line", {0, 1, 2}, {0, 1, 0}, {255, 0, 0}, 2});
  f.bands.push_back({"band", {0, 2}, {-1, -1}, {1, 1}, {0, 0, 255}});
  f.boxes.push_back({"box", {{0.5, 1.5, -0.5, 0.5}}, {0, 255, 0}, true});
  const std::vector<unsigned char> png = render_png(f);
  ASSERT_GT(png.size(), 100u);
  const cv::Mat img = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_EQ(img.cols, 400);
  ASSERT_EQ(img.rows, 300);
  // Some pixel is pure-ish red (the line, BGR order).
  bool red = false;
  for (int y = 0; y < img.rows && !red; ++y) {
    for (int x = 0; x < img.cols && !red; ++x) {
      const auto p = img.at<cv::Vec3b>(y, x);
      red = p[2] > 200 && p[1] < 60 && p[0] < 60;
    }
  }
  EXPECT_TRUE(red);
}

// The legend goes where it hides the least: with the data crowding the upper right, its
// patches (an entry of a colour found nowhere else) are drawn in another corner.
TEST(Plot, TheLegendAvoidsTheCornerTheDataFill) {
  Figure f;
  f.width = 400;
  f.height = 300;
  Series s{"data", {}, {}, {255, 0, 0}, 3};
  for (int i = 0; i <= 200; ++i) {
    s.x.push_back(0.5 + 0.5 * i / 200.0);
    s.y.push_back(i % 2 ? 1.0 : 0.4);  // a dense zigzag over the upper right quarter
  }
  s.x.push_back(0.0);  // the axes reach down to 0
  s.y.push_back(0.0);
  f.series.push_back(s);
  f.boxes.push_back({"marker", {}, {0, 255, 0}, true});
  const cv::Mat img = cv::imdecode(render_png(f), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  int green = 0, green_upper_right = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const auto p = img.at<cv::Vec3b>(y, x);
      if (p[1] > 200 && p[0] < 60 && p[2] < 60) {
        ++green;
        green_upper_right += x > img.cols / 2 && y < img.rows / 2;
      }
    }
  }
  EXPECT_GT(green, 50);
  EXPECT_EQ(green_upper_right, 0);
}

TEST(Plot, NiceTicksCoverTheRange) {
  const auto t = nice_ticks(0.013, 0.161);
  ASSERT_GE(t.size(), 3u);
  EXPECT_GE(t.front(), 0.013);
  EXPECT_LE(t.back(), 0.161);
  EXPECT_DOUBLE_EQ(nice_ticks(0, 1, 5)[1], 0.2);
}

}  // namespace
}  // namespace vnmpc::reports

namespace vnmpc::reports {
namespace {

TEST(CoverageFigure, DrawsTheTubeAndTheMeasurementDeterministically) {
  CoverageRow row;
  CoverageResult c;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.01 * i, y = std::sin(6.0 * t);
    c.t.push_back(t);
    c.reading.push_back(Interval(y - 1e-3, y + 1e-3));
    c.tube.push_back(i < 150 ? Interval(y - 0.05 - 0.001 * i, y + 0.05 + 0.001 * i)
                             : Interval::empty());
  }
  row.series.push_back(c);
  const auto a = coverage_figure(row, {}, "test");
  const auto b = coverage_figure(row, {}, "test");
  EXPECT_EQ(a, b);  // deterministic bytes
  const cv::Mat img = cv::imdecode(a, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  int blue = 0, black = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const auto p = img.at<cv::Vec3b>(y, x);
      blue += p[0] > 150 && p[0] > p[2] + 40;        // the tube band (blue, blended)
      black += p[0] < 40 && p[1] < 40 && p[2] < 40;  // the measurement
    }
  }
  EXPECT_GT(blue, 2000);
  EXPECT_GT(black, 500);
}

}  // namespace
}  // namespace vnmpc::reports
