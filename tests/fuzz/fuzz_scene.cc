// Scene files (docs/scene-format.md): the parser and its checks, STL paths resolved in a
// scratch folder of its own; a scene that parses is then built up to its first body (the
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
  if (scene.ok()) (void)dem::scene::BuildSimulation(*scene, {}, [] { return true; });
  return 0;
}
