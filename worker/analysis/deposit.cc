#include "worker/analysis/deposit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "worker/analysis/fit.h"

namespace dem::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Line fit of one flank of the silhouette (columns ordered away from the crest).
FlankFit FitFlank(const std::vector<double>& xs, const std::vector<double>& zs, double h,
                  const DepositOptions& o) {
  FlankFit f;
  std::vector<double> x, z;
  for (size_t k = 0; k < xs.size(); ++k)
    if (zs[k] >= o.fit_low * h && zs[k] <= o.fit_high * h) {
      x.push_back(xs[k]);
      z.push_back(zs[k]);
    }
  f.points = static_cast<int>(x.size());
  f.angle_deg = f.slope = f.r2 = kNaN;
  if (x.size() < 3) return f;
  const PolyFit line = FitPolynomial(x, z, 1);
  if (!line.ok) return f;
  f.slope = line.coeffs[1];
  f.r2 = line.r2;
  f.angle_deg = std::atan(std::abs(f.slope)) * 180.0 / M_PI;
  f.x_from = *std::min_element(x.begin(), x.end());
  f.x_to = *std::max_element(x.begin(), x.end());
  return f;
}

}  // namespace

DepositResult AnalyzeDeposit(const Snapshot& snap, const DepositOptions& o) {
  DepositResult r;
  r.critical_distance = kNaN;
  const size_t nb = snap.bodies.size();
  std::vector<uint8_t> on_plate(nb, 0);
  for (size_t b = 0; b < nb; ++b) {
    const BodyState& s = snap.bodies[b];
    const double y = s.position.y() - o.toe_y;
    const bool over = y >= 0 && y <= o.plate_length &&
                      std::abs(s.position.x() - o.plate_x) <= 0.5 * o.plate_width &&
                      s.position.z() >= o.plate_z;
    if (!over) continue;
    on_plate[b] = 1;
    r.deposited_mass += s.mass;
    if (s.group == o.coarse_group) r.deposited_mass_coarse += s.mass;
    if (s.group == o.fine_group) r.deposited_mass_fine += s.mass;
  }
  if (r.deposited_mass == 0) {
    r.pos_x.angle_deg = r.neg_x.angle_deg = kNaN;
    return r;
  }
  r.empty = false;

  // Footprint of the spheres of bodies on the plate.
  const double margin = 2 * o.cell_size;
  Footprint fp(o.plate_x - 0.5 * o.plate_width - margin, o.toe_y - margin,
               o.plate_x + 0.5 * o.plate_width + margin, o.toe_y + o.plate_length + margin,
               o.cell_size);
  std::vector<int> sphere_body(snap.spheres.size(), -1);
  const std::vector<int> body_of = SphereBodyIndex(snap);  // (ids are not indices after a sink)
  for (size_t k = 0; k < snap.spheres.size(); ++k) {
    const SphereState& sp = snap.spheres[k];
    const int b = body_of[k];
    if (b < 0 || !on_plate[b]) continue;
    sphere_body[k] = b;
    fp.Add({sp.position.x(), sp.position.y(), sp.radius, b});
  }
  const int parts = fp.Label();
  int main = 0;
  double main_mass = -1;
  for (int l = 1; l <= parts; ++l) {
    double m = 0;
    for (int b : fp.Particles(l)) m += snap.bodies[b].mass;
    if (m > main_mass) {
      main_mass = m;
      main = l;
    }
  }
  std::vector<uint8_t> in_main(nb, 0);
  for (int b : fp.Particles(main)) in_main[b] = 1;
  for (size_t b = 0; b < nb; ++b) {
    if (!on_plate[b]) continue;
    if (in_main[b]) {
      r.main_mass += snap.bodies[b].mass;
    } else {
      ++r.stray_bodies;
    }
  }

  // Extents and the silhouette seen along the flow.
  double y_max = -1e300, x_min = 1e300, x_max = -1e300, z_max = -1e300;
  const double x_lo = o.plate_x - 0.5 * o.plate_width - margin;
  const int columns = static_cast<int>(std::ceil((o.plate_width + 2 * margin) / o.cell_size));
  std::vector<double> silhouette(columns, -1e300);
  for (size_t k = 0; k < snap.spheres.size(); ++k) {
    const int b = sphere_body[k];
    if (b < 0 || !in_main[b]) continue;
    const SphereState& sp = snap.spheres[k];
    const double x = sp.position.x(), y = sp.position.y(), z = sp.position.z(), rr = sp.radius;
    y_max = std::max(y_max, y + rr);
    x_min = std::min(x_min, x - rr);
    x_max = std::max(x_max, x + rr);
    z_max = std::max(z_max, z + rr);
    const int c0 = std::max(0, static_cast<int>(std::floor((x - rr - x_lo) / o.cell_size)));
    const int c1 = std::min(columns - 1, static_cast<int>(std::floor((x + rr - x_lo) / o.cell_size)));
    for (int c = c0; c <= c1; ++c) {
      // Sphere surface over the column centre (its top if the centre column holds it).
      const double xc = x_lo + (c + 0.5) * o.cell_size;
      const double dx = std::min(std::abs(xc - x), rr);
      silhouette[c] = std::max(silhouette[c], z + std::sqrt(rr * rr - dx * dx));
    }
  }
  r.runout = y_max - o.toe_y;
  r.width = x_max - x_min;
  r.max_thickness = z_max - o.plate_z;
  r.outline = fp.Outline(main);
  r.area = PolygonArea(r.outline);

  // Flanks: from the crest outwards.
  int crest = 0;
  for (int c = 1; c < columns; ++c)
    if (silhouette[c] > silhouette[crest]) crest = c;
  const double h = silhouette[crest] - o.plate_z;
  r.crest_x = x_lo + (crest + 0.5) * o.cell_size;
  std::vector<double> xs, zs;
  for (int c = crest + 1; c < columns && silhouette[c] > -1e299; ++c) {
    xs.push_back(x_lo + (c + 0.5) * o.cell_size);
    zs.push_back(silhouette[c] - o.plate_z);
  }
  r.pos_x = FitFlank(xs, zs, h, o);
  xs.clear();
  zs.clear();
  for (int c = crest - 1; c >= 0 && silhouette[c] > -1e299; --c) {
    xs.push_back(x_lo + (c + 0.5) * o.cell_size);
    zs.push_back(silhouette[c] - o.plate_z);
  }
  r.neg_x = FitFlank(xs, zs, h, o);

  // Bands by centre of mass, all bodies on the plate.
  double y_front = 0;
  for (size_t b = 0; b < nb; ++b)
    if (on_plate[b]) y_front = std::max(y_front, snap.bodies[b].position.y() - o.toe_y);
  const int bands =
      std::max(o.min_bands, static_cast<int>(std::floor(y_front / o.band_width)) + 1);
  r.bands.resize(bands);
  for (int k = 0; k < bands; ++k) {
    r.bands[k].from = k * o.band_width;
    r.bands[k].to = (k + 1) * o.band_width;
  }
  double fine_total = 0, coarse_total = 0;
  for (size_t b = 0; b < nb; ++b) {
    if (!on_plate[b]) continue;
    const BodyState& s = snap.bodies[b];
    const int k = std::min(bands - 1, static_cast<int>((s.position.y() - o.toe_y) / o.band_width));
    const double v = s.mass / o.density;
    if (s.group == o.coarse_group) {
      r.bands[k].coarse_volume += v;
      coarse_total += v;
    } else if (s.group == o.fine_group) {
      r.bands[k].fine_volume += v;
      fine_total += v;
    }
  }
  if (fine_total > 0 && coarse_total > 0) {
    double prev = 0;
    for (int k = 0; k < bands; ++k) {
      const double d = r.bands[k].coarse_volume / coarse_total - r.bands[k].fine_volume / fine_total;
      const double centre = (k + 0.5) * o.band_width;
      if (d > 0) {
        // Interpolate from the previous band centre (at the toe itself when the first band
        // is already coarse-dominated).
        r.critical_distance = k == 0 ? 0.0 : centre - o.band_width * d / (d - prev);
        break;
      }
      prev = d;
    }
  }
  return r;
}

std::vector<std::pair<const char*, double>> FlankFitFields(const FlankFit& f) {
  return {{"angle_deg", f.angle_deg}, {"slope", f.slope},       {"r2", f.r2},
          {"points", f.points},       {"x_from_m", f.x_from},  {"x_to_m", f.x_to}};
}

std::vector<std::pair<const char*, double>> BandFields(const Band& b) {
  return {{"from_m", b.from},
          {"to_m", b.to},
          {"fine_volume_m3", b.fine_volume},
          {"coarse_volume_m3", b.coarse_volume}};
}

std::vector<std::pair<std::string, std::string>> DepositDefinitions(const DepositOptions& o) {
  std::ostringstream cell, fit, band;
  cell << o.cell_size;
  fit << o.fit_low << "-" << o.fit_high;
  band << o.band_width;
  return {
      {"on_plate", "body whose centre of mass lies over the base plate, not below its surface"},
      {"footprint", "plan-view grid of " + cell.str() +
                        " m cells; a cell is occupied when it meets the projected disk of a "
                        "sphere of a body on the plate"},
      {"main_deposit", "the 8-connected part of the footprint with the most mass; other parts "
                       "are strays (they count in deposited mass and bands only)"},
      {"runout_m", "front edge of the main deposit (largest y + r) minus the toe line"},
      {"width_m", "largest x + r minus smallest x - r over the main deposit"},
      {"max_thickness_m", "highest sphere top of the main deposit above the plate"},
      {"area_m2", "area inside the main deposit's outline (marching squares at the cell "
                  "centres, holes filled)"},
      {"angle_deg", "silhouette seen along the flow (highest sphere surface per " + cell.str() +
                        " m column); on each flank of the crest the columns between " +
                        fit.str() + " of the crest height fitted by a line; atan|slope| (eq. 19)"},
      {"bands", "volume (mass/density) of bodies on the plate by centre of mass, in " +
                    band.str() + " m bands from the toe, coarse and fine"},
      {"critical_distance_m", "first band centre from the toe where the coarse share of the "
                              "coarse volume exceeds the fine share of the fine volume, "
                              "interpolated between band centres; null if never"},
  };
}

}  // namespace dem::analysis
