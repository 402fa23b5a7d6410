#include "client/report/figures.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "client/report/paper.h"
#include "client/report/svg_chart.h"

namespace dem::report {
namespace {

std::string CaseTitle(const v1::CaseResult& c) {
  return Fmt("%g°", c.case_().spec().slope_deg()) + Fmt(", %g %% stone", c.case_().spec().stone_pct()) +
         " (" + c.case_().id() + ")";
}

double Param(const v1::CaseResult& c, const char* name, double fallback) {
  auto it = c.result().params().find(name);
  return it == c.result().params().end() ? fallback : it->second;
}

}  // namespace

std::string MassFigure(const v1::CaseResult& c) {
  SvgChart ch("Mass on the base plate, " + CaseTitle(c), "time after the gate opened t (s)",
              "cumulative mass (kg)");
  Series fine{"fine"}, coarse{"coarse"};
  fine.markers = coarse.markers = false;
  for (const v1::SeriesRow& r : c.result().series()) {
    fine.x.push_back(r.time_s());
    fine.y.push_back(r.arrived_fine_kg());
    coarse.x.push_back(r.time_s());
    coarse.y.push_back(r.arrived_coarse_kg());
  }
  ch.Add(fine);
  ch.Add(coarse);
  if (std::isfinite(c.result().divergence_time_s()))
    ch.Add(RefLine{true, c.result().divergence_time_s(),
                   Fmt("divergence %.2f s", c.result().divergence_time_s())});
  return ch.Render();
}

std::string EnergyFigure(const v1::CaseResult& c) {
  SvgChart ch("Mean kinetic energy per particle, " + CaseTitle(c),
              "time after the gate opened t (s)", "kinetic energy per particle (mJ)");
  Series s[4] = {{"fine, translational"}, {"fine, rotational"}, {"coarse, translational"},
                 {"coarse, rotational"}};
  for (Series& x : s) x.markers = false;
  for (const v1::SeriesRow& r : c.result().series()) {
    const double v[4] = {r.ke_trans_fine_j(), r.ke_rot_fine_j(), r.ke_trans_coarse_j(),
                         r.ke_rot_coarse_j()};
    for (int k = 0; k < 4; ++k) {
      s[k].x.push_back(r.time_s());
      s[k].y.push_back(1e3 * v[k]);
    }
  }
  for (Series& x : s) ch.Add(x);
  return ch.Render();
}

std::string ContactForceFigure(const v1::CaseResult& c) {
  SvgChart ch("Mean normal contact force, " + CaseTitle(c), "time after the gate opened t (s)",
              "mean |F_n| per contact (N)");
  std::map<std::string, Series> by_pair;
  const std::map<std::string, std::string> names = {
      {"ff", "fine-fine"}, {"cc", "coarse-coarse"}, {"fc", "fine-coarse"}};
  for (const v1::SeriesRow& r : c.result().series()) {
    for (const v1::PairForces& p : r.pairs()) {
      Series& s = by_pair[p.pair()];
      s.label = names.count(p.pair()) ? names.at(p.pair()) : p.pair();
      s.markers = false;
      s.x.push_back(r.time_s());
      s.y.push_back(p.contacts() > 0 ? std::sqrt(p.fn_x_n() * p.fn_x_n() + p.fn_y_n() * p.fn_y_n() +
                                                 p.fn_z_n() * p.fn_z_n())
                                     : std::nan(""));
    }
  }
  for (const char* k : {"ff", "cc", "fc"})
    if (by_pair.count(k)) ch.Add(by_pair[k]);
  return ch.Render();
}

std::string BandsFigure(const v1::CaseResult& c) {
  SvgChart ch("Deposit volume per band, " + CaseTitle(c), "distance from the toe line y (m)",
              "volume (litres)");
  Series fine{"fine"}, coarse{"coarse"};
  for (const v1::Band& b : c.result().bands()) {
    const double mid = 0.5 * (b.from_m() + b.to_m());
    fine.x.push_back(mid);
    fine.y.push_back(1e3 * b.fine_volume_m3());
    coarse.x.push_back(mid);
    coarse.y.push_back(1e3 * b.coarse_volume_m3());
  }
  ch.Add(fine);
  ch.Add(coarse);
  if (std::isfinite(c.result().critical_distance_m()))
    ch.Add(RefLine{true, c.result().critical_distance_m(),
                   Fmt("L_c = %.2f m", c.result().critical_distance_m())});
  return ch.Render();
}

std::string OutlineFigure(const std::vector<const v1::CaseResult*>& cases,
                          const std::string& title) {
  SvgChart ch(title, "lateral position x (m)", "distance from the toe line y (m)");
  ch.EqualAspect();
  double plate_w = 2.0, plate_l = 3.0, chute_w = 0.35, chute_l = 1.8, slope = 45;
  if (!cases.empty()) {
    plate_w = Param(*cases[0], "plate_width_m", plate_w);
    plate_l = Param(*cases[0], "plate_length_m", plate_l);
    chute_w = Param(*cases[0], "chute_width_m", chute_w);
    chute_l = Param(*cases[0], "chute_length_m", chute_l);
    slope = cases[0]->case_().spec().slope_deg();
  }
  // The chute in plan: its length foreshortened by cos(slope), upslope of the toe line.
  const double chute_y = -chute_l * std::cos(slope * M_PI / 180);
  ch.Add(Shape{{-plate_w / 2, plate_w / 2, plate_w / 2, -plate_w / 2},
               {0, 0, plate_l, plate_l}, 6, false, "base plate"});
  ch.Add(Shape{{-chute_w / 2, chute_w / 2, chute_w / 2, -chute_w / 2},
               {chute_y, chute_y, 0, 0}, 6, true, ""});
  ch.Add(RefLine{false, 0, "toe line"});
  // One style per stone content; its replicates share it (the legend names it once).
  double max_y = 0.5;
  std::map<double, int> style_of;
  for (const v1::CaseResult* c : cases) {
    const double stone = c->case_().spec().stone_pct();
    const bool first = style_of.count(stone) == 0;
    if (first) style_of.emplace(stone, static_cast<int>(style_of.size()));
    Shape s;
    for (const v1::Point2& p : c->result().outline()) {
      s.x.push_back(p.x_m());
      s.y.push_back(p.y_m());
      max_y = std::max(max_y, p.y_m());
    }
    s.style = style_of[stone];
    if (first) s.label = Fmt("%g %% stone", stone);
    ch.Add(s);
  }
  ch.XRange(-plate_w / 2 - 0.05, plate_w / 2 + 0.05);
  ch.YRange(chute_y - 0.05, std::min(plate_l, max_y + 0.2));
  return ch.Render(560, 520);
}

std::string ForcePdfFigure(const std::string& csv, const std::string& pair,
                           const std::string& title) {
  SvgChart ch(title, "normal force component |F_n,i| (N)", "probability density (1/N)");
  std::map<std::string, Series> by_component;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header: pair,component,bin_center_N,density_per_N,samples
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string p, comp, center, density;
    if (!std::getline(row, p, ',') || !std::getline(row, comp, ',') ||
        !std::getline(row, center, ',') || !std::getline(row, density, ','))
      continue;
    if (p != pair) continue;
    Series& s = by_component[comp];
    s.label = "|F_n," + comp + "|";
    s.markers = false;
    s.x.push_back(std::atof(center.c_str()));
    s.y.push_back(std::atof(density.c_str()));
  }
  if (by_component.empty()) return "";
  for (const char* c : {"x", "y", "z"})
    if (by_component.count(c)) ch.Add(by_component[c]);
  return ch.Render();
}

double PaperValue(const std::string& scalar, double slope_deg, double stone_pct) {
  const PaperAngle* a = FindPaperAngle(slope_deg, stone_pct);
  if (a == nullptr) return std::nan("");
  if (scalar == "angle_pos_x_deg") return a->pos_x_deg;
  if (scalar == "angle_neg_x_deg") return a->neg_x_deg;
  if (scalar == "angle_mean_deg") return a->mean_deg();
  return std::nan("");
}

namespace {

// The replicates' spread of a group's scalar: its sample standard deviation (none for one).
double Spread(const v1::GroupStats& g, const std::string& scalar) {
  auto it = g.std().find(scalar);
  return g.replicates() > 1 && it != g.std().end() ? it->second : std::nan("");
}

// The paper's values of `scalar` along one line of the grid (`fixed` the other variable's
// value), as hollow markers in `style`; an empty series when the paper gives none.
Series PaperSeries(const std::string& scalar, double fixed, bool against_stone, int style) {
  Series p;
  p.line = false;
  p.open = true;
  p.style = style;
  for (const PaperAngle& a : PaperTable2()) {
    if ((against_stone ? a.slope_deg : a.stone_pct) != fixed) continue;
    const double v = PaperValue(scalar, a.slope_deg, a.stone_pct);
    if (!std::isfinite(v)) continue;
    p.x.push_back(against_stone ? a.stone_pct : a.slope_deg);
    p.y.push_back(v);
  }
  if (!p.x.empty())
    p.label = (against_stone ? Fmt("paper θ = %g°", fixed) : Fmt("paper σ = %g %%", fixed)) +
              " (Table 2)";
  return p;
}

}  // namespace

std::string ScalarFigure(const v1::SweepStats& st, const std::string& scalar,
                         const std::string& label, bool against_stone) {
  SvgChart ch(label + (against_stone ? " against stone content" : " against slope"),
              against_stone ? "stone content σ (%)" : "slope θ (°)", label);
  std::map<double, Series> by_other;
  for (const v1::GroupStats& g : st.groups()) {
    const double other = against_stone ? g.slope_deg() : g.stone_pct();
    Series& s = by_other[other];
    s.label = against_stone ? Fmt("θ = %g°", other) : Fmt("σ = %g %%", other);
    s.x.push_back(against_stone ? g.stone_pct() : g.slope_deg());
    auto it = g.mean().find(scalar);
    s.y.push_back(it == g.mean().end() ? std::nan("") : it->second);
    s.err.push_back(Spread(g, scalar));
  }
  int style = 0;
  for (auto& [other, s] : by_other) {
    s.style = style;
    ch.Add(s);
    if (Series p = PaperSeries(scalar, other, against_stone, style); !p.x.empty()) ch.Add(p);
    ++style;
  }
  return ch.Render();
}

std::string AngleFitFigure(const v1::SweepStats& st) {
  SvgChart ch("Static accumulation angle and its quadratic fits (eqs. 20)",
              "stone content σ (%)", "mean static accumulation angle γ (°)");
  std::map<double, Series> points;
  for (const v1::GroupStats& g : st.groups()) {
    Series& s = points[g.slope_deg()];
    s.line = false;
    s.x.push_back(g.stone_pct());
    auto it = g.mean().find("angle_mean_deg");
    s.y.push_back(it == g.mean().end() ? std::nan("") : it->second);
    s.err.push_back(Spread(g, "angle_mean_deg"));
  }
  int k = 0;
  for (auto& [slope, s] : points) {
    s.style = k;
    s.label = Fmt("θ = %g°", slope);
    for (const v1::QuadraticFit& q : st.quadratic()) {
      if (q.scalar() != "angle_mean_deg" || q.against() != "stone_pct" || q.fixed() != slope ||
          q.coefficients_size() < 3)
        continue;
      Series fit;
      fit.style = k;
      fit.markers = false;
      fit.label = Fmt("fit θ = %g°", slope) + Fmt(", R² = %.3f", q.r2());
      const double lo = *std::min_element(s.x.begin(), s.x.end());
      const double hi = *std::max_element(s.x.begin(), s.x.end());
      for (int i = 0; i <= 40; ++i) {
        const double x = lo + (hi - lo) * i / 40.0;
        fit.x.push_back(x);
        fit.y.push_back(q.coefficients(0) + q.coefficients(1) * x + q.coefficients(2) * x * x);
      }
      ch.Add(fit);
    }
    ch.Add(s);
    if (Series p = PaperSeries("angle_mean_deg", slope, true, k); !p.x.empty()) ch.Add(p);
    ++k;
  }
  return ch.Render();
}

}  // namespace dem::report
