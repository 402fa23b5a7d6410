#include "client/report/report.h"

#include "model/xml.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <map>
#include <set>

#include "client/report/figures.h"
#include "client/report/svg_chart.h"

namespace dem::report {
namespace {

std::string MeanStd(const v1::GroupStats& g, const std::string& k, const char* f) {
  auto m = g.mean().find(k), s = g.std().find(k);
  if (m == g.mean().end() || !std::isfinite(m->second)) return "–";
  std::string out = Fmt(f, m->second);
  if (g.replicates() > 1 && s != g.std().end()) out += " ± " + Fmt(f, s->second);
  return out;
}

std::string Json(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

constexpr char kStyle[] = R"css(
body { font-family: sans-serif; margin: 0 auto; max-width: 1240px; padding: 16px; color: #222; }
h1 { font-size: 24px; } h2 { font-size: 19px; margin-top: 32px; border-bottom: 1px solid #999; }
h3 { font-size: 15px; margin-bottom: 4px; }
table { border-collapse: collapse; font-size: 13px; margin: 8px 0; }
th, td { border: 1px solid #bbb; padding: 3px 7px; text-align: right; }
th { background: #eee; } td.l, th.l { text-align: left; }
.grid { display: grid; grid-template-columns: repeat(2, minmax(0, 1fr)); gap: 12px; }
.grid3 { display: grid; grid-template-columns: repeat(3, minmax(0, 1fr)); gap: 8px; }
svg.chart { width: 100%; height: auto; background: #fff; }
code, pre { font-size: 12px; } pre { white-space: pre-wrap; background: #f6f6f6; padding: 6px; }
.note { color: #555; font-size: 13px; }
)css";

// Sets the page's render check: every chart must have a non-empty box.
constexpr char kRenderCheck[] = R"js(
window.addEventListener('load', function () {
  var charts = document.querySelectorAll('svg.chart'), empty = 0;
  charts.forEach(function (s) {
    var r = s.getBoundingClientRect();
    if (!(r.width > 0 && r.height > 0 && s.querySelectorAll('path,circle,rect,line').length > 0)) empty++;
  });
  var out = document.getElementById('render-check');
  out.textContent = 'charts: ' + charts.length + ', empty: ' + empty;
});
)js";

bool ParsesAsNumber(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && end != nullptr && *end == '\0' && std::isfinite(*v);
}

}  // namespace

std::string SceneSweepReportHtml(const SweepBundle& b) {
  const v1::Sweep& sw = b.sweep;
  const v1::SweepStats& st = b.stats;
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                  "<meta name=\"viewport\" content=\"width=device-width\"><title>";
  const std::string title =
      "Scene sweep " + sw.id() + (sw.spec().name().empty() ? "" : ": " + sw.spec().name());
  h += XmlEscape(title) + "</title><style>" + kStyle + "</style></head><body>";
  h += "<h1>" + XmlEscape(title) + "</h1>";
  std::vector<std::string> fields, replicate_fields;
  for (const v1::SceneVary& v : sw.spec().vary())
    (v.replicates() ? replicate_fields : fields).push_back(v.field());
  auto list = [](const std::vector<std::string>& v) {
    std::string out;
    for (const std::string& f : v) out += (out.empty() ? "" : ", ") + ("<code>" + XmlEscape(f) + "</code>");
    return out.empty() ? std::string("none") : out;
  };
  h += "<p class=\"note\">" + std::to_string(sw.total()) + " cases (" +
       std::to_string(sw.succeeded()) + " succeeded, " + std::to_string(sw.failed()) +
       " failed, " + std::to_string(sw.cancelled()) + " cancelled) of the scene <code>" +
       XmlEscape(sw.spec().base().scene().name()) + "</code>; varied: " + list(fields) +
       "; replicates over: " + list(replicate_fields) + ". From demd at " + XmlEscape(b.server) +
       ", " + XmlEscape(b.generated_at) + ". Scalars: docs/scenes-service.md.</p>";

  // Every scalar's replicate mean ± standard deviation, one column per group.
  std::set<std::string> names;
  for (const v1::GroupStats& g : st.groups())
    for (const auto& [k, v] : g.mean()) names.insert(k);
  auto group_label = [&](const v1::GroupStats& g) {
    std::string out;
    for (const std::string& f : fields) {
      auto it = g.values().find(f);
      out += (out.empty() ? "" : ", ") + f + " = " + (it == g.values().end() ? "?" : it->second);
    }
    return out.empty() ? std::string("all cases") : out;
  };
  h += "<h2>Results (replicate mean ± standard deviation)</h2><table><tr><th class=\"l\">"
       "scalar</th>";
  for (const v1::GroupStats& g : st.groups())
    h += "<th>" + XmlEscape(group_label(g)) + " (n = " + std::to_string(g.replicates()) +
         ")</th>";
  h += "</tr>";
  for (const std::string& k : names) {
    h += "<tr><td class=\"l\">" + XmlEscape(k) + "</td>";
    for (const v1::GroupStats& g : st.groups()) h += "<td>" + MeanStd(g, k, "%.4g") + "</td>";
    h += "</tr>";
  }
  h += "</table>";

  // Each scalar that differs between groups against each numeric field, one series per value
  // of the other fields, error bars the replicates' spread.
  std::string figures;
  for (const std::string& f : fields) {
    bool numeric = true;
    for (const v1::GroupStats& g : st.groups()) {
      double v;
      auto it = g.values().find(f);
      numeric &= it != g.values().end() && ParsesAsNumber(it->second, &v);
    }
    if (!numeric || st.groups_size() < 2) continue;
    for (const std::string& k : names) {
      std::set<double> means;
      for (const v1::GroupStats& g : st.groups())
        if (auto m = g.mean().find(k); m != g.mean().end()) means.insert(m->second);
      // The same in every group: nothing to plot; wall time: the machine's, not the scene's.
      if (means.size() < 2 || k == "wall_time_s") continue;
      std::map<std::string, Series> series;  // by the other fields' values
      for (const v1::GroupStats& g : st.groups()) {
        std::string others;
        for (const std::string& o : fields) {
          if (o == f) continue;
          auto it = g.values().find(o);
          others += (others.empty() ? "" : ", ") + o + " = " +
                    (it == g.values().end() ? "?" : it->second);
        }
        Series& se = series.emplace(others, Series(others.empty() ? k : others)).first->second;
        double x;
        ParsesAsNumber(g.values().at(f), &x);
        auto m = g.mean().find(k), sd = g.std().find(k);
        se.x.push_back(x);
        se.y.push_back(m == g.mean().end() ? std::nan("") : m->second);
        se.err.push_back(sd == g.std().end() || g.replicates() < 2 ? std::nan("") : sd->second);
      }
      SvgChart chart(k + " against " + f, f, k);
      for (auto& [label, se] : series) {
        // Along x in order.
        std::vector<size_t> order(se.x.size());
        for (size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::sort(order.begin(), order.end(), [&](size_t a, size_t c) { return se.x[a] < se.x[c]; });
        Series sorted(se.label);
        for (size_t i : order) {
          sorted.x.push_back(se.x[i]);
          sorted.y.push_back(se.y[i]);
          sorted.err.push_back(se.err[i]);
        }
        chart.Add(sorted);
      }
      figures += "<div>" + chart.Render() + "</div>";
    }
  }
  if (!figures.empty())
    h += "<h2>Against the varied fields</h2><p class=\"note\">Error bars: the replicates' "
         "standard deviation. Scalars equal in every group are left out.</p><div "
         "class=\"grid\">" + figures + "</div>";

  h += "<h2>Cases</h2><table><tr><th class=\"l\">case</th><th>rep.</th>";
  for (const v1::SceneVary& v : sw.spec().vary()) h += "<th class=\"l\">" + XmlEscape(v.field()) + "</th>";
  h += "<th class=\"l\">state</th><th class=\"l\">stop</th><th class=\"l\">engine</th></tr>";
  for (const CaseBundle& c : b.cases) {
    const v1::CaseResult& r = c.result;
    const v1::CaseSpec& s = r.case_().spec();
    h += "<tr><td class=\"l\">" + XmlEscape(r.case_().id()) + "</td><td>" +
         std::to_string(s.replicate()) + "</td>";
    for (const v1::SceneVary& v : sw.spec().vary()) {
      auto it = s.scene().values().find(v.field());
      h += "<td class=\"l\">" + XmlEscape(it == s.scene().values().end() ? "" : it->second) + "</td>";
    }
    h += "<td class=\"l\">" + XmlEscape(r.has_result() ? "succeeded" : r.case_().error()) +
         "</td><td class=\"l\">" + XmlEscape(r.result().stop_reason()) + "</td><td class=\"l\">" +
         XmlEscape(r.result().engine_version()) + "</td></tr>";
  }
  h += "</table>";

  const v1::SceneSpec& scene = sw.spec().base().scene();
  h += "<h2>Reproducing every number</h2><p class=\"note\">Each case is this scene with its "
       "fields set as in the table above (its files hold <code>scene.json</code> as it ran); "
       "offline: <code>dem-worker run scene.json --out DIR</code> beside the files below, one "
       "thread, gives the same numbers.</p>";
  if (scene.files_size() > 0) {
    h += "<table><tr><th class=\"l\">file</th><th>bytes</th><th class=\"l\">SHA-256</th></tr>";
    for (const v1::SceneFile& f : scene.files())
      h += "<tr><td class=\"l\">" + XmlEscape(f.path()) + "</td><td>" +
           std::to_string(f.size_bytes()) + "</td><td class=\"l\"><code>" +
           XmlEscape(f.sha256()) + "</code></td></tr>";
    h += "</table>";
  }
  h += "<pre>" + XmlEscape(scene.scene_json()) + "</pre>";
  h += "<pre id=\"render-check\">charts: not checked (scripts off)</pre><script>" +
       std::string(kRenderCheck) + "</script></body></html>\n";
  return h;
}

std::string SweepReportHtml(const SweepBundle& b) {
  if (b.sweep.spec().base().has_scene()) return SceneSweepReportHtml(b);
  const v1::Sweep& sw = b.sweep;
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                  "<meta name=\"viewport\" content=\"width=device-width\"><title>";
  const std::string title = "Sweep " + sw.id() + (sw.spec().name().empty() ? "" : ": " + sw.spec().name());
  h += XmlEscape(title) + "</title><style>" + kStyle + "</style></head><body>";
  h += "<h1>" + XmlEscape(title) + "</h1>";
  h += "<p class=\"note\">" + std::to_string(sw.total()) + " cases (" +
       std::to_string(sw.succeeded()) + " succeeded, " + std::to_string(sw.failed()) +
       " failed, " + std::to_string(sw.cancelled()) + " cancelled); slopes × stone contents × " +
       std::to_string(sw.spec().replicates()) + " replicates, preset " +
       XmlEscape(sw.spec().base().preset()) + ". From demd at " + XmlEscape(b.server) + ", " +
       XmlEscape(b.generated_at) + ". Definitions of every quantity: docs/flume.md.</p>";
  if (!sw.spec().labels().empty()) {
    h += "<p class=\"note\">labels:";
    for (const auto& [k, v] : sw.spec().labels()) h += " " + XmlEscape(k) + "=" + XmlEscape(v);
    h += "</p>";
  }

  // Deposit characteristics.
  const v1::SweepStats& st = b.stats;
  h += "<h2>Deposit characteristics (replicate mean ± standard deviation)</h2><table><tr>"
       "<th>slope θ (°)</th><th>stone σ (%)</th><th>n</th><th>runout (m)</th><th>width (m)</th>"
       "<th>max. thickness (m)</th><th>area (m²)</th><th>γ +x (°)</th><th>γ −x (°)</th>"
       "<th>L_c (m)</th><th>mass on plate (kg)</th><th>divergence (s)</th>"
       "<th>paper γ +x / −x (°)</th></tr>";
  for (const v1::GroupStats& g : st.groups()) {
    h += "<tr><td>" + Fmt("%g", g.slope_deg()) + "</td><td>" + Fmt("%g", g.stone_pct()) +
         "</td><td>" + std::to_string(g.replicates()) + "</td>";
    for (const auto& [k, f] : std::vector<std::pair<std::string, const char*>>{
             {"runout_m", "%.3f"}, {"width_m", "%.3f"}, {"max_thickness_m", "%.4f"},
             {"area_m2", "%.3f"}, {"angle_pos_x_deg", "%.1f"}, {"angle_neg_x_deg", "%.1f"},
             {"critical_distance_m", "%.2f"}, {"deposited_mass_kg", "%.1f"},
             {"divergence_time_s", "%.2f"}})
      h += "<td>" + MeanStd(g, k, f) + "</td>";
    const double pp = PaperValue("angle_pos_x_deg", g.slope_deg(), g.stone_pct());
    const double pn = PaperValue("angle_neg_x_deg", g.slope_deg(), g.stone_pct());
    h += "<td>" + (std::isfinite(pp) ? Fmt("%.2f", pp) + " / " + Fmt("%.2f", pn) : "–") +
         "</td></tr>";
  }
  h += "</table><p class=\"note\">Paper: Table 2 of Cheng, Han and Su (2020), where the case "
       "is one of its grid. In the figures below, error bars are the replicates' standard "
       "deviation and hollow markers the paper's values (its angles: the mean of Table 2's two "
       "flanks).</p>";

  h += "<h2>Against stone content and slope (the paper's Figs. 9-12)</h2><div class=\"grid\">";
  const std::vector<std::pair<std::string, std::string>> scalars = {
      {"runout_m", "runout (m)"}, {"width_m", "width (m)"},
      {"max_thickness_m", "maximum thickness (m)"}, {"area_m2", "plan area (m²)"}};
  for (const auto& [k, label] : scalars) h += "<div>" + ScalarFigure(st, k, label, true) + "</div>";
  for (const auto& [k, label] : scalars) h += "<div>" + ScalarFigure(st, k, label, false) + "</div>";
  h += "</div>";

  h += "<h2>Static accumulation angle (Table 2, eqs. 19-21)</h2><div class=\"grid\"><div>" +
       AngleFitFigure(st) + "</div><div>" +
       ScalarFigure(st, "angle_mean_deg", "mean static angle γ (°)", false) + "</div><div>" +
       ScalarFigure(st, "angle_pos_x_deg", "static angle γ, +x flank (°)", true) +
       "</div><div>" +
       ScalarFigure(st, "angle_neg_x_deg", "static angle γ, −x flank (°)", true) +
       "</div></div>";
  h += "<table><tr><th class=\"l\">angle</th><th class=\"l\">against</th><th>at</th><th>c0</th>"
       "<th>c1</th><th>c2</th><th>R²</th></tr>";
  for (const v1::QuadraticFit& q : st.quadratic()) {
    if (q.coefficients_size() < 3) continue;
    h += "<tr><td class=\"l\">" + XmlEscape(q.scalar()) + "</td><td class=\"l\">" +
         XmlEscape(q.against()) + "</td><td>" + Fmt("%g", q.fixed()) + "</td><td>" +
         Fmt("%.4g", q.coefficients(0)) + "</td><td>" + Fmt("%.4g", q.coefficients(1)) +
         "</td><td>" + Fmt("%.4g", q.coefficients(2)) + "</td><td>" + Fmt("%.3f", q.r2()) +
         "</td></tr>";
  }
  h += "</table>";

  h += "<h2>Trends (the paper's Table 4)</h2><table><tr><th class=\"l\">quantity</th>"
       "<th class=\"l\">as it grows</th><th class=\"l\">means along it</th>"
       "<th class=\"l\">trend</th></tr>";
  for (const v1::TrendRow& t : st.trends()) {
    std::string means;
    for (int i = 0; i < t.mean_size(); ++i)
      means += (i ? ", " : "") + Fmt("%.3g", t.mean(i)) + Fmt(" (%g)", t.x(i));
    h += "<tr><td class=\"l\">" + XmlEscape(t.scalar()) + "</td><td class=\"l\">" +
         XmlEscape(t.against()) + "</td><td class=\"l\">" + means + "</td><td class=\"l\">" +
         XmlEscape(t.direction()) + "</td></tr>";
  }
  h += "</table>";

  // Plan views, one per slope: every deposit (all replicates) of that slope.
  std::map<double, std::vector<const v1::CaseResult*>> by_slope;
  for (const CaseBundle& c : b.cases)
    if (c.result.has_result()) by_slope[c.result.case_().spec().slope_deg()].push_back(&c.result);
  h += "<h2>Deposit outlines on the base plate (plan view, Fig. 15)</h2><div class=\"grid\">";
  for (const auto& [slope, cases] : by_slope)
    h += "<div>" + OutlineFigure(cases, Fmt("Outlines at θ = %g°", slope)) + "</div>";
  h += "</div>";

  h += "<h2>Each case (replicate 0): mass arrival, energy, contact forces, bands, force PDFs "
       "(Figs. 16-25)</h2>";
  for (const CaseBundle& c : b.cases) {
    const v1::CaseResult& r = c.result;
    if (!r.has_result() || r.case_().spec().replicate() != 0) continue;
    h += "<h3>" + XmlEscape(r.case_().id()) + Fmt(": θ = %g°", r.case_().spec().slope_deg()) +
         Fmt(", σ = %g %%", r.case_().spec().stone_pct()) + "</h3><div class=\"grid3\">";
    h += "<div>" + MassFigure(r) + "</div><div>" + BandsFigure(r) + "</div><div>" +
         EnergyFigure(r) + "</div><div>" + ContactForceFigure(r) + "</div>";
    for (const auto& [pair, name] : std::vector<std::pair<const char*, const char*>>{
             {"ff", "fine-fine"}, {"cc", "coarse-coarse"}, {"fc", "fine-coarse"}}) {
      const std::string fig =
          ForcePdfFigure(c.force_pdf_csv, pair, std::string("Normal-force PDFs, ") + name);
      if (!fig.empty()) h += "<div>" + fig + "</div>";
    }
    h += "</div>";
  }

  h += "<h2>Reproducing every number</h2><table><tr><th class=\"l\">case</th><th>slope</th>"
       "<th>stone</th><th>rep.</th><th class=\"l\">preset</th><th>packing seed</th>"
       "<th class=\"l\">state</th><th class=\"l\">engine</th><th class=\"l\">specification</th>"
       "</tr>";
  std::set<std::string> versions;
  for (const CaseBundle& c : b.cases) {
    const v1::CaseResult& r = c.result;
    const v1::CaseSpec& s = r.case_().spec();
    versions.insert(r.result().engine_version());
    h += "<tr><td class=\"l\">" + XmlEscape(r.case_().id()) + "</td><td>" + Fmt("%g", s.slope_deg()) +
         "</td><td>" + Fmt("%g", s.stone_pct()) + "</td><td>" + std::to_string(s.replicate()) +
         "</td><td class=\"l\">" + XmlEscape(s.preset()) + "</td><td>" +
         (r.has_result() ? std::to_string(r.result().packing_seed()) : "–") +
         "</td><td class=\"l\">" + XmlEscape(r.case_().error().empty() ? "" : r.case_().error()) +
         (r.has_result() ? "succeeded" : "") + "</td><td class=\"l\">" +
         XmlEscape(r.result().engine_version()) + "</td><td class=\"l\"><code>" +
         XmlEscape(Json(s)) + "</code></td></tr>";
  }
  h += "</table>";
  if (!b.cases.empty() && b.cases.front().result.has_result()) {
    h += "<p class=\"note\">Effective parameters of " + XmlEscape(b.cases.front().result.case_().id()) +
         " (preset with overrides; every case lists its own in result.json):</p><pre>";
    for (const auto& [k, v] : b.cases.front().result.result().params())
      h += XmlEscape(k) + " = " + Fmt("%g", v) + "\n";
    h += "</pre>";
  }
  h += "<p class=\"note\">Offline: <code>dem-worker run CASE.json --out DIR</code> with the "
       "specification above reproduces a case (same seed and thread count give the same "
       "numbers).</p>";
  h += "<pre id=\"render-check\">charts: not checked (scripts off)</pre><script>" +
       std::string(kRenderCheck) + "</script></body></html>\n";
  return h;
}

}  // namespace dem::report
