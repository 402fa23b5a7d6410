// Lanes: kLanes doubles processed by one instruction (GCC vector extensions; SSE2 on the
// generic x86-64 build, AVX with -march=native), and the few operations the contact kernel
// needs beyond + - * /, each with a scalar overload so that one template serves a lone contact
// and kLanes contacts. Lane-wise IEEE arithmetic: a lane gives the same bits as the scalar
// instantiation fed the same numbers (the compiler's FMA contraction aside, which the generic
// build does not have).
#ifndef DEMSVC_WORKER_ENGINE_LANES_H_
#define DEMSVC_WORKER_ENGINE_LANES_H_

#include <cmath>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace dem {

#if defined(__AVX__)
inline constexpr int kLanes = 4;
#else
inline constexpr int kLanes = 2;
#endif

using Pack = double __attribute__((vector_size(8 * kLanes)));
using Mask = decltype(Pack{} < Pack{});  // lanes of all ones (true) or zeros (false)

inline Pack Splat(double v) { return Pack{} + v; }

inline double Sqrt(double v) { return std::sqrt(v); }
inline Pack Sqrt(Pack v) {
#if defined(__AVX__)
  return reinterpret_cast<Pack>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(v)));
#elif defined(__SSE2__)
  return reinterpret_cast<Pack>(_mm_sqrt_pd(reinterpret_cast<__m128d>(v)));
#else
  Pack r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(v[l]);
  return r;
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

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_LANES_H_
