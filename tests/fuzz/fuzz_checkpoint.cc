// Engine checkpoints (Simulation::LoadCheckpoint) read into the small scene's simulation; a
// state that loads must also step. The simulation is built once (its clump's mass properties
// take a second to integrate under the sanitizers) and reused: a load replaces the whole state
// or, refused, leaves it as it was.
#include <cstdint>

#include "tests/fuzz/fuzz_util.h"
#include "tests/fuzz/small_scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static dem::scene::BuiltScene* built = [] {
    dem::Result<dem::scene::BuiltScene> b =
        dem::scene::BuildSimulation(dem::fuzz::SmallScene(), {.threads = 1});
    if (!b.ok()) std::abort();
    return new dem::scene::BuiltScene(std::move(*b));
  }();
  const std::string path = dem::fuzz::WriteInput("state.ckpt", data, size);
  if (built->sim->LoadCheckpoint(path).ok()) built->sim->Run(3);
  return 0;
}
