// Scene files (docs/scene-format.md): the parser and its checks, STL paths resolved in a
// scratch folder of its own; one scene in 64 that parses is then built up to its first body (the
// templates' mass properties, the walls and meshes, the sinks and the size check that
// refuses what no worker could hold) and stopped there by the cancel hook, before any
// placement or stepping.
#include <cstdint>
#include <string_view>

#include "tests/fuzz/fuzz_util.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto scene = dem::scene::ParseScene(text, "fuzz.json", dem::fuzz::ScratchDir());
  // One parsed scene in 64 (by a hash of its bytes, so a crash replays) is built: a build
  // prepares every template's mass properties, about 0.5 s under the sanitizers, and building
  // all of them ran 28 inputs in CI's 15 s against the parser's ~150,000.
  uint32_t h = 2166136261u;
  for (size_t k = 0; k < size; ++k) h = (h ^ data[k]) * 16777619u;
  if (scene.ok() && (h & 63u) == 0)
    (void)dem::scene::BuildSimulation(*scene, {}, [] { return true; });
  return 0;
}
