// Statistics of a sweep (slopes x stone contents x replicates), DESIGN §4: replicate mean and
// standard deviation of every scalar, the quadratic fits gamma(sigma) per slope and
// gamma(theta) per stone content with R^2 (the paper's eqs. 20-21), and the trend table in the
// form of its Table 4.
#ifndef DEMSVC_WORKER_ANALYSIS_SWEEP_STATS_H_
#define DEMSVC_WORKER_ANALYSIS_SWEEP_STATS_H_

#include <map>
#include <string>
#include <vector>

#include "worker/analysis/fit.h"

namespace dem::analysis {

// One finished case: its coordinates in the sweep and its scalars (result.json names).
struct CaseScalars {
  double slope_deg = 0;
  double stone_pct = 0;
  int replicate = 0;
  std::map<std::string, double> values;
  // A scene sweep's case: the values of its varied fields that are not replicates (field,
  // value), which name its group.
  std::vector<std::pair<std::string, std::string>> labels;
};

// Replicate statistics of one (slope, stone content) group, or of one scene sweep's labels.
struct GroupStats {
  double slope_deg = 0, stone_pct = 0;
  int replicates = 0;
  std::map<std::string, MeanStd> values;
  std::vector<std::pair<std::string, std::string>> labels;
};

struct QuadraticTrend {
  std::string scalar;   // e.g. "angle_mean_deg"
  std::string against;  // "stone_pct" or "slope_deg"
  double fixed = 0;     // the other variable's value
  PolyFit fit;          // c0 + c1 x + c2 x^2 through the group means
};

// Direction of a scalar as one variable grows (the other averaged out), in Table 4's words:
// "increases", "decreases" (with "slightly" below 5 % and "markedly" above 25 % total change
// relative to the first value), "rises then falls", "falls then rises", "no clear trend".
struct Trend {
  std::string scalar, against;
  std::vector<double> x, mean;  // the averaged means along the variable
  std::string direction;
};

struct SweepStats {
  std::vector<GroupStats> groups;  // ordered by slope, then stone content
  std::vector<QuadraticTrend> quadratic;
  std::vector<Trend> trends;
};

// `fit_scalars`: the scalars that get quadratic fits (the paper fits the static angle);
// `trend_scalars`: the rows of the trend table.
SweepStats ComputeSweepStats(const std::vector<CaseScalars>& cases,
                             const std::vector<std::string>& fit_scalars,
                             const std::vector<std::string>& trend_scalars);

// The scalars the paper reports per (slope, stone content) group, in table order.
const std::vector<std::string>& PaperScalars();
// A sweep's statistics in the paper's terms: quadratic fits of the static angles (eqs. 20-21)
// and Table 4's trend rows. The worker's sweep-stats and demd's GetSweepStats both use this.
SweepStats PaperSweepStats(const std::vector<CaseScalars>& cases);

// A scene sweep's statistics: the cases with the same labels pooled, one group each, in the
// order of each group's first case; no fits or trends (the fields are the user's own).
SweepStats LabelledSweepStats(const std::vector<CaseScalars>& cases);

// Classifies a sequence of means (ordered by the variable) as Trend::direction describes.
std::string ClassifyTrend(const std::vector<double>& mean);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_SWEEP_STATS_H_
