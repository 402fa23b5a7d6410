#include "worker/analysis/sweep_stats.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace dem::analysis {
namespace {

// Relative change below which neighbouring means count as equal.
constexpr double kFlat = 0.01;

}  // namespace

std::string ClassifyTrend(const std::vector<double>& mean) {
  std::vector<double> m;
  for (double v : mean)
    if (std::isfinite(v)) m.push_back(v);
  if (m.size() < 2) return "no clear trend";
  double scale = 0;
  for (double v : m) scale = std::max(scale, std::abs(v));
  if (scale == 0) return "no clear trend";
  const double tol = kFlat * scale;
  bool up = true, down = true;
  for (size_t k = 1; k < m.size(); ++k) {
    if (m[k] < m[k - 1] - tol) up = false;
    if (m[k] > m[k - 1] + tol) down = false;
  }
  const double total = m.back() - m.front();
  const double rel = std::abs(total) / std::max(std::abs(m.front()), 1e-300);
  const auto size = [&](const std::string& d) {
    if (rel < 0.05) return d + " slightly";
    if (rel > 0.25) return d + " markedly";
    return d;
  };
  if (up && !down) return size("increases");
  if (down && !up) return size("decreases");
  if (up && down) return "no clear trend";  // flat within the tolerance
  const size_t imax = std::max_element(m.begin(), m.end()) - m.begin();
  const size_t imin = std::min_element(m.begin(), m.end()) - m.begin();
  const bool interior_max = imax > 0 && imax + 1 < m.size() &&
                            m[imax] > m.front() + tol && m[imax] > m.back() + tol;
  const bool interior_min = imin > 0 && imin + 1 < m.size() &&
                            m[imin] < m.front() - tol && m[imin] < m.back() - tol;
  if (interior_max && !interior_min) return "rises then falls";
  if (interior_min && !interior_max) return "falls then rises";
  return "no clear trend";
}

namespace {

// The replicate mean and standard deviation of every scalar any member has.
GroupStats Pool(const std::vector<const CaseScalars*>& members) {
  GroupStats g;
  g.replicates = static_cast<int>(members.size());
  std::set<std::string> names;
  for (const CaseScalars* c : members)
    for (const auto& [name, v] : c->values) names.insert(name);
  for (const std::string& name : names) {
    std::vector<double> v;
    for (const CaseScalars* c : members) {
      auto it = c->values.find(name);
      if (it != c->values.end()) v.push_back(it->second);
    }
    g.values[name] = MeanAndStd(v);
  }
  return g;
}

}  // namespace

SweepStats LabelledSweepStats(const std::vector<CaseScalars>& cases) {
  SweepStats out;
  std::vector<std::vector<const CaseScalars*>> groups;
  std::map<std::vector<std::pair<std::string, std::string>>, size_t> index;
  for (const CaseScalars& c : cases) {
    auto [it, added] = index.emplace(c.labels, groups.size());
    if (added) groups.emplace_back();
    groups[it->second].push_back(&c);
  }
  for (const std::vector<const CaseScalars*>& members : groups) {
    GroupStats g = Pool(members);
    g.labels = members.front()->labels;
    out.groups.push_back(std::move(g));
  }
  return out;
}

SweepStats ComputeSweepStats(const std::vector<CaseScalars>& cases,
                             const std::vector<std::string>& fit_scalars,
                             const std::vector<std::string>& trend_scalars) {
  SweepStats out;
  std::set<double> slopes, stones;
  for (const CaseScalars& c : cases) {
    slopes.insert(c.slope_deg);
    stones.insert(c.stone_pct);
  }
  // Replicate statistics per group.
  std::map<std::pair<double, double>, std::vector<const CaseScalars*>> by_group;
  for (const CaseScalars& c : cases) by_group[{c.slope_deg, c.stone_pct}].push_back(&c);
  std::map<std::pair<double, double>, const GroupStats*> index;
  out.groups.reserve(by_group.size());
  for (const auto& [key, members] : by_group) {
    GroupStats g = Pool(members);
    g.slope_deg = key.first;
    g.stone_pct = key.second;
    out.groups.push_back(std::move(g));
  }
  for (const GroupStats& g : out.groups) index[{g.slope_deg, g.stone_pct}] = &g;
  const auto group_mean = [&](double slope, double stone, const std::string& name) {
    auto it = index.find({slope, stone});
    if (it == index.end()) return std::nan("");
    auto v = it->second->values.find(name);
    return v == it->second->values.end() ? std::nan("") : v->second.mean;
  };

  // Quadratic fits through the group means: gamma(sigma) per slope, gamma(theta) per stone.
  for (const std::string& name : fit_scalars) {
    for (const bool along_stone : {true, false}) {
      for (double fixed : along_stone ? slopes : stones) {
        std::vector<double> x, y;
        for (double v : along_stone ? stones : slopes) {
          const double m = along_stone ? group_mean(fixed, v, name) : group_mean(v, fixed, name);
          if (std::isfinite(m)) {
            x.push_back(v);
            y.push_back(m);
          }
        }
        if (x.size() >= 3)
          out.quadratic.push_back({name, along_stone ? "stone_pct" : "slope_deg", fixed,
                                   FitPolynomial(x, y, 2)});
      }
    }
  }

  // Trends: along each variable, the group means averaged over the other variable.
  for (const std::string& name : trend_scalars) {
    for (int along_stone = 1; along_stone >= 0; --along_stone) {
      Trend t;
      t.scalar = name;
      t.against = along_stone ? "stone_pct" : "slope_deg";
      const std::set<double>& xs = along_stone ? stones : slopes;
      const std::set<double>& others = along_stone ? slopes : stones;
      for (double x : xs) {
        double sum = 0;
        int n = 0;
        for (double o : others) {
          const double m = along_stone ? group_mean(o, x, name) : group_mean(x, o, name);
          if (std::isfinite(m)) {
            sum += m;
            ++n;
          }
        }
        t.x.push_back(x);
        t.mean.push_back(n ? sum / n : std::nan(""));
      }
      t.direction = xs.size() < 2 ? "no clear trend" : ClassifyTrend(t.mean);
      out.trends.push_back(std::move(t));
    }
  }
  return out;
}

const std::vector<std::string>& PaperScalars() {
  static const std::vector<std::string> names = {
      "runout_m",          "width_m",          "max_thickness_m", "area_m2",
      "angle_pos_x_deg",   "angle_neg_x_deg",  "angle_mean_deg",  "critical_distance_m",
      "deposited_mass_kg", "divergence_time_s"};
  return names;
}

SweepStats PaperSweepStats(const std::vector<CaseScalars>& cases) {
  return ComputeSweepStats(cases, {"angle_pos_x_deg", "angle_neg_x_deg", "angle_mean_deg"},
                           {"runout_m", "width_m", "max_thickness_m", "area_m2",
                            "deposited_mass_kg", "angle_mean_deg"});
}

}  // namespace dem::analysis
