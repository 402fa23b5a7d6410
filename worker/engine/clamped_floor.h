// floor(v) as a grid index of type T, clamped to +-limit (NaN to the lower end): converting a
// double past the type's range is undefined behaviour, and a blown-up or corrupt state has
// such coordinates (found by tests/fuzz). Clamped spheres share the outermost cells, which
// costs time, never a missed pair.
#ifndef DEMSVC_WORKER_ENGINE_CLAMPED_FLOOR_H_
#define DEMSVC_WORKER_ENGINE_CLAMPED_FLOOR_H_

#include <cmath>

namespace dem {

template <class T>
inline T ClampedFloor(double v, double limit) {
  const double f = std::floor(v);
  if (!(f > -limit)) return static_cast<T>(-limit);
  if (!(f < limit)) return static_cast<T>(limit);
  return static_cast<T>(f);
}

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_CLAMPED_FLOOR_H_
