#include "worker/scenario/case_runner.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string_view>
#include <type_traits>

#include "worker/analysis/force_pdf.h"
#include "worker/engine/byte_io.h"
#include "worker/scenario/flume.h"
#include "worker/scenario/result_files.h"
#include "worker/scene/runner.h"
#include "worker/scene/scene_builder.h"

namespace dem::scenario {

analysis::DepositOptions FlumeDepositOptions(const FlumeParams& p) {
  analysis::DepositOptions o;
  o.toe_y = 0;
  o.plate_z = 0;
  o.plate_x = 0;
  o.plate_length = p.plate_length_m;
  o.plate_width = p.plate_width_m;
  // Cells of about one fine clump (its bounding diameter is 2.2 base radii): fine enough for
  // the outline, coarse enough that a sparse single layer still reads as connected.
  o.cell_size = std::max(0.005, 1.25 * p.fine_diameter_m);
  o.density = p.density_kg_m3;
  o.fine_group = kFineGroup;
  o.coarse_group = kCoarseGroup;
  return o;
}

uint64_t Fnv1a64(std::string_view s) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

std::string CaseResumeKey(const CaseSpec& spec) {
  char buf[192];
  std::snprintf(buf, sizeof buf, "slope %.17g stone %.17g replicate %d preset %s seed %llu",
                spec.slope_deg, spec.stone_pct, spec.replicate, spec.preset.c_str(),
                static_cast<unsigned long long>(spec.PackingSeed()));
  std::string key = buf;
  // Every parameter the case resolves to (preset, overrides and the code's defaults), not the
  // overrides alone: a build whose version string does not change with its code (a dirty
  // tree, a fixed DEMSVC_VERSION_OVERRIDE) must not resume a point made under other defaults.
  Result<FlumeParams> params = spec.Params();
  if (params.ok()) {
    std::string list;
    for (const auto& [name, value] : ParamList(*params)) {
      std::snprintf(buf, sizeof buf, "%s=%.17g;", name.c_str(), value);
      list += buf;
    }
    std::snprintf(buf, sizeof buf, " params %016llx",
                  static_cast<unsigned long long>(Fnv1a64(list)));
    key += buf;
  } else {
    for (const auto& [name, value] : spec.overrides) {
      std::snprintf(buf, sizeof buf, " %s=%.17g", name.c_str(), value);
      key += buf;
    }
  }
  return key + " engine " + EngineVersion();
}

namespace {

// The time series so far, as bytes (a resume point keeps it): CaseSample is plain data.
static_assert(std::is_trivially_copyable_v<analysis::CaseSample>);
// Layout: sample count, sample size, the samples.
std::string EncodeSeries(const std::vector<analysis::CaseSample>& series) {
  ByteWriter w;
  w.Put<uint64_t>(series.size());
  w.Put<uint64_t>(sizeof(analysis::CaseSample));
  w.PutArray(series.data(), series.size());
  return w.bytes();
}

Status DecodeSeries(const std::string& bytes, std::vector<analysis::CaseSample>* series) {
  ByteReader r(bytes);
  uint64_t n = 0, size = 0;
  r.Get(n);
  r.Get(size);
  std::vector<analysis::CaseSample> got;
  if (r.ok() && size == sizeof(analysis::CaseSample)) r.GetArray(got, n);
  if (!r.ok() || size != sizeof(analysis::CaseSample) || !r.at_end())
    return Status::InvalidArgument("resume point: the case's time series is corrupt");
  series->swap(got);
  return Status::Ok();
}

}  // namespace

Result<CaseResult> RunCase(const CaseSpec& spec, const CaseRunOptions& options) {
  Result<FlumeParams> params = spec.Params();
  if (!params.ok()) return params.status();
  const FlumeParams& p = *params;
  Result<FlumeScene> fs = BuildFlumeScene(spec, p);
  if (!fs.ok()) return fs.status();
  if (options.progress != nullptr) {
    std::fprintf(options.progress, "case: slope %g deg, stone %g %%, replicate %d (seed %llu), preset %s\n",
                 spec.slope_deg, spec.stone_pct, spec.replicate,
                 static_cast<unsigned long long>(spec.PackingSeed()), spec.preset.c_str());
    for (const std::string& line : DescribeChanges(p))
      std::fprintf(options.progress, "  differs from Table 1: %s\n", line.c_str());
    std::fprintf(options.progress,
                 "  particles: %ld fine + %ld coarse clumps (coarse/fine volume %.2f)\n",
                 fs->fine_bodies, fs->coarse_bodies, fs->shapes.ratio());
    if (Result<CostEstimate> e = EstimateCost(spec, p); e.ok()) {
      std::fprintf(options.progress,
                   "  cost: %ld spheres, dt %.3g s, at most %ld steps (%.3g sphere-steps, "
                   "about %.0f s per thread at most)\n",
                   e->spheres, e->time_step, e->steps, e->sphere_steps, e->seconds_per_thread);
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(options.out_dir, ec);
  if (ec) return Status::IoError(options.out_dir + ": cannot create: " + ec.message());

  Result<scene::BuiltScene> built = scene::BuildSimulation(
      fs->scene, {.threads = options.threads > 0 ? options.threads : -1}, options.cancelled);
  if (!built.ok() && built.status().code() == Status::Code::kCancelled) {
    CaseResult stopped;  // stopped while placing the fill: nothing to resume but the case
    stopped.stop_reason = StopReason::kInterrupted;
    return stopped;
  }
  if (!built.ok()) return built.status();

  const analysis::DepositOptions dep = FlumeDepositOptions(p);
  CaseResult result;
  scene::RunnerOptions ro;
  ro.out_dir = options.out_dir;
  ro.progress = options.progress;
  ro.cancelled = options.cancelled;
  ro.on_progress = options.on_progress;
  ro.resume_interval_s = options.resume_interval_s;
  ro.resume = options.resume;
  ro.resume_key_must_match = options.resume_key_must_match;
  ro.on_point_ignored = options.on_point_ignored;
  ro.resume_key = CaseResumeKey(spec);
  ro.save_state = [&] { return EncodeSeries(result.series); };
  ro.load_state = [&](const std::string& bytes) { return DecodeSeries(bytes, &result.series); };
  ro.on_row = [&](double t, const Simulation& sim, const StepStats& st) -> Status {
    Snapshot snap = sim.TakeSnapshot();
    analysis::Arrival a =
        analysis::MassArrived(snap, dep.toe_y, dep.plate_z, kFineGroup, kCoarseGroup);
    a.time = t;
    analysis::CaseSample s = analysis::SampleFromStats(st, a, kFineGroup, kCoarseGroup);
    s.time = t;
    result.series.push_back(s);
    if (options.on_sample) options.on_sample(s);
    return Status::Ok();
  };
  Result<scene::RunSummary> summary = scene::RunScene(fs->scene, &*built, ro);
  if (!summary.ok()) return summary.status();
  result.stop_reason = summary->stop_reason;
  result.resumed_at_step = summary->resumed_at_step;
  // Stopped part way: no analysis and no result files (result.json means a finished case);
  // the runner's resume point carries it on.
  if (result.stop_reason == StopReason::kInterrupted) return result;
  result.settle_reason = summary->settle_reason;

  Simulation& sim = *built->sim;
  Snapshot final_snap = sim.TakeSnapshot();
  result.deposit = analysis::AnalyzeDeposit(final_snap, dep);
  std::vector<analysis::Arrival> arrivals;
  for (const analysis::CaseSample& s : result.series) arrivals.push_back(s.arrived);
  // The paper's 0.5 kg at 30 kg, scaled with the total mass.
  const double threshold = 0.5 * p.total_mass_kg / 30.0;
  result.divergence_time = analysis::DivergenceTime(arrivals, threshold);

  // Normal-force PDFs at the end of the run: one more step with per-contact records.
  sim.RequestContactStats(/*with_records=*/true);
  sim.Step();
  const std::vector<ContactRecord> records = sim.ContactRecords();

  CaseFiles files;
  files.spec = &spec;
  files.params = &p;
  files.flume = &*fs;
  files.summary = &*summary;
  files.result = &result;
  files.deposit_options = &dep;
  files.records = &records;
  files.final_snapshot = &final_snap;
  files.divergence_threshold = threshold;
  DEM_RETURN_IF_ERROR(WriteCaseFiles(files, options.out_dir));
  return result;
}

}  // namespace dem::scenario
