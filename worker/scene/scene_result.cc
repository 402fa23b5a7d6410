#include "worker/scene/scene_result.h"

#include "worker/scene/scene_input.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>


namespace dem::scene {
namespace {

std::string Safe(const std::string& name) {
  std::string out;
  for (char c : name)
    out += ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9')) ? c : '_';
  return out.empty() ? "_" : out;
}

double Norm3(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

}  // namespace

std::vector<SceneScalar> SceneScalars(const Scene& scene, const RunSummary& s) {
  std::vector<SceneScalar> out = {
      {"steps", static_cast<double>(s.steps), "engine steps, both stages"},
      {"settle_steps", static_cast<double>(s.settle_steps), "engine steps of the settle stage"},
      {"simulated_time_s", s.simulated_time, "simulated time of the run stage, s"},
      {"settle_time_s", s.settle_time, "simulated time of the settle stage, s"},
      {"wall_time_s", s.wall_time, "wall-clock time of both stages, s"},
      {"time_step_s", s.time_step, "the engine's time step, s"},
      {"rayleigh_time_s", s.rayleigh_time, "Rayleigh time of the smallest sphere, s"},
      {"bodies", static_cast<double>(s.bodies), "bodies the scene inserted"},
      {"spheres", static_cast<double>(s.spheres), "their spheres"},
      {"snapshots", static_cast<double>(s.snapshots), "snapshots written"},
      {"neighbor_builds", static_cast<double>(s.neighbor_builds),
       "neighbour-list builds, both stages"},
      {"bodies_at_end", static_cast<double>(s.bodies_at_end),
       "bodies left at the end (sinks remove some)"},
      {"final_kinetic_energy_J", s.final_kinetic_energy, "kinetic energy at the end, J"},
  };
  for (const SinkCount& c : s.removed) {
    const std::string sink = c.sink >= 0 && c.sink < static_cast<int>(scene.sinks.size())
                                 ? scene.sinks[c.sink].name
                                 : std::to_string(c.sink);
    const std::string base = "removed_" + Safe(sink) + "_g" + std::to_string(c.group);
    out.push_back({base + "_bodies", static_cast<double>(c.bodies),
                   "bodies of group " + std::to_string(c.group) + " sink " + sink + " removed"});
    out.push_back({base + "_mass_kg", c.mass,
                   "their mass, kg"});
  }
  for (const FactoryReport& f : s.factories) {
    const std::string base = "factory_" + Safe(f.name);
    out.push_back({base + "_bodies", static_cast<double>(f.bodies),
                   "bodies factory " + f.name + " inserted"});
    out.push_back({base + "_mass_kg", f.mass, "their mass, kg"});
    out.push_back({base + "_short_insertions", static_cast<double>(f.short_insertions),
                   "insertion times at which its region could not take all that was due"});
  }
  for (size_t w = 0; w < s.wall_loads.size() && w < s.wall_names.size(); ++w) {
    const WallLoadTally& t = s.wall_loads[w];
    const std::string base = "wall_" + Safe(s.wall_names[w]);
    out.push_back({base + "_peak_force_N", t.peak_force,
                   "largest force on wall " + s.wall_names[w] + " at any step of the run, N"});
    out.push_back({base + "_peak_force_time_s", t.peak_force_time, "when, s (run-stage clock)"});
    out.push_back({base + "_impulse_N_s", Norm3(t.total_impulse),
                   "magnitude of the impulse on it over the run stage, N s"});
    out.push_back({base + "_peak_torque_N_m", t.peak_torque,
                   "largest torque on it about its load point, N m"});
  }
  for (size_t k = 0; k < s.terrain.size(); ++k)
    out.push_back({s.terrain[k].first, s.terrain[k].second,
                   k < s.terrain_definitions.size() ? s.terrain_definitions[k][1] : ""});
  return out;
}

std::string SceneResumeKey(const std::string& text, const Scene& scene,
                           const std::string& engine_version) {
  std::string key_text = text;
  auto add_file = [&](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    key_text += "\nfile " + path + " " + std::to_string(std::hash<std::string>{}(bytes.str()));
  };
  for (const NamedFile& f : NamedFiles(scene)) add_file(f.path);
  return "scene " + std::to_string(std::hash<std::string>{}(key_text)) + " engine " +
         engine_version;
}

}  // namespace dem::scene
