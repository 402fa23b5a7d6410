// Top and side views of a deposit as SVG, spheres coloured by group (like the paper's
// Fig. 15): fine light, coarse dark, so they stay apart in greyscale. Pure functions of a
// snapshot.
#ifndef DEMSVC_WORKER_ANALYSIS_DEPOSIT_VIEWS_H_
#define DEMSVC_WORKER_ANALYSIS_DEPOSIT_VIEWS_H_

#include <string>

#include "worker/engine/snapshot.h"

namespace dem::analysis {

struct ViewOptions {
  double toe_y = 0;           // m, the toe line (plan y of the slope's foot)
  double plate_z = 0;         // m, the base plate's top
  double plate_length = 3.0;  // m along y from the toe
  double plate_width = 2.0;   // m along x
  int fine_group = 0, coarse_group = 1;
  size_t max_spheres = 60000;  // beyond this only the visible-most are drawn
  std::string title;
};

// Plan view (x lateral, y along the flow; seen from above) or side view (y along the flow, z
// up; seen from +x). Axes in metres with the toe line marked.
std::string DepositViewSvg(const Snapshot& snap, const ViewOptions& o, bool top);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_DEPOSIT_VIEWS_H_
