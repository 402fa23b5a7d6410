#include "worker/analysis/deposit_views.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace dem::analysis {
namespace {

std::string N(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string Tick(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-9 ? 0.0 : v);
  return buf;
}

}  // namespace

std::string DepositViewSvg(const Snapshot& snap, const ViewOptions& o, bool top) {
  // Which coordinates go right (u) and up (v), and which one is depth (towards the viewer).
  struct P {
    double u, v, depth, r;
    int group;
  };
  std::vector<P> pts;
  pts.reserve(snap.spheres.size());
  const std::vector<int> body_of = SphereBodyIndex(snap);
  for (size_t k = 0; k < snap.spheres.size(); ++k) {
    const SphereState& s = snap.spheres[k];
    if (body_of[k] < 0) continue;
    const int group = snap.bodies[body_of[k]].group;
    const Eigen::Vector3d& x = s.position;
    if (top) {
      pts.push_back({x.x(), x.y() - o.toe_y, x.z(), s.radius, group});
    } else {
      pts.push_back({x.y() - o.toe_y, x.z() - o.plate_z, x.x(), s.radius, group});
    }
  }
  // Nearest the viewer drawn last; beyond the cap only the nearest are kept.
  std::sort(pts.begin(), pts.end(), [](const P& a, const P& b) { return a.depth < b.depth; });
  if (pts.size() > o.max_spheres) pts.erase(pts.begin(), pts.end() - o.max_spheres);

  double ulo = top ? -o.plate_width / 2 : -0.5, uhi = top ? o.plate_width / 2 : 0.5;
  double vlo = top ? -0.5 : 0.0, vhi = 0.3;
  for (const P& p : pts) {
    ulo = std::min(ulo, p.u - p.r), uhi = std::max(uhi, p.u + p.r);
    vlo = std::min(vlo, p.v - p.r), vhi = std::max(vhi, p.v + p.r);
  }
  if (top) vhi = std::min(std::max(vhi, 0.5), o.plate_length);
  const double pad = 0.05 * std::max(uhi - ulo, vhi - vlo);
  ulo -= pad, uhi += pad, vlo -= pad, vhi += pad;
  const double width = 1000, left = 70, right = 20, topm = 40, bottom = 60;
  const double scale = (width - left - right) / (uhi - ulo);
  const double height = topm + bottom + scale * (vhi - vlo);
  auto X = [&](double u) { return left + (u - ulo) * scale; };
  auto Y = [&](double v) { return topm + (vhi - v) * scale; };

  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " + N(width) + " " +
                  N(height) + "\" font-family=\"sans-serif\" font-size=\"14\">";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>";
  s += "<text x=\"" + N(width / 2) + "\" y=\"22\" text-anchor=\"middle\" font-size=\"16\" "
       "font-weight=\"bold\">" + o.title + (top ? " — top view" : " — side view") + "</text>";
  // Frame, ticks every 0.25 m, the toe line.
  s += "<rect x=\"" + N(X(ulo)) + "\" y=\"" + N(Y(vhi)) + "\" width=\"" + N(scale * (uhi - ulo)) +
       "\" height=\"" + N(scale * (vhi - vlo)) + "\" fill=\"none\" stroke=\"#333\"/>";
  for (double t = std::ceil(ulo / 0.25) * 0.25; t <= uhi; t += 0.25) {
    s += "<line x1=\"" + N(X(t)) + "\" y1=\"" + N(Y(vlo)) + "\" x2=\"" + N(X(t)) + "\" y2=\"" +
         N(Y(vlo) + 5) + "\" stroke=\"#333\"/><text x=\"" + N(X(t)) + "\" y=\"" +
         N(Y(vlo) + 20) + "\" text-anchor=\"middle\">" + Tick(t) + "</text>";
  }
  for (double t = std::ceil(vlo / 0.25) * 0.25; t <= vhi; t += 0.25) {
    s += "<line x1=\"" + N(X(ulo) - 5) + "\" y1=\"" + N(Y(t)) + "\" x2=\"" + N(X(ulo)) +
         "\" y2=\"" + N(Y(t)) + "\" stroke=\"#333\"/><text x=\"" + N(X(ulo) - 8) + "\" y=\"" +
         N(Y(t) + 5) + "\" text-anchor=\"end\">" + Tick(t) + "</text>";
  }
  s += std::string("<text x=\"") + N(X((ulo + uhi) / 2)) + "\" y=\"" + N(height - 14) +
       "\" text-anchor=\"middle\">" +
       (top ? "lateral position x (m)" : "distance from the toe line y (m)") + "</text>";
  s += "<text transform=\"translate(18," + N(Y((vlo + vhi) / 2)) +
       ") rotate(-90)\" text-anchor=\"middle\">" +
       (top ? "distance from the toe line y (m)" : "height above the base plate z (m)") +
       "</text>";
  if (top) {
    s += "<line x1=\"" + N(X(ulo)) + "\" y1=\"" + N(Y(0)) + "\" x2=\"" + N(X(uhi)) + "\" y2=\"" +
         N(Y(0)) + "\" stroke=\"#777\" stroke-dasharray=\"6,4\"/>";
  } else {
    s += "<line x1=\"" + N(X(0)) + "\" y1=\"" + N(Y(vlo)) + "\" x2=\"" + N(X(0)) + "\" y2=\"" +
         N(Y(vhi)) + "\" stroke=\"#777\" stroke-dasharray=\"6,4\"/>";
  }
  // Fine: light blue with a thin dark rim; coarse: dark orange-brown.
  for (const P& p : pts) {
    const bool coarse = p.group == o.coarse_group;
    s += "<circle cx=\"" + N(X(p.u)) + "\" cy=\"" + N(Y(p.v)) + "\" r=\"" +
         N(std::max(0.6, p.r * scale)) + (coarse ? "\" fill=\"#8B3A00\"/>" : "\" fill=\"#9ED3F0\" stroke=\"#2B6E99\" stroke-width=\"0.3\"/>");
  }
  // Legend, top right beside the title.
  const double ly = 17;
  s += "<circle cx=\"" + N(width - 250) + "\" cy=\"" + N(ly) +
       "\" r=\"6\" fill=\"#9ED3F0\" stroke=\"#2B6E99\"/><text x=\"" + N(width - 238) + "\" y=\"" +
       N(ly + 5) + "\">fine</text>";
  s += "<circle cx=\"" + N(width - 170) + "\" cy=\"" + N(ly) + "\" r=\"6\" fill=\"#8B3A00\"/>"
       "<text x=\"" + N(width - 158) + "\" y=\"" + N(ly + 5) + "\">coarse (stones)</text>";
  s += "<text x=\"" + N(left + 4) + "\" y=\"" + N(Y(vhi) + 16) + "\" fill=\"#555\">toe line dashed; " +
       std::to_string(pts.size()) + " spheres drawn</text>";
  s += "</svg>\n";
  return s;
}

}  // namespace dem::analysis
