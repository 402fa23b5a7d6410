// STL meshes, ASCII and binary (worker/engine/stl_reader).
#include <cstdint>

#include "tests/fuzz/fuzz_util.h"
#include "worker/engine/stl_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dem::fuzz::WriteInput("mesh.stl", data, size);
  (void)dem::ReadStl(path, 1.0);
  return 0;
}
