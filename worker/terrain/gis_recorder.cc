#include "worker/terrain/gis_recorder.h"

#include <cmath>
#include <limits>

#include "worker/engine/byte_io.h"

namespace dem::terrain {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr char kMagic[] = "demsvc-gis-1";

}  // namespace

GisRecorder::GisRecorder(std::shared_ptr<const Grid> grid, Vec3 origin,
                         std::vector<double> density)
    : grid_(std::move(grid)), origin_(origin), density_(std::move(density)) {
  max_height_ = RasterOn(*grid_);
  max_speed_ = RasterOn(*grid_);
  std::fill(max_speed_.v.begin(), max_speed_.v.end(), kNaN);
  height_.assign(max_height_.v.size(), 0.0);
  momentum_.assign(max_height_.v.size(), 0.0);
  mass_.assign(max_height_.v.size(), 0.0);
}

double GisRecorder::Volume(const BodyState& b) const {
  const double rho = b.template_id >= 0 && b.template_id < static_cast<int>(density_.size())
                         ? density_[b.template_id]
                         : 0.0;
  return rho > 0 ? b.mass / rho : 0.0;
}

void GisRecorder::Sample(double t, const Snapshot& snap) {
  const double area = max_height_.dx * max_height_.dy;
  double m = 0;
  Eigen::Vector3d mx = Eigen::Vector3d::Zero();
  for (const BodyState& b : snap.bodies) {
    m += b.mass;
    mx += b.mass * b.position;
    const long c = max_height_.CellOf(b.position.x() + origin_.x, b.position.y() + origin_.y);
    if (c < 0) continue;
    if (mass_[c] == 0 && height_[c] == 0) touched_.push_back(c);
    height_[c] += Volume(b) / area;
    momentum_[c] += b.mass * b.velocity.norm();
    mass_[c] += b.mass;
  }
  for (long c : touched_) {
    max_height_.v[c] = std::max(max_height_.v[c], height_[c]);
    const double speed = mass_[c] > 0 ? momentum_[c] / mass_[c] : 0.0;
    max_speed_.v[c] = std::isnan(max_speed_.v[c]) ? speed : std::max(max_speed_.v[c], speed);
    height_[c] = momentum_[c] = mass_[c] = 0;
  }
  touched_.clear();
  // (A sample at the time of the last one, the end falling on a row, adds no point.)
  if (m > 0 && (path_.empty() || t > path_.back()[3])) {
    mx /= m;
    path_.push_back({mx.x() + origin_.x, mx.y() + origin_.y, mx.z() + origin_.z, t});
  }
}

Status GisRecorder::Write(const std::string& dir, const Snapshot& final_state,
                          std::vector<std::array<std::string, 2>>* definitions,
                          std::vector<std::pair<std::string, double>>* scalars) const {
  const Grid& g = *grid_;
  Raster thickness = RasterOn(g);
  const double area = thickness.dx * thickness.dy;
  double mass_in = 0, mass_all = 0;
  for (const BodyState& b : final_state.bodies) {
    mass_all += b.mass;
    const long c = thickness.CellOf(b.position.x() + origin_.x, b.position.y() + origin_.y);
    if (c < 0) continue;
    thickness.v[c] += Volume(b) / area;
    mass_in += b.mass;
  }
  // No data where the terrain has none.
  Raster height = max_height_, speed = max_speed_;
  for (size_t c = 0; c < g.z.size(); ++c)
    if (std::isnan(g.z[c])) thickness.v[c] = height.v[c] = speed.v[c] = kNaN;
  const std::string& crs = g.crs_wkt;
  DEM_RETURN_IF_ERROR(WriteGeoTiff(dir + "/deposit_thickness.tif", thickness, crs));
  DEM_RETURN_IF_ERROR(WriteGeoTiff(dir + "/max_flow_height.tif", height, crs));
  DEM_RETURN_IF_ERROR(WriteGeoTiff(dir + "/max_speed.tif", speed, crs));
  std::vector<unsigned char> keep(thickness.v.size(), 0);
  long cells = 0;
  double peak_h = 0, peak_v = 0, max_t = 0;
  for (size_t c = 0; c < keep.size(); ++c) {
    keep[c] = thickness.v[c] > 0;
    cells += keep[c];
    if (thickness.v[c] > max_t) max_t = thickness.v[c];
    if (height.v[c] > peak_h) peak_h = height.v[c];
    if (speed.v[c] > peak_v) peak_v = speed.v[c];
  }
  const double deposit_area = static_cast<double>(cells) * area;
  DEM_RETURN_IF_ERROR(WriteCellOutline(dir + "/deposit_outline.geojson", thickness, keep, crs,
                                       {{"deposited_mass_kg", mass_in},
                                        {"area_m2", deposit_area}}));
  DEM_RETURN_IF_ERROR(WritePath(dir + "/runout_path.geojson", path_, crs));
  double travel = 0;
  for (size_t k = 1; k < path_.size(); ++k)
    travel += std::hypot(path_[k][0] - path_[k - 1][0], path_[k][1] - path_[k - 1][1]);
  const double drop = path_.empty() ? 0.0 : path_.front()[2] - path_.back()[2];
  auto add = [&](const char* name, double v, const char* definition) {
    scalars->emplace_back(name, v);
    definitions->push_back({name, definition});
  };
  add("terrain_deposited_mass_kg", mass_in,
      "mass of the bodies over the terrain raster at the end, kg (deposit_thickness.tif "
      "holds it: sum of thickness x cell area x density)");
  add("terrain_mass_off_raster_kg", mass_all - mass_in,
      "mass of the bodies outside the raster at the end, kg");
  add("terrain_deposit_area_m2", deposit_area,
      "area of the raster's cells with some deposit at the end, m^2");
  add("terrain_max_deposit_thickness_m", max_t, "largest solid thickness of the deposit, m");
  add("terrain_max_flow_height_m", peak_h,
      "largest solid thickness over any cell at any sample of the run, m");
  add("terrain_max_speed_m_s", peak_v,
      "largest mass-weighted mean speed over any cell at any sample of the run, m/s");
  add("com_travel_m", travel, "horizontal length of the centre of mass's path, m");
  add("com_drop_m", drop, "fall of the centre of mass from the first sample to the last, m");
  add("com_travel_angle_deg", travel > 0 ? std::atan2(drop, travel) * 180 / M_PI : kNaN,
      "atan(drop / travel) of the centre of mass, degrees");
  return Status::Ok();
}

std::string GisRecorder::Encode() const {
  ByteWriter w;
  w.PutString(kMagic);
  w.PutVec(max_height_.v);
  w.PutVec(max_speed_.v);
  w.PutVec(path_);
  return w.bytes();
}

Status GisRecorder::Decode(std::string_view bytes) {
  ByteReader r(bytes);
  std::string magic;
  r.GetString(magic);
  std::vector<double> h, v;
  std::vector<std::array<double, 4>> p;
  r.GetVec(h);
  r.GetVec(v);
  r.GetVec(p);
  if (!r.ok() || !r.at_end() || magic != kMagic || h.size() != max_height_.v.size() ||
      v.size() != max_speed_.v.size())
    return Status::InvalidArgument("the resume point's terrain outputs do not fit this grid");
  max_height_.v = std::move(h);
  max_speed_.v = std::move(v);
  path_ = std::move(p);
  return Status::Ok();
}

}  // namespace dem::terrain
