// Sweep statistics from finished cases' result.json files, as text tables (dem-worker
// sweep-stats; the service computes the same from its store).
#ifndef DEMSVC_WORKER_SCENARIO_SWEEP_REPORT_H_
#define DEMSVC_WORKER_SCENARIO_SWEEP_REPORT_H_

#include <string>
#include <vector>

#include "worker/analysis/sweep_stats.h"
#include "model/status.h"

namespace dem::scenario {

// Reads a case's slope, stone content, replicate and numeric scalars from its result.json.
Result<analysis::CaseScalars> LoadCaseScalars(const std::string& path);

// Group table (mean +- std), the quadratic fits and the trend table.
std::string FormatSweepStats(const analysis::SweepStats& s);

}  // namespace dem::scenario

#endif  // DEMSVC_WORKER_SCENARIO_SWEEP_REPORT_H_
