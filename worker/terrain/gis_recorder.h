// What a run on terrain leaves for GIS users (docs/scene-format.md, "Terrain"): on the
// terrain's own grid of cells, the deposit's thickness at the end and the largest flow height
// and speed any sample of the run stage saw over each cell, the deposit's outline and the
// path of the centre of mass, all in the terrain's CRS.
//
// Thickness is solid thickness: the volume of the bodies whose centre of mass lies over a cell,
// per unit of its area (a bulk thickness is this over the material's solid fraction), so the
// thickness raster times the cell area times the density gives back the mass over the raster.
// Speed is the mass-weighted mean speed of those bodies.
#ifndef DEMSVC_WORKER_TERRAIN_GIS_RECORDER_H_
#define DEMSVC_WORKER_TERRAIN_GIS_RECORDER_H_

#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/status.h"
#include "worker/engine/snapshot.h"
#include "worker/engine/vec3.h"
#include "worker/terrain/terrain.h"

namespace dem::terrain {

class GisRecorder {
 public:
  // `density(template_id)`: a body's material density, kg/m^3, by the snapshot's template id.
  GisRecorder(std::shared_ptr<const Grid> grid, Vec3 origin, std::vector<double> density);

  // One sample of the run stage at run time t.
  void Sample(double t, const Snapshot& snap);

  // deposit_thickness.tif, max_flow_height.tif, max_speed.tif, deposit_outline.geojson and
  // runout_path.geojson into `dir`, from the final state; the figures into *scalars
  // (name, value, definition).
  Status Write(const std::string& dir, const Snapshot& final_state,
               std::vector<std::array<std::string, 2>>* definitions,
               std::vector<std::pair<std::string, double>>* scalars) const;

  // The maxima and the path so far, for resume points.
  std::string Encode() const;
  Status Decode(std::string_view bytes);

 private:
  double Volume(const BodyState& b) const;
  std::shared_ptr<const Grid> grid_;
  Vec3 origin_;
  std::vector<double> density_;
  Raster max_height_, max_speed_;           // max_speed_: NaN where no body ever was
  std::vector<std::array<double, 4>> path_;  // centre of mass (CRS x, y, z) and run time
  std::vector<double> height_, momentum_, mass_;  // one sample's, reset after it
  std::vector<long> touched_;
};

}  // namespace dem::terrain

#endif  // DEMSVC_WORKER_TERRAIN_GIS_RECORDER_H_
