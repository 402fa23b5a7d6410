// Engine::PairForces: the sphere-sphere contact loop (pair_loop-inl.h), compiled for SSE2
// (2 lanes, any x86-64), AVX2 (4) and AVX-512 (8), the widest the CPU has chosen at run time.
// The three give the same bits: each lane is IEEE arithmetic without FMA contraction (this
// file is built with -ffp-contract=off) and contacts are applied in the same order.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "worker/engine/engine.h"
#include "worker/engine/simd_dispatch.h"

#define DEMSVC_LANES DEMSVC_BASE_LANES
#define DEMSVC_SIMD_NS simd_base
#include "worker/engine/lanes-inl.h"
#include "worker/engine/hertz_mindlin_lanes-inl.h"
#include "worker/engine/pair_loop-inl.h"
#undef DEMSVC_LANES
#undef DEMSVC_SIMD_NS

#if defined(DEMSVC_DISPATCH_X86)
#pragma GCC push_options
#pragma GCC target("avx2")
#define DEMSVC_LANES 4
#define DEMSVC_SIMD_NS simd4
#include "worker/engine/lanes-inl.h"
#include "worker/engine/hertz_mindlin_lanes-inl.h"
#include "worker/engine/pair_loop-inl.h"
#undef DEMSVC_LANES
#undef DEMSVC_SIMD_NS
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq,avx512vl")
#define DEMSVC_LANES 8
#define DEMSVC_SIMD_NS simd8
#include "worker/engine/lanes-inl.h"
#include "worker/engine/hertz_mindlin_lanes-inl.h"
#include "worker/engine/pair_loop-inl.h"
#undef DEMSVC_LANES
#undef DEMSVC_SIMD_NS
#pragma GCC pop_options
#endif

namespace dem {

bool SimdAvailable(SimdLevel level) {
  if (level == SimdLevel::kAuto || level == SimdLevel::DEMSVC_BASE_LEVEL) return true;
#if defined(DEMSVC_DISPATCH_X86)
  __builtin_cpu_init();
  if (level == SimdLevel::kAvx2) return __builtin_cpu_supports("avx2");
  if (level == SimdLevel::kAvx512)
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512vl");
#endif
  return false;
}

SimdLevel BestSimd() {
  for (SimdLevel l : {SimdLevel::kAvx512, SimdLevel::kAvx2})
    if (SimdAvailable(l)) return l;
  return SimdLevel::DEMSVC_BASE_LEVEL;
}

const char* SimdName(SimdLevel level) {
  switch (level) {
    case SimdLevel::kAuto: return "auto";
    case SimdLevel::kSse2: return "sse2";
    case SimdLevel::kAvx2: return "avx2";
    case SimdLevel::kAvx512: return "avx512";
  }
  return "?";
}

int SimdLanes(SimdLevel level) {
  switch (level) {
    case SimdLevel::kAvx2: return 4;
    case SimdLevel::kAvx512: return 8;
    case SimdLevel::kAuto: return SimdLanes(BestSimd());
    case SimdLevel::kSse2: return 2;
  }
  return 2;
}

void Engine::PairForces() {
  int (*thread_pass)(Engine&, int) = simd_base::ThreadPairForces;
#if defined(DEMSVC_DISPATCH_X86)
  if (simd == SimdLevel::kAvx2) thread_pass = simd4::ThreadPairForces;
  if (simd == SimdLevel::kAvx512) thread_pass = simd8::ThreadPairForces;
#endif
  int contacts = 0;
#pragma omp parallel num_threads(threads) reduction(+ : contacts)
  {
    const int tid = omp_get_thread_num();
    contacts = thread_pass(*this, tid);
#pragma omp barrier
    // The buffered entries into the main arrays, each sphere by the thread that owns it, the
    // buffers in thread order (a fixed order of additions: the same bits at every run).
    if (threads > 1) {
      const int i0 = thread_begin[tid], i1 = thread_begin[tid + 1];
      for (int t = 0; t < threads; ++t) {
        if (t == tid) continue;  // a thread buffers only partners it does not own
        const SphereLoad* b = buf[t].data();
        for (int q : buf_touched[t]) {
          if (q < i0 || q >= i1) continue;
          s.load[q].f += b[q].f;
          s.load[q].t += b[q].t;
        }
      }
#pragma omp barrier
      for (int q : buf_touched[tid]) {
        buf[tid][q] = SphereLoad{};
        buf_flag[tid][q] = 0;
      }
      buf_touched[tid].clear();
    }
  }
  last_contacts = contacts;
}

}  // namespace dem
