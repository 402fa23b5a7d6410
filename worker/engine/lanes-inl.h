// Lanes: kLanes doubles processed by one instruction (GCC vector extensions), and the few
// operations the contact kernel needs beyond + - * /, each with a scalar overload so that one
// template serves a lone contact and kLanes contacts. Lane-wise IEEE arithmetic: a lane gives
// the same bits as the scalar instantiation fed the same numbers, whatever kLanes (no FMA
// contraction: pair_forces.cc is built with -ffp-contract=off).
//
// No include guard: pair_forces.cc includes this once per instruction set, each time inside a
// `#pragma GCC target` region with DEMSVC_LANES (2, 4 or 8) and DEMSVC_SIMD_NS (a namespace
// of its own) defined, so that the wide code of one set never stands in for another's: the
// inline functions here have one definition per namespace, compiled for that set only.
// <immintrin.h> must be included before the first region.
#if !defined(DEMSVC_LANES) || !defined(DEMSVC_SIMD_NS)
#error "define DEMSVC_LANES and DEMSVC_SIMD_NS before including lanes-inl.h"
#endif

namespace dem {
namespace DEMSVC_SIMD_NS {

inline constexpr int kLanes = DEMSVC_LANES;

using Pack = double __attribute__((vector_size(8 * kLanes)));
using Mask = decltype(Pack{} < Pack{});  // lanes of all ones (true) or zeros (false)

inline Pack Splat(double v) { return Pack{} + v; }

inline double Sqrt(double v) { return std::sqrt(v); }
[[gnu::always_inline]] inline Pack Sqrt(Pack v) {
#if DEMSVC_LANES == 2
  return reinterpret_cast<Pack>(_mm_sqrt_pd(reinterpret_cast<__m128d>(v)));
#elif DEMSVC_LANES == 4
  return reinterpret_cast<Pack>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(v)));
#elif DEMSVC_LANES == 8
  // (the masked form with every lane on: _mm512_sqrt_pd's undefined pass-through operand
  // trips -Wmaybe-uninitialized in GCC 12's header)
  const __m512d x = reinterpret_cast<__m512d>(v);
  return reinterpret_cast<Pack>(_mm512_mask_sqrt_pd(x, 0xFF, x));
#else
#error "DEMSVC_LANES must be 2, 4 or 8"
#endif
}

inline double Select(bool m, double a, double b) { return m ? a : b; }
inline Pack Select(Mask m, Pack a, Pack b) { return m ? a : b; }
inline double Select(bool m, double a, int b) { return m ? a : static_cast<double>(b); }
inline Pack Select(Mask m, Pack a, int b) { return m ? a : Splat(b); }

inline double Max0(double v) { return v > 0.0 ? v : 0.0; }
inline Pack Max0(Pack v) { return v > 0.0 ? v : Pack{}; }

inline bool Any(bool m) { return m; }
inline bool Any(Mask m) {
  bool any = false;
  for (int l = 0; l < kLanes; ++l) any |= m[l] != 0;
  return any;
}

// A 3-vector of lanes (or of one double).
template <class T>
struct V3 {
  T x, y, z;
};
template <class T>
inline V3<T> operator+(V3<T> a, V3<T> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T>
inline V3<T> operator-(V3<T> a, V3<T> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T, class S>
inline V3<T> operator*(S s, V3<T> a) { return {s * a.x, s * a.y, s * a.z}; }
template <class T>
inline V3<T>& operator+=(V3<T>& a, V3<T> b) { return a = a + b; }
template <class T>
inline V3<T>& operator-=(V3<T>& a, V3<T> b) { return a = a - b; }
template <class T>
inline T Dot(V3<T> a, V3<T> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T>
inline V3<T> Cross(V3<T> a, V3<T> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

}  // namespace DEMSVC_SIMD_NS
}  // namespace dem
