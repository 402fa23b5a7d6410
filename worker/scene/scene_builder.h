// BuildSimulation: a parsed Scene -> an initialized dem::Simulation with its bodies inserted.
//
// Wall schedules in a scene are on the run-stage clock (t = 0 when settling ends). When the
// scene settles first, the walls are built holding still at their t = 0 offset, and
// `run_motions` keeps each wall's schedule for the runner to shift onto the engine's clock once
// settling has ended. Without a settle stage both clocks agree and the schedules are set here.
#ifndef DEMSVC_WORKER_SCENE_SCENE_BUILDER_H_
#define DEMSVC_WORKER_SCENE_SCENE_BUILDER_H_

#include <functional>
#include <memory>
#include <vector>

#include "worker/engine/simulation.h"
#include "model/status.h"
#include "worker/scene/insertion.h"
#include "worker/scene/scene.h"
#include "worker/terrain/terrain.h"

namespace dem::scene {

struct BuildOptions {
  int threads = -1;  // OpenMP threads; -1 = the scene's simulation.threads
};

struct BuiltScene {
  std::unique_ptr<Simulation> sim;
  std::vector<int> wall_ids;               // engine wall id of scene.walls[i]
  std::vector<WallMotion> run_motions;     // scene.walls[i]'s schedule, run-stage clock
  std::vector<PlacementReport> insertion;  // one per scene.insertion block
  std::vector<int> groups;                 // the bodies' groups, ascending (imported included)
  double plane_half_size = 1.0;            // m, for drawing planes
  // scene.walls[i]'s load point (m, initial frame) when the scene reports wall loads, else empty.
  std::vector<Vec3> load_points;
  // The terrain wall's grid (CRS coordinates) and the frame: engine = CRS - terrain_origin.
  std::shared_ptr<const terrain::Grid> terrain;
  Vec3 terrain_origin;
  // The material density of the bodies of each engine template the scene made, kg/m^3 (by
  // the engine's template id, as snapshots give it).
  std::vector<double> template_density;
};

// Errors are InvalidArgument (or the STL reader's NotFound/IoError) prefixed with the scene
// file and the field, e.g. "scene.json: insertion[0] (fill): could not fit body 913 ...".
// `cancelled` is polled while bodies are placed; true stops the build with Status::Cancelled.
Result<BuiltScene> BuildSimulation(const Scene& scene, const BuildOptions& options = {},
                                   const std::function<bool()>& cancelled = nullptr);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_SCENE_BUILDER_H_
