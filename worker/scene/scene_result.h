// A scene run as the service reports it: its figures as named scalars, and its fingerprint for
// resume points. `dem-worker run SCENE.json` and `dem-worker serve` (a scene case) share these.
#ifndef DEMSVC_WORKER_SCENE_SCENE_RESULT_H_
#define DEMSVC_WORKER_SCENE_SCENE_RESULT_H_

#include <string>
#include <vector>

#include "worker/scene/runner.h"
#include "worker/scene/scene.h"

namespace dem::scene {

struct SceneScalar {
  std::string name;        // with its unit: "simulated_time_s", "wall_chute_peak_force_N"
  double value = 0;
  std::string definition;  // one line
};

// The figures of summary.json as scalars (a scene case's DepositResult.scalars, which a scene
// sweep's statistics pool): steps, settle_steps, simulated_time_s, settle_time_s, wall_time_s,
// time_step_s, rayleigh_time_s, bodies, spheres, snapshots, neighbor_builds, bodies_at_end,
// final_kinetic_energy_J; per sink and group removed_<sink>_g<G>_bodies and _mass_kg; per
// factory factory_<name>_bodies, _mass_kg and _short_insertions; per wall with loads
// wall_<name>_peak_force_N, _peak_force_time_s, _impulse_N_s (the magnitude of the run
// stage's impulse) and _peak_torque_N_m. Names of sinks, factories and walls keep their
// letters, digits and '_' ('-' and others become '_').
std::vector<SceneScalar> SceneScalars(const Scene& scene, const RunSummary& s);

// What a resume point of this run is keyed by: the scene's text, the bytes of every file it
// names (meshes, imported packings: another file, another run) and the engine build.
std::string SceneResumeKey(const std::string& text, const Scene& scene,
                           const std::string& engine_version);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_SCENE_RESULT_H_
