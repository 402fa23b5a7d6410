#include "worker/scenario/sweep_report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "worker/scene/json.h"
#include "worker/scene/json_reader.h"

namespace dem::scenario {

Result<analysis::CaseScalars> LoadCaseScalars(const std::string& path) {
  Result<std::string> text = scene::ReadTextFile(path, "result file");
  if (!text.ok()) return text.status();
  Result<scene::Json> json = scene::ParseJson(*text, path);
  if (!json.ok()) return json.status();
  const scene::Json* c = json->Find("case");
  if (c == nullptr || !c->is_object() || c->Find("slope_deg") == nullptr ||
      c->Find("stone_pct") == nullptr)
    return Status::InvalidArgument(path + ": not a case result (no case.slope_deg/stone_pct)");
  analysis::CaseScalars s;
  s.slope_deg = c->Find("slope_deg")->number();
  s.stone_pct = c->Find("stone_pct")->number();
  if (const scene::Json* r = c->Find("replicate")) s.replicate = static_cast<int>(r->number());
  for (const auto& [key, value] : json->members()) {
    if (value.is_number()) s.values[key] = value.number();
    if (value.is_null()) s.values[key] = std::nan("");
  }
  return s;
}

std::string FormatSweepStats(const analysis::SweepStats& s) {
  std::string out;
  char buf[256];
  out += "slope_deg stone_pct n";
  for (const std::string& k : analysis::PaperScalars()) out.append(" | ").append(k);
  out += "\n";
  for (const analysis::GroupStats& g : s.groups) {
    std::snprintf(buf, sizeof buf, "%9g %9g %d", g.slope_deg, g.stone_pct, g.replicates);
    out += buf;
    for (const std::string& k : analysis::PaperScalars()) {
      auto it = g.values.find(k);
      if (it == g.values.end() || !std::isfinite(it->second.mean)) {
        out += " | -";
        continue;
      }
      std::snprintf(buf, sizeof buf, " | %.4g", it->second.mean);
      out += buf;
      if (g.replicates > 1) {
        std::snprintf(buf, sizeof buf, " +- %.2g", it->second.std);
        out += buf;
      }
    }
    out += "\n";
  }
  out += "\nquadratic fits (eqs. 20-21): scalar = c2 x^2 + c1 x + c0\n";
  for (const analysis::QuadraticTrend& q : s.quadratic) {
    if (!q.fit.ok) continue;
    std::snprintf(buf, sizeof buf, "  %s vs %s at %s = %g: %.4g x^2 %+.4g x %+.4g, R^2 = %.4f\n",
                  q.scalar.c_str(), q.against.c_str(),
                  q.against == "stone_pct" ? "slope_deg" : "stone_pct", q.fixed, q.fit.coeffs[2],
                  q.fit.coeffs[1], q.fit.coeffs[0], q.fit.r2);
    out += buf;
  }
  out += "\ntrends (Table 4: as the variable grows, the other averaged out)\n";
  for (const analysis::Trend& t : s.trends) {
    std::snprintf(buf, sizeof buf, "  %-18s vs %-9s: %s (", t.scalar.c_str(), t.against.c_str(),
                  t.direction.c_str());
    out += buf;
    for (size_t k = 0; k < t.x.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%s%g: %.4g", k ? ", " : "", t.x[k], t.mean[k]);
      out += buf;
    }
    out += ")\n";
  }
  return out;
}

}  // namespace dem::scenario
