// Periodic boundaries along some of the axes (SimulationOptions::periodic): space repeats with
// period L = hi - lo along each, so a body leaving through hi comes back through lo with its
// velocity, and bodies near opposite faces touch through them.
//
// How the engine does it: bodies keep moving freely between neighbour-list builds; at each
// build every body whose centre of mass has left [lo, hi) is put back by a whole period (its
// spheres with it), the sphere list is built over the spheres plus "ghost" copies of those
// within one list cutoff of a periodic face (shifted by a period), and each pair found with a
// ghost is folded back into a pair of the two real spheres. The contact loop takes every
// sphere-sphere separation as its nearest image (d - L round(d / L) on each periodic axis), so
// a pair across a face is computed as any other and keeps its contact history through the
// build that wraps one of its spheres. Walls do not repeat: they act in the one box.
#ifndef DEMSVC_WORKER_ENGINE_PERIODIC_H_
#define DEMSVC_WORKER_ENGINE_PERIODIC_H_

#include <cmath>

#include "worker/engine/vec3.h"

namespace dem {

struct PeriodicBox {
  bool on[3] = {false, false, false};
  double lo[3] = {0, 0, 0}, len[3] = {0, 0, 0}, inv[3] = {0, 0, 0};

  bool any() const { return on[0] || on[1] || on[2]; }
  double shortest() const {
    double m = __builtin_inf();
    for (int a = 0; a < 3; ++a)
      if (on[a]) m = m < len[a] ? m : len[a];
    return m;
  }
  void Set(int axis, double lo_m, double hi_m) {
    on[axis] = true;
    lo[axis] = lo_m;
    len[axis] = hi_m - lo_m;
    inv[axis] = 1.0 / len[axis];
  }
  // The nearest image of a separation.
  Vec3 Image(Vec3 d) const {
    if (on[0]) d.x -= len[0] * std::round(d.x * inv[0]);
    if (on[1]) d.y -= len[1] * std::round(d.y * inv[1]);
    if (on[2]) d.z -= len[2] * std::round(d.z * inv[2]);
    return d;
  }
  // Calls f(dx, dy, dz) for the shift to every image one period away along the periodic axes
  // and their combinations (0 along the others), the zero shift first: 27 calls at most. Stops
  // at the first call that returns false, and returns false then.
  template <class F>
  bool ForEachShift(F&& f) const {
    double s[3][3];
    int n[3];
    for (int a = 0; a < 3; ++a) {
      s[a][0] = 0;
      n[a] = 1;
      if (on[a]) {
        s[a][n[a]++] = len[a];
        s[a][n[a]++] = -len[a];
      }
    }
    for (int i = 0; i < n[0]; ++i)
      for (int j = 0; j < n[1]; ++j)
        for (int k = 0; k < n[2]; ++k)
          if (!f(s[0][i], s[1][j], s[2][k])) return false;
    return true;
  }
  // The whole periods that bring point x into [lo, hi) on the periodic axes (0 on the others).
  Vec3 WrapShift(Vec3 x) const {
    Vec3 s{0, 0, 0};
    if (on[0]) s.x = -len[0] * std::floor((x.x - lo[0]) * inv[0]);
    if (on[1]) s.y = -len[1] * std::floor((x.y - lo[1]) * inv[1]);
    if (on[2]) s.z = -len[2] * std::floor((x.z - lo[2]) * inv[2]);
    return s;
  }
};

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_PERIODIC_H_
