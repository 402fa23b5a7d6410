// The angle of repose of a poured heap, from its bodies at rest: the standard calibration of
// sliding and rolling friction in DEM.
//
// Definition (docs/scene-format.md, "Angle of repose"): the heap's axis is vertical through
// (cx, cy) (default: the bodies' centre of mass); each body's top is z + R (its bounding
// radius) at radial distance rho from the axis; in radial bins of width w (default: the mean
// bounding diameter) the profile h(rho) is
// the highest top in the bin, measured from the floor (the lowest body's bottom); the flank
// is the bins whose h lies between lo and hi (default 0.2 and 0.8) of the apex height h(0);
// a least-squares line h = c0 + c1 rho through the flank gives the angle atan(-c1).
#ifndef DEMSVC_WORKER_ANALYSIS_REPOSE_H_
#define DEMSVC_WORKER_ANALYSIS_REPOSE_H_

#include <vector>

#include "model/status.h"

namespace dem::analysis {

struct HeapBody {
  double x = 0, y = 0, z = 0;  // centre, m
  double radius = 0;           // bounding radius, m
  double mass = 1;             // kg (for the default axis)
};

struct ReposeOptions {
  bool center_given = false;
  double cx = 0, cy = 0;       // m
  double bin_width = 0;        // m; 0 = the mean bounding diameter
  double flank_lo = 0.2, flank_hi = 0.8;  // of the apex height
};

struct ReposeResult {
  double angle_deg = 0;
  double r2 = 0;               // of the flank's line
  int flank_bins = 0;
  double cx = 0, cy = 0;       // the axis used, m
  double floor_z = 0;          // m
  double apex_height = 0;      // h of the first bin, m
  double bin_width = 0;        // m
  double c0 = 0, c1 = 0;       // the line, m and m/m
  std::vector<double> rho, height;  // the profile: bin centres and heights, m
};

// InvalidArgument when there are too few bodies or flank bins (at least 3) to fit.
Result<ReposeResult> FitRepose(const std::vector<HeapBody>& bodies, const ReposeOptions& o);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_REPOSE_H_
