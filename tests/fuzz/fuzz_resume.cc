// The scene runner's resume points (resume_state.bin in a run's folder).
#include <cstdint>

#include "tests/fuzz/fuzz_util.h"
#include "worker/scene/runner.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  dem::fuzz::WriteInput("resume_state.bin", data, size);
  (void)dem::scene::ReadResumePoint(dem::fuzz::ScratchDir());
  return 0;
}
