// Scene files (docs/scene-format.md): the parser and its checks, STL paths resolved in a
// scratch folder of its own.
#include <cstdint>
#include <string_view>

#include "tests/fuzz/fuzz_util.h"
#include "worker/scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)dem::scene::ParseScene(text, "fuzz.json", dem::fuzz::ScratchDir());
  return 0;
}
