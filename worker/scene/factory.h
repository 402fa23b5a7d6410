// The scene's factories at run time (scene.h, Factory): at each insertion time, the bodies due
// by the factory's rate are drawn, placed in its region clear of every body and wall present,
// and added to the simulation; what does not fit is due again at the next insertion.
#ifndef DEMSVC_WORKER_SCENE_FACTORY_H_
#define DEMSVC_WORKER_SCENE_FACTORY_H_

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"
#include "worker/engine/simulation.h"
#include "worker/scene/scene.h"

namespace dem::scene {

// What one factory has done (summary.json's `factories`).
struct FactoryReport {
  std::string name;
  long insertions = 0;        // insertion times reached
  long short_insertions = 0;  // of them, those where the region could not take all that was due
  long bodies = 0;            // inserted
  double mass = 0;            // kg inserted
  long asked_bodies = 0;      // due by the last insertion (rate factories)
  double asked_mass = 0;      // kg due by the last insertion (mass_rate factories)
};

class Factories {
 public:
  // Prepares every template the scene's factories can insert (their size classes included) in
  // `sim`, in a fixed order, so that a resumed run has the same ones. InvalidArgument when a
  // region cannot hold one of its templates.
  static Result<std::unique_ptr<Factories>> Make(const Scene& scene, Simulation* sim);

  bool empty() const { return f_.empty(); }
  // Some factory has insertion times still to come (one without an end always has): the run
  // does not stop at rest meanwhile.
  bool active() const;
  // After a run-stage step ending at run time `t` (s): the insertions due by then. Messages
  // about a region too full go to `progress` (if not null).
  Status Update(double t, Simulation& sim, FILE* progress);
  std::vector<FactoryReport> reports() const;

  // The factories' position, for a resume point, and back.
  std::string Encode() const;
  Status Decode(std::string_view bytes);

 private:
  struct Component {
    int scene_template = 0;
    int material = 0;
    int group = 0;
    double mass_fraction = 1;
    double unit_mass = 0, unit_diameter = 0;  // the unscaled template's
    // With a size distribution, the mean body mass (kg): a mass rate becomes a body rate, so
    // that each insertion's few bodies are drawn by number and the sizes keep the law (by
    // mass, each small batch dropped the body that overshot: the large ones, nearly always).
    double mean_mass = 0;
    std::map<double, int> class_template;     // scale -> engine template (1 -> the scene's)
    long inserted = 0;
    double inserted_mass = 0;
  };
  struct State {
    const Factory* spec = nullptr;
    std::vector<Component> comps;
    FactoryReport report;
    long next = 0;  // index of the next insertion time
  };
  Status Insert(State& f, long k, double t, Simulation& sim, FILE* progress);
  const Scene* scene_ = nullptr;
  std::vector<State> f_;
};

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_FACTORY_H_
