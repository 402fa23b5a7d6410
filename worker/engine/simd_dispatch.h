// Which lane widths this build compiles, for the files that build a kernel per instruction
// set (pair_forces.cc, clump_motion.cc). The generic x86-64 build (SSE2) adds AVX2 and
// AVX-512 regions (`#pragma GCC target`) and picks at run time (DEMSVC_DISPATCH_X86). A build
// that already targets AVX or wider for everything (DEMSVC_NATIVE) has one width, the widest
// its flags allow; so does a non-x86 build (2 lanes of the compiler's generic vectors), and a
// clang build (tests/fuzz: clang does not take the `#pragma GCC target` regions), which has
// the SSE2 kernel only. DEMSVC_BASE_LANES and DEMSVC_BASE_LEVEL name that base width.
#ifndef DEMSVC_WORKER_ENGINE_SIMD_DISPATCH_H_
#define DEMSVC_WORKER_ENGINE_SIMD_DISPATCH_H_

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#if defined(__x86_64__) && !defined(__AVX__) && !defined(__clang__)
#define DEMSVC_DISPATCH_X86 1
#define DEMSVC_BASE_LANES 2
#define DEMSVC_BASE_LEVEL kSse2
#elif defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
#define DEMSVC_BASE_LANES 8
#define DEMSVC_BASE_LEVEL kAvx512
#elif defined(__AVX2__)
#define DEMSVC_BASE_LANES 4
#define DEMSVC_BASE_LEVEL kAvx2
#else
#define DEMSVC_BASE_LANES 2
#define DEMSVC_BASE_LEVEL kSse2
#endif

#endif  // DEMSVC_WORKER_ENGINE_SIMD_DISPATCH_H_
