// The paper's flume (DESIGN §3, the paper's Fig. 4) as a scene: a chute inclined at the slope,
// the material box at its top end closed by a gate, and the horizontal base plate at the toe.
//
// Frame: y along the flow, z up, x lateral; origin at the centre of the toe line on the plate's
// top surface. The chute floor runs from its top end (0, -L cos t, L sin t) down to the toe;
// s is the distance down the chute from its top end and n the height above its floor.
//   chute        floor s in [0, L], |x| <= W/2; side walls |x| = W/2, n in [0, H]
//   box          s in [0, l] at the top of the chute (its floor and sides are the chute's), a
//                back wall at s = -(f - 1) l, a lid at n = h over s in [-(f - 1) l, l] and the
//                gate at s = l, n in [0, h]. The fill is inserted, without overlaps, into the
//                box lengthened upslope by the factor f (fill_length_factor) and slides down
//                against the gate while it settles; the lid holds it below h. The gate is
//                removed at t = 0.
//   base plate   z = 0, y in [0, plate_length], |x| <= plate_width/2
//   catch floor  z = -0.5 m, below everything: catches what leaves the plate (not deposited)
// Particles: 4-sphere clumps of the fine and coarse base spheres, each a regular tetrahedron
// of spheres (the paper's Fig. 5 shows four base spheres without giving their arrangement).
// The fine tetrahedron's edge equals its base radius; the coarse edge is solved for so that
// the clump volumes (of the union of the spheres) are in volume_ratio.
// Groups: 0 fine, 1 coarse. Materials: "particle" and "wall" (same G and nu; mu_ps for walls).
#ifndef DEMSVC_WORKER_SCENARIO_FLUME_H_
#define DEMSVC_WORKER_SCENARIO_FLUME_H_

#include "worker/engine/clump.h"
#include "worker/engine/snapshot.h"
#include "model/status.h"
#include "worker/scenario/case_file.h"
#include "model/flume_params.h"
#include "worker/scene/scene.h"

namespace dem::scenario {

inline constexpr int kFineGroup = 0;
inline constexpr int kCoarseGroup = 1;
inline constexpr double kCatchFloorZ = -0.5;  // m

struct ParticleShapes {
  ClumpTemplate fine, coarse;
  double fine_volume = 0, coarse_volume = 0;  // m^3, unions
  double coarse_edge_ratio = 0;               // coarse tetrahedron edge / coarse base radius
  double ratio() const { return coarse_volume / fine_volume; }
};

// Solves the coarse arrangement for p.volume_ratio; InvalidArgument naming volume_ratio with
// the achievable range when no tetrahedron gives it.
Result<ParticleShapes> MakeParticleShapes(const FlumeParams& p);

struct FlumeScene {
  scene::Scene scene;
  ParticleShapes shapes;
  long fine_bodies = 0, coarse_bodies = 0;  // as the insertion will place them
  double fine_mass = 0, coarse_mass = 0;    // kg
};

// The scene of one case (the packing seed from the case).
Result<FlumeScene> BuildFlumeScene(const CaseSpec& c, const FlumeParams& p);

// The settled fill, from a snapshot taken before the gate opens, in the chute frame: the floor
// from the gate up past the fill's upslope end is cut into cells of about two coarse diameters
// (the box's length in whole cells, across the whole width); a cell's height is the highest
// sphere top (above the floor) of the spheres whose centres lie over it.
struct FillPacking {
  double mass_kg = 0;              // bodies whose centre of mass is in the box (s in [0, l])
  double height_m = 0;             // mean height of the box's cells
  double bulk_density_kg_m3 = 0;   // the fill's mass / the volume under its cells' heights
  double upslope_end_m = 0;        // smallest s of any sphere (< 0: the fill reaches above the box)
};
FillPacking MeasureFill(const Snapshot& snap, const CaseSpec& c, const FlumeParams& p);

// Rough cost of a case: spheres, time step, steps (settle + run cap) and sphere-steps.
struct CostEstimate {
  long spheres = 0;
  double time_step = 0;  // s
  long steps = 0;        // upper bound: settle cap + run cap
  double sphere_steps = 0;
  // Wall-clock seconds at the flume's measured rate per thread (an upper bound: most runs
  // come to rest before the caps).
  double seconds_per_thread = 0;
};
Result<CostEstimate> EstimateCost(const CaseSpec& c, const FlumeParams& p);

}  // namespace dem::scenario

#endif  // DEMSVC_WORKER_SCENARIO_FLUME_H_
