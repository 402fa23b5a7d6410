// The files a flume case writes (see case_runner.h for the list and what each holds).
#ifndef DEMSVC_WORKER_SCENARIO_RESULT_FILES_H_
#define DEMSVC_WORKER_SCENARIO_RESULT_FILES_H_

#include <map>
#include <string>
#include <vector>

#include "worker/analysis/deposit.h"
#include "worker/engine/simulation.h"
#include "model/status.h"
#include "worker/scenario/case_runner.h"
#include "worker/scenario/flume.h"
#include "worker/scene/runner.h"

namespace dem::scenario {

struct CaseFiles {
  const CaseSpec* spec = nullptr;
  const FlumeParams* params = nullptr;
  const FlumeScene* flume = nullptr;
  const scene::RunSummary* summary = nullptr;
  CaseResult* result = nullptr;  // its scalars are filled in
  const analysis::DepositOptions* deposit_options = nullptr;
  const std::vector<ContactRecord>* records = nullptr;
  const Snapshot* final_snapshot = nullptr;  // for the deposit views
  double divergence_threshold = 0.5;  // kg
};

// The result's scalars by name: one value for every row of dem::ResultScalars()
// (model/result_scalars.h), no other. Reads the result, the flume, the summary and the
// divergence threshold of `f`.
std::map<std::string, double> CaseScalars(const CaseFiles& f);

// GeoJSON FeatureCollection with the outline as one Polygon (metres, x lateral, y along the
// flow, from the toe line's centre; the ring closed as RFC 7946 requires).
std::string OutlineGeoJson(const std::vector<analysis::Point2>& outline,
                           const std::map<std::string, double>& properties);

Status WriteCaseFiles(const CaseFiles& f, const std::string& dir);

// Engine version string (git describe at build time, or the project version).
const char* EngineVersion();

}  // namespace dem::scenario

#endif  // DEMSVC_WORKER_SCENARIO_RESULT_FILES_H_
