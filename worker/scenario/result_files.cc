#include "worker/scenario/result_files.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "worker/analysis/deposit_views.h"
#include "worker/analysis/force_pdf.h"
#include "worker/scene/json_writer.h"

#include "demsvc_version.h"  // DEMSVC_VERSION, generated at build time (worker/version.cmake)

namespace dem::scenario {
namespace {

using scene::JsonWriter;

constexpr int kPdfBins = 40;
const char* const kPairNames[3] = {"ff", "cc", "fc"};
const char* const kAxes[3] = {"x", "y", "z"};

int PairSlot(int a, int b) {
  if (a == kFineGroup && b == kFineGroup) return 0;
  if (a == kCoarseGroup && b == kCoarseGroup) return 1;
  if ((a == kFineGroup && b == kCoarseGroup) || (a == kCoarseGroup && b == kFineGroup)) return 2;
  return -1;
}

std::string Fmt(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.8g", v);
  return buf;
}

std::string SeriesCsv(const std::vector<analysis::CaseSample>& series) {
  std::string out =
      "time_s,arrived_fine_kg,arrived_coarse_kg,ke_trans_fine_J,ke_rot_fine_J,"
      "ke_trans_coarse_J,ke_rot_coarse_J";
  for (const char* p : kPairNames) {
    out.append(",contacts_").append(p);
    for (const char* k : {"fn_x", "fn_y", "fn_z", "ft_x", "ft_y", "ft_z"})
      out.append(",").append(k).append("_").append(p).append("_N");
    out.append(",overlap_").append(p).append("_m");
  }
  out += '\n';
  for (const analysis::CaseSample& s : series) {
    out.append(Fmt(s.time));
    for (double v : {s.arrived.fine, s.arrived.coarse, s.ke_trans_fine, s.ke_rot_fine,
                     s.ke_trans_coarse, s.ke_rot_coarse})
      out.append(",").append(Fmt(v));
    for (const auto& q : s.pairs) {
      out.append(",").append(std::to_string(q.contacts));
      for (double v : q.fn) out.append(",").append(Fmt(v));
      for (double v : q.ft) out.append(",").append(Fmt(v));
      out.append(",").append(Fmt(q.overlap));
    }
    out += '\n';
  }
  return out;
}

std::string PdfCsv(const std::vector<ContactRecord>& records) {
  std::vector<double> values[3][3];  // [pair][component]
  for (const ContactRecord& c : records) {
    const int slot = PairSlot(c.group_a, c.group_b);
    if (slot < 0) continue;
    for (int k = 0; k < 3; ++k) values[slot][k].push_back(c.normal_force[k]);
  }
  std::string out = "pair,component,bin_center_N,density_per_N,samples\n";
  for (int p = 0; p < 3; ++p)
    for (int k = 0; k < 3; ++k) {
      const analysis::Pdf pdf = analysis::MakePdf(values[p][k], kPdfBins);
      for (size_t b = 0; b < pdf.centers.size(); ++b) {
        out.append(kPairNames[p]).append(",").append(kAxes[k]).append(",");
        out.append(Fmt(pdf.centers[b])).append(",").append(Fmt(pdf.density[b])).append(",");
        out.append(std::to_string(pdf.samples)).append("\n");
      }
    }
  return out;
}

void WriteFlank(JsonWriter& j, const char* key, const analysis::FlankFit& f) {
  j.Key(key).BeginObject();
  for (const auto& [name, v] : analysis::FlankFitFields(f)) j.Field(name, v);
  j.Field("columns", f.points);  // the name before "points" (the API's); kept for a release
  j.EndObject();
}

}  // namespace

const char* EngineVersion() { return DEMSVC_VERSION; }

std::map<std::string, double> CaseScalars(const CaseFiles& f) {
  const CaseResult& r = *f.result;
  const FlumeScene& fs = *f.flume;
  const scene::RunSummary& s = *f.summary;
  const analysis::DepositResult& d = r.deposit;
  std::map<std::string, double> m;
  m["runout_m"] = d.runout;
  m["width_m"] = d.width;
  m["max_thickness_m"] = d.max_thickness;
  m["area_m2"] = d.area;
  m["angle_pos_x_deg"] = d.pos_x.angle_deg;
  m["angle_neg_x_deg"] = d.neg_x.angle_deg;
  m["angle_mean_deg"] = 0.5 * (d.pos_x.angle_deg + d.neg_x.angle_deg);
  m["crest_x_m"] = d.crest_x;
  m["critical_distance_m"] = d.critical_distance;
  m["deposited_mass_kg"] = d.deposited_mass;
  m["deposited_mass_fine_kg"] = d.deposited_mass_fine;
  m["deposited_mass_coarse_kg"] = d.deposited_mass_coarse;
  m["main_deposit_mass_kg"] = d.main_mass;
  m["stray_bodies"] = d.stray_bodies;
  m["divergence_time_s"] = r.divergence_time;
  m["divergence_threshold_kg"] = f.divergence_threshold;
  m["total_mass_kg"] = fs.fine_mass + fs.coarse_mass;
  m["fine_bodies"] = static_cast<double>(fs.fine_bodies);
  m["coarse_bodies"] = static_cast<double>(fs.coarse_bodies);
  double lost[2] = {0, 0};  // fine, coarse: removed off the plate by the flume's sink
  for (const SinkCount& c : s.removed) {
    if (c.group == kFineGroup) lost[0] += c.mass;
    if (c.group == kCoarseGroup) lost[1] += c.mass;
  }
  m["mass_lost_fine_kg"] = lost[0];
  m["mass_lost_coarse_kg"] = lost[1];
  m["mass_lost_kg"] = lost[0] + lost[1];
  // The barrier's loads (none without one: empty, as L_c when never reached).
  m["barrier_peak_force_N"] = NAN;
  m["barrier_peak_force_time_s"] = NAN;
  m["barrier_impulse_N_s"] = NAN;
  for (size_t w = 0; w < s.wall_names.size() && w < s.wall_loads.size(); ++w) {
    if (s.wall_names[w] != "barrier") continue;
    const scene::WallLoadTally& t = s.wall_loads[w];
    m["barrier_peak_force_N"] = t.peak_force;
    m["barrier_peak_force_time_s"] = t.peak_force_time;
    m["barrier_impulse_N_s"] = Norm(t.total_impulse);
  }
  m["run_time_s"] = s.simulated_time;
  m["settle_time_s"] = s.settle_time;
  m["wall_time_s"] = s.wall_time;
  m["time_step_s"] = s.time_step;
  m["steps"] = static_cast<double>(s.steps);
  return m;
}

std::string OutlineGeoJson(const std::vector<analysis::Point2>& outline,
                           const std::map<std::string, double>& properties) {
  JsonWriter j;
  j.BeginObject().Field("type", "FeatureCollection").Key("features").BeginArray();
  j.BeginObject().Field("type", "Feature");
  j.Key("properties").BeginObject();
  j.Field("description", "main deposit outline; metres, x lateral, y along the flow, origin "
                         "at the centre of the toe line");
  for (const auto& [k, v] : properties) j.Field(k, v);
  j.EndObject();
  j.Key("geometry").BeginObject().Field("type", "Polygon").Key("coordinates").BeginArray();
  j.BeginArray();
  for (size_t k = 0; k <= outline.size() && !outline.empty(); ++k) {
    const analysis::Point2& p = outline[k % outline.size()];
    j.BeginArray().Number(p.x).Number(p.y).EndArray();
  }
  j.EndArray().EndArray().EndObject();
  j.EndObject().EndArray().EndObject();
  return j.str();
}

Status WriteCaseFiles(const CaseFiles& f, const std::string& dir) {
  CaseResult& r = *f.result;
  r.scalars = CaseScalars(f);
  const analysis::DepositResult& d = r.deposit;

  JsonWriter j;
  j.BeginObject();
  j.Key("case").BeginObject();
  j.Field("slope_deg", f.spec->slope_deg).Field("stone_pct", f.spec->stone_pct);
  j.Field("replicate", f.spec->replicate);
  j.Field("seed", static_cast<long>(f.spec->PackingSeed()));
  j.Field("preset", f.spec->preset);
  j.Key("overrides").BeginObject();
  for (const auto& [k, v] : f.spec->overrides) j.Field(k, v);
  j.EndObject().EndObject();
  j.Field("engine_version", EngineVersion());
  j.Field("stop_reason", Name(r.stop_reason));
  j.Field("settle_reason", Name(r.settle_reason));
  for (const auto& [k, v] : r.scalars) j.Field(k, v);
  // The flank fits and the parameters under the API's names (DepositResult.fit_pos_x, ...,
  // params) and, for a release, the names result.json had before (angle_fit_*, parameters).
  WriteFlank(j, "fit_pos_x", d.pos_x);
  WriteFlank(j, "fit_neg_x", d.neg_x);
  WriteFlank(j, "angle_fit_pos_x", d.pos_x);
  WriteFlank(j, "angle_fit_neg_x", d.neg_x);
  j.Key("bands").BeginArray();
  for (const analysis::Band& b : d.bands) {
    j.BeginObject();
    for (const auto& [name, v] : analysis::BandFields(b)) j.Field(name, v);
    j.EndObject();
  }
  j.EndArray();
  j.Key("particles").BeginObject();
  j.Field("arrangement", "regular tetrahedron of 4 base spheres");
  j.Field("fine_edge_over_radius", 1.0);
  j.Field("coarse_edge_over_radius", f.flume->shapes.coarse_edge_ratio);
  j.Field("fine_volume_m3", f.flume->shapes.fine_volume);
  j.Field("coarse_volume_m3", f.flume->shapes.coarse_volume);
  j.Field("coarse_fine_volume_ratio", f.flume->shapes.ratio());
  j.EndObject();
  for (const char* key : {"params", "parameters"}) {
    j.Key(key).BeginObject();
    for (const auto& [k, v] : ParamList(*f.params)) j.Field(k, v);
    j.EndObject();
  }
  j.Key("preset_changes").BeginArray();
  for (const std::string& line : DescribeChanges(*f.params)) j.String(line);
  j.EndArray();
  j.Key("definitions").BeginObject();
  for (const auto& [k, v] : analysis::DepositDefinitions(*f.deposit_options)) j.Field(k, v);
  j.Field("divergence_time_s", "first sample time at which |coarse - fine| mass arrived past "
                               "the toe exceeds divergence_threshold_kg (0.5 kg at 30 kg, "
                               "scaled with the total mass)");
  j.Field("at_rest", "RMS body speed below rest_speed_m_s for rest_sustain_s");
  j.EndObject();
  j.Key("files").BeginObject();
  j.Field("time_series", "case_series.csv").Field("outline", "outline.geojson");
  j.Field("force_pdf", "force_pdf.csv").Field("engine_series", "timeseries.csv");
  j.Field("snapshots", "snapshots.pvd");
  j.Field("top_view", "deposit_top.svg").Field("side_view", "deposit_side.svg");
  j.EndObject();
  j.EndObject();

  DEM_RETURN_IF_ERROR(scene::WriteFileAtomically(dir + "/case_series.csv", SeriesCsv(r.series)));
  DEM_RETURN_IF_ERROR(scene::WriteFileAtomically(dir + "/force_pdf.csv", PdfCsv(*f.records)));
  DEM_RETURN_IF_ERROR(scene::WriteFileAtomically(
      dir + "/outline.geojson",
      OutlineGeoJson(d.outline, {{"area_m2", d.area}, {"runout_m", d.runout},
                                 {"width_m", d.width}})));
  if (f.final_snapshot != nullptr) {
    analysis::ViewOptions v;
    v.toe_y = f.deposit_options->toe_y;
    v.plate_z = f.deposit_options->plate_z;
    v.plate_length = f.deposit_options->plate_length;
    v.plate_width = f.deposit_options->plate_width;
    v.fine_group = f.deposit_options->fine_group;
    v.coarse_group = f.deposit_options->coarse_group;
    char title[128];
    std::snprintf(title, sizeof title, "Final deposit, slope %g°, stone %g %%", f.spec->slope_deg,
                  f.spec->stone_pct);
    v.title = title;
    for (bool top : {true, false}) {
      DEM_RETURN_IF_ERROR(scene::WriteFileAtomically(
          dir + (top ? "/deposit_top.svg" : "/deposit_side.svg"),
          analysis::DepositViewSvg(*f.final_snapshot, v, top)));
    }
  }
  // result.json last: its presence says the case is complete.
  return scene::WriteFileAtomically(dir + "/result.json", j.str());
}

}  // namespace dem::scenario
