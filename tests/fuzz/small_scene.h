// A small scene (20 four-sphere clumps and 20 spheres on a floor, a sink) for the targets
// that need a simulation to read a state into.
#ifndef DEMSVC_TESTS_FUZZ_SMALL_SCENE_H_
#define DEMSVC_TESTS_FUZZ_SMALL_SCENE_H_

#include <cstdlib>

#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"

namespace dem::fuzz {

inline constexpr const char* kSmallScene = R"({
  "materials": [{"name": "m", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "templates": [
    {"name": "ball", "material": "m", "sphere": {"radius": 0.004}},
    {"name": "tet", "material": "m", "spheres": [
      {"center": [0.002, 0.002, 0.002], "radius": 0.003},
      {"center": [-0.002, -0.002, 0.002], "radius": 0.003},
      {"center": [-0.002, 0.002, -0.002], "radius": 0.003},
      {"center": [0.002, -0.002, -0.002], "radius": 0.003}]}
  ],
  "walls": [{"name": "floor", "type": "plane", "material": "m", "point": [0, 0, 0],
             "normal": [0, 0, 1]}],
  "sinks": [{"name": "below", "type": "half_space", "point": [0, 0, -0.1], "normal": [0, 0, 1]}],
  "insertion": [
    {"name": "balls", "template": "ball", "count": 20, "seed": 3,
     "region": {"lo": [-0.05, -0.05, 0.01], "hi": [0.05, 0.05, 0.06]}},
    {"name": "tets", "template": "tet", "count": 20, "seed": 4,
     "region": {"lo": [-0.05, -0.05, 0.07], "hi": [0.05, 0.05, 0.12]}}
  ],
  "stages": {"run": {"time": 0.01}}
})";

inline const scene::Scene& SmallScene() {
  static const scene::Scene s = [] {
    Result<scene::Scene> p = scene::ParseScene(kSmallScene, "small.json", ".");
    if (!p.ok()) std::abort();
    return *p;
  }();
  return s;
}

}  // namespace dem::fuzz

#endif  // DEMSVC_TESTS_FUZZ_SMALL_SCENE_H_
