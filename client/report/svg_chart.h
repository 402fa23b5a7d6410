// SvgChart: small line and scatter charts as inline SVG, for the HTML report and demctl plot.
// Axes are linear with "nice" ticks; every axis carries a quantity and its unit. Series differ
// by colour *and* by dash pattern and marker shape, so they stay apart in greyscale.
#ifndef DEMSVC_CLIENT_REPORT_SVG_CHART_H_
#define DEMSVC_CLIENT_REPORT_SVG_CHART_H_

#include <string>
#include <vector>

namespace dem::report {

struct Series {
  Series() = default;
  Series(std::string l) : label(std::move(l)) {}  // NOLINT: {"fine"} reads well
  std::string label;
  std::vector<double> x, y;  // NaN points are skipped
  std::vector<double> err;   // per point, half the height of its error bar (none if NaN,
                             // not positive or missing): e.g. the replicates' standard deviation
  bool line = true;          // join the points
  bool markers = true;
  bool open = false;         // hollow markers (e.g. a published value beside ours)
  int style = -1;            // palette index; -1 = the series' position
};

// A vertical or horizontal reference line with a label (e.g. "L_c", "divergence").
struct RefLine {
  bool vertical = true;
  double at = 0;
  std::string label;
};

// Filled polygons in data coordinates (outlines on the plate, bars).
struct Shape {
  std::vector<double> x, y;
  int style = 0;
  bool filled = true;
  std::string label;  // legend entry ("" = none)
};

class SvgChart {
 public:
  SvgChart(std::string title, std::string x_label, std::string y_label)
      : title_(std::move(title)), x_label_(std::move(x_label)), y_label_(std::move(y_label)) {}
  void Add(Series s) { series_.push_back(std::move(s)); }
  void Add(RefLine r) { refs_.push_back(std::move(r)); }
  void Add(Shape s) { shapes_.push_back(std::move(s)); }
  // Fixes an axis range instead of fitting the data.
  void XRange(double lo, double hi) { x_lo_ = lo, x_hi_ = hi, x_fixed_ = true; }
  void YRange(double lo, double hi) { y_lo_ = lo, y_hi_ = hi, y_fixed_ = true; }
  // Same scale on both axes (plan views).
  void EqualAspect() { equal_ = true; }
  // The <svg> element, `width` x `height` user units, scaling to its container.
  std::string Render(int width = 560, int height = 360) const;

 private:
  std::string title_, x_label_, y_label_;
  std::vector<Series> series_;
  std::vector<RefLine> refs_;
  std::vector<Shape> shapes_;
  double x_lo_ = 0, x_hi_ = 1, y_lo_ = 0, y_hi_ = 1;
  bool x_fixed_ = false, y_fixed_ = false, equal_ = false;
};

// One number through a printf format ("%.3f"), as a string.
std::string Fmt(const char* format, double v);

}  // namespace dem::report

#endif  // DEMSVC_CLIENT_REPORT_SVG_CHART_H_
