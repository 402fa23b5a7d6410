#include "worker/scene/run_output.h"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "worker/scene/json_reader.h"
#include "worker/scene/json_writer.h"
#include "worker/scene/runner.h"

namespace dem::scene {
namespace {

std::string Numbered(const char* stem, int index, const char* ext) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_%06d.%s", stem, index, ext);
  return buf;
}

std::string PairName(int a, int b) {
  const auto g = [](int x) {
    return x == PairTypeStats::kWallGroup ? std::string("wall") : std::string("g").append(std::to_string(x));
  };
  return g(a) + "_" + g(b);
}

// A CSV header field, quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

void PutVec3(JsonWriter& j, std::string_view key, Vec3 v) {
  j.Key(key).BeginArray().Number(v.x).Number(v.y).Number(v.z).EndArray();
}

}  // namespace

void WallLoadTally::Add(double t, double dt, const WallLoad& load) {
  impulse += dt * load.force;
  angular_impulse += dt * load.torque;
  span += dt;
  total_impulse += dt * load.force;
  total_angular_impulse += dt * load.torque;
  const double f = Norm(load.force), m = Norm(load.torque);
  if (f > peak_force) peak_force = f, peak_force_time = t, peak_force_vector = load.force;
  if (m > peak_torque) peak_torque = m, peak_torque_time = t, peak_torque_vector = load.torque;
}

RunOutput::RunOutput(const Scene& scene, const BuiltScene& built, std::string dir)
    : dir_(std::move(dir)),
      groups_(built.groups),
      vtp_(scene.outputs.vtp),
      csv_(scene.outputs.csv),
      walls_move_(scene.WallsMove()),
      has_walls_(!scene.walls.empty()),
      has_sinks_(!scene.sinks.empty()),
      plane_half_size_(built.plane_half_size),
      load_points_(built.load_points),
      loads_(load_points_.size()) {
  for (const WallSpec& w : scene.walls) wall_names_.push_back(w.name);
}

void RunOutput::AddWallLoads(double run_time, double dt, const std::vector<WallLoad>& loads) {
  for (size_t w = 0; w < loads_.size() && w < loads.size(); ++w)
    loads_[w].Add(run_time, dt, loads[w]);
}

RunOutput::~RunOutput() {
  if (timeseries_ != nullptr) std::fclose(timeseries_);
}

Result<std::unique_ptr<RunOutput>> RunOutput::Open(const Scene& scene, const BuiltScene& built,
                                                   const std::string& dir,
                                                   const Position* resume) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::IoError(dir + ": cannot create the output directory: " + ec.message());
  std::unique_ptr<RunOutput> out(new RunOutput(scene, built, dir));
  if (resume != nullptr && resume->loads.size() != out->loads_.size())
    return Status::FailedPrecondition(dir + ": the resume point holds loads of " +
                                      std::to_string(resume->loads.size()) + " walls, the scene " +
                                      std::to_string(out->loads_.size()) +
                                      "; start the run afresh");
  const std::string path = out->Path("timeseries.csv");
  if (resume != nullptr) {
    const auto size = std::filesystem::file_size(path, ec);
    if (ec || size < static_cast<std::uintmax_t>(resume->timeseries_bytes))
      return Status::FailedPrecondition(
          path + ": shorter than at the resume point (" + std::to_string(resume->timeseries_bytes) +
          " bytes) or missing; start the run afresh");
    std::filesystem::resize_file(path, resume->timeseries_bytes, ec);
    if (ec) return Status::IoError(path + ": cannot cut back to the resume point: " + ec.message());
    out->timeseries_ = std::fopen(path.c_str(), "a");
    if (out->timeseries_ == nullptr)
      return Status::IoError(path + ": cannot open for appending: " + std::strerror(errno));
    std::fseek(out->timeseries_, 0, SEEK_END);
    out->snapshots_ = resume->snapshots;
    out->last_snapshot_time_ = resume->last_snapshot_time;
    out->pvd_ = resume->pvd;
    out->loads_ = resume->loads;
    return out;
  }
  out->timeseries_ = std::fopen(path.c_str(), "w");
  if (out->timeseries_ == nullptr)
    return Status::IoError(path + ": cannot open for writing: " + std::strerror(errno));
  std::string header = "time_s,step";
  for (int g : out->groups_) {
    header.append(",ke_trans_g").append(std::to_string(g)).append("_J,ke_rot_g");
    header.append(std::to_string(g)).append("_J");
  }
  for (size_t i = 0; i < out->groups_.size(); ++i) {
    for (size_t j = i; j < out->groups_.size(); ++j) {
      const std::string p = PairName(out->groups_[i], out->groups_[j]);
      header += ",contacts_" + p + ",fn_mean_" + p + "_N";
    }
  }
  for (int g : out->groups_) {
    const std::string p = PairName(g, PairTypeStats::kWallGroup);
    header += ",contacts_" + p + ",fn_mean_" + p + "_N";
  }
  header += ",ke_total_J,max_speed_m_s";
  for (size_t w = 0; w < out->loads_.size(); ++w) {
    for (const char* part : {"fx_N", "fy_N", "fz_N", "tx_N_m", "ty_N_m", "tz_N_m"}) {
      std::string name = "load_";
      name.append(out->wall_names_[w]).append("_").append(part);
      header.append(",").append(CsvField(name));
    }
  }
  if (out->has_sinks_) {
    for (int g : out->groups_) {
      const std::string gs = std::to_string(g);
      header.append(",removed_g").append(gs).append("_bodies,removed_g").append(gs).append("_kg");
    }
  }
  header += "\n";
  if (std::fputs(header.c_str(), out->timeseries_) < 0)
    return Status::IoError(path + ": write failed: " + std::strerror(errno));
  return out;
}

RunOutput::Position RunOutput::position() const {
  Position p;
  std::fflush(timeseries_);
  p.timeseries_bytes = std::ftell(timeseries_);
  p.snapshots = snapshots_;
  p.last_snapshot_time = last_snapshot_time_;
  p.pvd = pvd_;
  p.loads = loads_;
  return p;
}

Status RunOutput::WriteTimeseriesRow(double run_time, const StepStats& st, const Simulation& sim) {
  std::string row;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g,%ld", run_time, st.step);
  row += buf;
  for (int g : groups_) {
    double et = 0, er = 0;
    for (const GroupEnergy& e : st.energy) {
      if (e.group == g) et = e.translational, er = e.rotational;
    }
    std::snprintf(buf, sizeof buf, ",%.9g,%.9g", et, er);
    row += buf;
  }
  const auto pair = [&](int a, int b) {
    long n = 0;
    double fn = 0;
    for (const PairTypeStats& p : st.contacts) {
      if ((p.group_a == a && p.group_b == b) || (p.group_a == b && p.group_b == a))
        n = p.contacts, fn = p.mean_normal;
    }
    std::snprintf(buf, sizeof buf, ",%ld,%.9g", n, fn);
    row += buf;
  };
  for (size_t i = 0; i < groups_.size(); ++i)
    for (size_t j = i; j < groups_.size(); ++j) pair(groups_[i], groups_[j]);
  for (int g : groups_) pair(g, PairTypeStats::kWallGroup);
  std::snprintf(buf, sizeof buf, ",%.9g,%.9g", st.kinetic_energy, st.max_speed);
  row += buf;
  for (WallLoadTally& w : loads_) {
    const double k = w.span > 0 ? 1.0 / w.span : 0.0;
    const Vec3 f = k * w.impulse, m = k * w.angular_impulse;
    std::snprintf(buf, sizeof buf, ",%.9g,%.9g,%.9g", f.x, f.y, f.z);
    row += buf;
    std::snprintf(buf, sizeof buf, ",%.9g,%.9g,%.9g", m.x, m.y, m.z);
    row += buf;
    w.impulse = w.angular_impulse = Vec3{};
    w.span = 0;
  }
  if (has_sinks_) {
    for (int g : groups_) {
      long long n = 0;
      double kg = 0;
      for (const SinkCount& c : sim.removed())
        if (c.group == g) n += c.bodies, kg += c.mass;
      std::snprintf(buf, sizeof buf, ",%lld,%.9g", n, kg);
      row += buf;
    }
  }
  row += '\n';
  if (std::fputs(row.c_str(), timeseries_) < 0 || std::fflush(timeseries_) != 0)
    return Status::IoError(Path("timeseries.csv") + ": write failed: " + std::strerror(errno));
  return Status::Ok();
}

Status RunOutput::WriteSnapshot(double run_time, const Simulation& sim) {
  Snapshot snap = sim.TakeSnapshot();
  snap.time = run_time;
  const int index = snapshots_;
  if (vtp_) {
    const std::string name = Numbered("snap", index, "vtp");
    DEM_RETURN_IF_ERROR(WriteSnapshotVtp(Path(name), snap));
    pvd_.push_back({run_time, name, 0});
  }
  if (csv_) DEM_RETURN_IF_ERROR(WriteBodiesCsv(Path(Numbered("snap", index, "csv")), snap));
  if (vtp_ && has_walls_) {
    const std::string name = walls_move_ ? Numbered("walls", index, "vtp") : "walls.vtp";
    if (walls_move_ || index == 0) {
      std::vector<Vec3> offsets;
      std::vector<bool> active;
      for (const Wall& w : sim.walls()) {
        offsets.push_back(w.motion.OffsetAt(sim.time()));
        active.push_back(sim.time() < w.motion.remove_at);
      }
      DEM_RETURN_IF_ERROR(WriteWallsVtp(Path(name), sim.walls(), sim.primitives(), offsets, active,
                                        plane_half_size_));
    }
    pvd_.push_back({run_time, name, 1});
  }
  if (vtp_) DEM_RETURN_IF_ERROR(WritePvd(Path("snapshots.pvd"), pvd_));
  ++snapshots_;
  last_snapshot_time_ = run_time;
  return Status::Ok();
}

Status RunOutput::SaveCheckpoint(const Simulation& sim) {
  const std::string path = Path("checkpoint.bin"), tmp = path + ".partial";
  DEM_RETURN_IF_ERROR(sim.SaveCheckpoint(tmp));
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Status::IoError(path + ": cannot replace the checkpoint: " + ec.message());
  return Status::Ok();
}

Status RunOutput::WriteSummary(const Scene& scene, const RunSummary& s) {
  const std::string path = Path("summary.json"), tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "w");
  if (f == nullptr) return Status::IoError(tmp + ": cannot open for writing: " + strerror(errno));
  std::fprintf(f, "{\n  \"scene\": %s,\n", JsonQuote(scene.source).c_str());
  std::fprintf(f, "  \"stop_reason\": %s,\n", JsonQuote(Name(s.stop_reason)).c_str());
  if (scene.settle.enabled)
    std::fprintf(f, "  \"settle_reason\": %s,\n", JsonQuote(Name(s.settle_reason)).c_str());
  std::fprintf(f, "  \"steps\": %ld,\n  \"settle_steps\": %ld,\n", s.steps, s.settle_steps);
  std::fprintf(f, "  \"simulated_time_s\": %.17g,\n", s.simulated_time);
  std::fprintf(f, "  \"settle_time_s\": %.17g,\n", s.settle_time);
  std::fprintf(f, "  \"wall_time_s\": %.6g,\n", s.wall_time);
  std::fprintf(f, "  \"time_step_s\": %.17g,\n", s.time_step);
  std::fprintf(f, "  \"rayleigh_time_s\": %.17g,\n", s.rayleigh_time);
  std::fprintf(f, "  \"bodies\": %d,\n  \"spheres\": %d,\n", s.bodies, s.spheres);
  std::fprintf(f, "  \"snapshots\": %d,\n", s.snapshots);
  std::fprintf(f, "  \"neighbor_builds\": %ld,\n", s.neighbor_builds);
  if (!scene.sinks.empty()) {
    std::fprintf(f, "  \"bodies_at_end\": %d,\n  \"removed\": [", s.bodies_at_end);
    for (size_t k = 0; k < s.removed.size(); ++k) {
      const SinkCount& c = s.removed[k];
      std::fprintf(f, "%s\n    {\"sink\": %s, \"group\": %d, \"bodies\": %lld, \"mass_kg\": %.17g}",
                   k ? "," : "", JsonQuote(scene.sinks[c.sink].name).c_str(), c.group,
                   static_cast<long long>(c.bodies), c.mass);
    }
    std::fprintf(f, "%s],\n", s.removed.empty() ? "" : "\n  ");
  }
  if (!s.factories.empty()) {
    JsonWriter j;
    j.BeginArray();
    for (const FactoryReport& r : s.factories) {
      j.BeginObject().Field("factory", r.name).Field("insertions", r.insertions);
      j.Field("short_insertions", r.short_insertions).Field("bodies", r.bodies);
      j.Field("mass_kg", r.mass);
      if (r.asked_bodies > 0) j.Field("asked_bodies", r.asked_bodies);
      if (r.asked_mass > 0) j.Field("asked_mass_kg", r.asked_mass);
      j.EndObject();
    }
    j.EndArray();
    std::fprintf(f, "  \"factories\": %s,\n", j.str().c_str());
  }
  if (!loads_.empty()) {
    JsonWriter j;
    j.BeginArray();
    for (size_t w = 0; w < loads_.size(); ++w) {
      const WallLoadTally& t = loads_[w];
      j.BeginObject().Field("wall", wall_names_[w]);
      PutVec3(j, "load_point_m", load_points_[w]);
      j.Field("peak_force_N", t.peak_force).Field("peak_force_time_s", t.peak_force_time);
      PutVec3(j, "peak_force_vector_N", t.peak_force_vector);
      j.Field("peak_torque_N_m", t.peak_torque).Field("peak_torque_time_s", t.peak_torque_time);
      PutVec3(j, "peak_torque_vector_N_m", t.peak_torque_vector);
      PutVec3(j, "impulse_N_s", t.total_impulse);
      PutVec3(j, "angular_impulse_N_m_s", t.total_angular_impulse);
      j.EndObject();
    }
    j.EndArray();
    std::fprintf(f, "  \"wall_loads\": %s,\n", j.str().c_str());
  }
  if (!s.terrain.empty()) {
    JsonWriter j;
    j.BeginObject();
    for (const auto& [name, v] : s.terrain) j.Field(name, v);
    j.EndObject();
    std::fprintf(f, "  \"terrain\": %s,\n", j.str().c_str());
  }
  std::fprintf(f, "  \"final_kinetic_energy_J\": %.17g\n}\n", s.final_kinetic_energy);
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) return Status::IoError(tmp + ": write failed");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Status::IoError(path + ": cannot rename into place: " + ec.message());
  return Status::Ok();
}

}  // namespace dem::scene
