#include "client/report/svg_chart.h"

#include "model/xml.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace dem::report {
namespace {

// Okabe-Ito colours (colour-blind safe) with distinct dashes and markers for greyscale.
struct Style {
  const char* colour;
  const char* dash;   // stroke-dasharray
  int marker;         // 0 circle, 1 square, 2 triangle, 3 diamond, 4 cross
};
constexpr Style kStyles[] = {
    {"#0072B2", "", 0},   {"#D55E00", "6,3", 1},     {"#009E73", "2,2", 2},
    {"#CC79A7", "8,3,2,3", 3}, {"#E69F00", "10,4", 4}, {"#56B4E9", "4,2,1,2", 0},
    {"#000000", "1,3", 1},
};
constexpr int kNumStyles = sizeof kStyles / sizeof kStyles[0];

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// Ticks at 1, 2 or 5 times a power of ten, about `n` of them.
std::vector<double> Ticks(double lo, double hi, int n) {
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / n;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

std::string TickLabel(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A marker; `open` draws it hollow (white inside, its colour around; the diamond always is).
std::string Marker(int shape, double x, double y, const char* colour, bool open = false) {
  const std::string c = colour;
  const std::string paint = open ? "fill=\"white\" stroke=\"" + c + "\" stroke-width=\"1.5\""
                                 : "fill=\"" + c + "\"";
  switch (shape) {
    case 1:
      return "<rect x=\"" + Num(x - 3.5) + "\" y=\"" + Num(y - 3.5) +
             "\" width=\"7\" height=\"7\" " + paint + "/>";
    case 2:
      return "<path d=\"M" + Num(x) + "," + Num(y - 4.5) + " L" + Num(x + 4) + "," +
             Num(y + 3) + " L" + Num(x - 4) + "," + Num(y + 3) + "Z\" " + paint + "/>";
    case 3:
      return "<path d=\"M" + Num(x) + "," + Num(y - 4.5) + " L" + Num(x + 4.5) + "," + Num(y) +
             " L" + Num(x) + "," + Num(y + 4.5) + " L" + Num(x - 4.5) + "," + Num(y) +
             "Z\" fill=\"white\" stroke=\"" + c + "\" stroke-width=\"1.5\"/>";
    case 4:
      return "<path d=\"M" + Num(x - 4) + "," + Num(y - 4) + " L" + Num(x + 4) + "," +
             Num(y + 4) + " M" + Num(x - 4) + "," + Num(y + 4) + " L" + Num(x + 4) + "," +
             Num(y - 4) + "\" stroke=\"" + c + "\" stroke-width=\"2\"/>";
    default:
      return "<circle cx=\"" + Num(x) + "\" cy=\"" + Num(y) + "\" r=\"3.5\" " + paint + "/>";
  }
}

}  // namespace

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string SvgChart::Render(int width, int height) const {
  // Data ranges.
  double xlo = x_lo_, xhi = x_hi_, ylo = y_lo_, yhi = y_hi_;
  if (!x_fixed_ || !y_fixed_) {
    double ax = std::numeric_limits<double>::infinity(), bx = -ax, ay = ax, by = -ax;
    auto take = [&](double x, double y) {
      if (!std::isfinite(x) || !std::isfinite(y)) return;
      ax = std::min(ax, x), bx = std::max(bx, x), ay = std::min(ay, y), by = std::max(by, y);
    };
    for (const Series& s : series_)
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        take(s.x[i], s.y[i]);
        if (i < s.err.size() && s.err[i] > 0) {
          take(s.x[i], s.y[i] - s.err[i]);
          take(s.x[i], s.y[i] + s.err[i]);
        }
      }
    for (const Shape& s : shapes_)
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) take(s.x[i], s.y[i]);
    if (!std::isfinite(ax)) ax = 0, bx = 1, ay = 0, by = 1;
    if (bx - ax < 1e-12) ax -= 0.5, bx += 0.5;
    if (by - ay < 1e-12) ay -= 0.5, by += 0.5;
    const double px = 0.04 * (bx - ax), py = 0.06 * (by - ay);
    if (!x_fixed_) xlo = ax - px, xhi = bx + px;
    if (!y_fixed_) ylo = ay - py, yhi = by + py;
  }
  // The legend below the plot, in rows: the plot gives up what more than one row needs.
  struct Entry {
    std::string label;
    int style;
    bool line = true, open = false;
    double w = 0;  // width in user units
  };
  std::vector<Entry> legend;
  for (const Shape& s : shapes_)
    if (!s.label.empty()) legend.push_back({s.label, s.style});
  for (size_t k = 0; k < series_.size(); ++k)
    if (!series_[k].label.empty())
      legend.push_back({series_[k].label,
                        series_[k].style >= 0 ? series_[k].style : static_cast<int>(k),
                        series_[k].line, series_[k].open});
  const double left = 70, right = 20, top = 34;
  int rows = legend.empty() ? 0 : 1;
  for (double lx = left; Entry& e : legend) {
    e.w = 34 + 7.0 * e.label.size();
    if (lx + e.w > width - right && lx > left) lx = left, ++rows;
    lx += e.w;
  }
  const double bottom = 78 + 16.0 * std::max(0, rows - 1);
  double pw = width - left - right, ph = std::max(40.0, height - top - bottom);
  if (equal_) {
    const double sx = pw / (xhi - xlo), sy = ph / (yhi - ylo);
    if (sx > sy) {
      const double extra = (pw / sy - (xhi - xlo)) / 2;
      xlo -= extra, xhi += extra;
    } else {
      const double extra = (ph / sx - (yhi - ylo)) / 2;
      ylo -= extra, yhi += extra;
    }
  }
  auto X = [&](double x) { return left + (x - xlo) / (xhi - xlo) * pw; };
  auto Y = [&](double y) { return top + ph - (y - ylo) / (yhi - ylo) * ph; };

  std::string o = "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"chart\" viewBox=\"0 0 " +
                  std::to_string(width) + " " + std::to_string(height) +
                  "\" font-family=\"sans-serif\" font-size=\"12\" role=\"img\"><title>" +
                  XmlEscape(title_) + "</title>";
  o += "<text x=\"" + Num(width / 2.0) + "\" y=\"18\" text-anchor=\"middle\" font-size=\"14\" "
       "font-weight=\"bold\">" + XmlEscape(title_) + "</text>";
  // Grid and ticks.
  for (double t : Ticks(xlo, xhi, 6)) {
    o += "<line x1=\"" + Num(X(t)) + "\" y1=\"" + Num(top) + "\" x2=\"" + Num(X(t)) + "\" y2=\"" +
         Num(top + ph) + "\" stroke=\"#ddd\"/>";
    o += "<text x=\"" + Num(X(t)) + "\" y=\"" + Num(top + ph + 16) +
         "\" text-anchor=\"middle\">" + TickLabel(t) + "</text>";
  }
  for (double t : Ticks(ylo, yhi, 5)) {
    o += "<line x1=\"" + Num(left) + "\" y1=\"" + Num(Y(t)) + "\" x2=\"" + Num(left + pw) +
         "\" y2=\"" + Num(Y(t)) + "\" stroke=\"#ddd\"/>";
    o += "<text x=\"" + Num(left - 6) + "\" y=\"" + Num(Y(t) + 4) + "\" text-anchor=\"end\">" +
         TickLabel(t) + "</text>";
  }
  o += "<rect x=\"" + Num(left) + "\" y=\"" + Num(top) + "\" width=\"" + Num(pw) +
       "\" height=\"" + Num(ph) + "\" fill=\"none\" stroke=\"#333\"/>";
  o += "<text x=\"" + Num(left + pw / 2) + "\" y=\"" + Num(top + ph + 36) +
       "\" text-anchor=\"middle\">" + XmlEscape(x_label_) + "</text>";
  o += "<text transform=\"translate(16," + Num(top + ph / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">" + XmlEscape(y_label_) + "</text>";
  o += "<svg x=\"" + Num(left) + "\" y=\"" + Num(top) + "\" width=\"" + Num(pw) + "\" height=\"" +
       Num(ph) + "\" viewBox=\"" + Num(left) + " " + Num(top) + " " + Num(pw) + " " + Num(ph) +
       "\" overflow=\"hidden\">";
  for (const Shape& s : shapes_) {
    const Style& st = kStyles[s.style % kNumStyles];
    std::string d;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      d += (i ? " L" : "M") + Num(X(s.x[i])) + "," + Num(Y(s.y[i]));
    if (d.empty()) continue;
    o += "<path d=\"" + d + (s.filled ? "Z" : "") + "\" fill=\"" +
         (s.filled ? std::string(st.colour) : "none") + "\" fill-opacity=\"0.35\" stroke=\"" +
         st.colour + "\" stroke-width=\"1.5\" stroke-dasharray=\"" + st.dash + "\"/>";
  }
  for (size_t k = 0; k < series_.size(); ++k) {
    const Series& s = series_[k];
    const int style = s.style >= 0 ? s.style : static_cast<int>(k);
    const Style& st = kStyles[style % kNumStyles];
    std::string d;
    bool pen = false;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen = false;
        continue;
      }
      d += (pen ? " L" : " M") + Num(X(s.x[i])) + "," + Num(Y(s.y[i]));
      pen = true;
    }
    if (s.line && !d.empty())
      o += "<path d=\"" + d + "\" fill=\"none\" stroke=\"" + st.colour +
           "\" stroke-width=\"2\" stroke-dasharray=\"" + st.dash + "\"/>";
    for (size_t i = 0; i < s.x.size() && i < s.y.size() && i < s.err.size(); ++i) {
      const double e = s.err[i];
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !(e > 0) || !std::isfinite(e))
        continue;
      const double px = X(s.x[i]), lo = Y(s.y[i] - e), hi = Y(s.y[i] + e);
      o += "<path class=\"errbar\" d=\"M" + Num(px) + "," + Num(lo) + " L" + Num(px) + "," +
           Num(hi) + " M" + Num(px - 4) + "," + Num(lo) + " L" + Num(px + 4) + "," + Num(lo) +
           " M" + Num(px - 4) + "," + Num(hi) + " L" + Num(px + 4) + "," + Num(hi) +
           "\" stroke=\"" + st.colour + "\" stroke-width=\"1.2\" fill=\"none\"/>";
    }
    if (s.markers) {
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
          o += Marker(st.marker, X(s.x[i]), Y(s.y[i]), st.colour, s.open);
    }
  }
  for (const RefLine& r : refs_) {
    if (!std::isfinite(r.at)) continue;
    if (r.vertical) {
      o += "<line x1=\"" + Num(X(r.at)) + "\" y1=\"" + Num(top) + "\" x2=\"" + Num(X(r.at)) +
           "\" y2=\"" + Num(top + ph) + "\" stroke=\"#555\" stroke-dasharray=\"4,3\"/>";
      o += "<text x=\"" + Num(X(r.at) + 4) + "\" y=\"" + Num(top + 14) + "\">" +
           XmlEscape(r.label) + "</text>";
    } else {
      o += "<line x1=\"" + Num(left) + "\" y1=\"" + Num(Y(r.at)) + "\" x2=\"" + Num(left + pw) +
           "\" y2=\"" + Num(Y(r.at)) + "\" stroke=\"#555\" stroke-dasharray=\"4,3\"/>";
      o += "<text x=\"" + Num(left + 4) + "\" y=\"" + Num(Y(r.at) - 4) + "\">" +
           XmlEscape(r.label) + "</text>";
    }
  }
  o += "</svg>";
  // Legend below the plot, in rows.
  double lx = left, ly = top + ph + 56;
  for (const Entry& e : legend) {
    const Style& st = kStyles[e.style % kNumStyles];
    const double w = e.w;
    if (lx + w > width - right && lx > left) lx = left, ly += 16;
    if (e.line)
      o += "<line x1=\"" + Num(lx) + "\" y1=\"" + Num(ly - 4) + "\" x2=\"" + Num(lx + 22) +
           "\" y2=\"" + Num(ly - 4) + "\" stroke=\"" + st.colour +
           "\" stroke-width=\"2\" stroke-dasharray=\"" + st.dash + "\"/>";
    o += Marker(st.marker, lx + 11, ly - 4, st.colour, e.open);
    o += "<text x=\"" + Num(lx + 27) + "\" y=\"" + Num(ly) + "\">" + XmlEscape(e.label) +
         "</text>";
    lx += w;
  }
  o += "</svg>";
  return o;
}

}  // namespace dem::report
