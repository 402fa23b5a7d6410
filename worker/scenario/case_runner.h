// RunCase: one flume case end to end: build the flume, insert and settle the fill, open the
// gate, run until at rest or the time cap, analyse the deposit, write the results.
//
// Files in `out_dir` beside the scene runner's (timeseries.csv, snapshots, summary.json):
//   result.json        the case, its parameters, every scalar of the analysis (snake_case with
//                      the SI unit as suffix), bands, fits and the definitions used
//   case_series.csv    time_s, mass arrived (fine, coarse), mean kinetic energy per particle
//                      (fine, coarse; translational, rotational), mean contact force components
//                      and overlap per pair type (ff, cc, fc)
//   outline.geojson    the main deposit's outline, metres from the toe line's centre
//   deposit_top.svg, deposit_side.svg   the final state from above and from the side
//   force_pdf.csv      PDFs of |Fn| components per pair type at the end of the run
#ifndef DEMSVC_WORKER_SCENARIO_CASE_RUNNER_H_
#define DEMSVC_WORKER_SCENARIO_CASE_RUNNER_H_

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "worker/analysis/deposit.h"
#include "worker/analysis/time_series.h"
#include "model/status.h"
#include "worker/scenario/case_file.h"
#include "worker/scene/runner.h"

namespace dem::scenario {

struct CaseRunOptions {
  std::string out_dir = "out";
  int threads = 0;             // 0 = the engine's automatic count
  FILE* progress = stderr;     // progress lines; nullptr = silent
  // Called after each time-series sample (about every sample_interval_s of simulated time).
  std::function<void(const analysis::CaseSample&)> on_sample;
  // About once a second of wall time, settling and run alike.
  std::function<void(const scene::RunProgress&)> on_progress;
  std::function<bool()> cancelled;  // polled; true stops the run ("cancelled")
  // Resume points (scene::RunnerOptions): every resume_interval_s of wall time (0: never) and
  // on cancelling; with `resume`, carry on from the one in out_dir if it is this case's under
  // this engine build (another case's is an error if resume_key_must_match, else ignored).
  double resume_interval_s = 0;
  bool resume = false;
  bool resume_key_must_match = true;
  std::function<void(long step)> on_point_ignored;  // scene::RunnerOptions'
};

// The fingerprint of a case's resume points: the case (slope, stone, replicate, preset, seed),
// a hash of every parameter it resolves to, and the engine build. Two specs that resolve to
// the same parameters (an override equal to the preset's value, or none) share it.
std::string CaseResumeKey(const CaseSpec& spec);
// 64-bit FNV-1a of `s` (the key's parameter hash; the flume bench names its cache files by it).
uint64_t Fnv1a64(std::string_view s);

struct CaseResult {
  StopReason stop_reason = StopReason::kMaxTime;  // at rest, max time or interrupted (then
                              // nothing else is set
                              // and no result files are written)
  long resumed_at_step = -1;  // the engine step the run carried on from, or -1
  SettleReason settle_reason = SettleReason::kNone;  // settled or max time
  analysis::DepositResult deposit;
  double divergence_time = 0;  // s, NaN if never
  std::vector<analysis::CaseSample> series;
  // Every scalar of result.json under its name (runout_m, width_m, ...).
  std::map<std::string, double> scalars;
};

Result<CaseResult> RunCase(const CaseSpec& spec, const CaseRunOptions& options);

// The deposit's analysis options for a flume of these parameters.
analysis::DepositOptions FlumeDepositOptions(const FlumeParams& p);

}  // namespace dem::scenario

#endif  // DEMSVC_WORKER_SCENARIO_CASE_RUNNER_H_
