// One step of kLanes clumps at once: kick, drift and the free rotation (DESIGN §3's symmetric
// splitting x(h/2) y(h/2) z(h) y(h/2) x(h/2)), each lane the same IEEE operations in the same
// order as MoveClump (clump_motion.cc), so a lane gives its bits. The rotation of a clump is a
// chain of five dependent rotations (about 400 cycles of latency and little else): one clump
// at a time left the core waiting; kLanes chains side by side fill it.
//
// No include guard: clump_motion.cc includes this once per instruction set, after
// lanes-inl.h, inside the same `#pragma GCC target` region and DEMSVC_SIMD_NS.
#if !defined(DEMSVC_LANES) || !defined(DEMSVC_SIMD_NS)
#error "define DEMSVC_LANES and DEMSVC_SIMD_NS before including clump_motion-inl.h"
#endif

namespace dem {
namespace DEMSVC_SIMD_NS {

inline Pack Abs(Pack v) { return v < 0.0 ? -v : v; }

// A quaternion of lanes, Eigen's order of storage (x, y, z, w).
struct QLanes {
  Pack x, y, z, w;
};

// Eigen's Quaternion::toRotationMatrix, term for term.
struct MLanes {
  Pack m[3][3];
};
inline MLanes ToMatrix(const QLanes& q) {
  const Pack tx = 2.0 * q.x, ty = 2.0 * q.y, tz = 2.0 * q.z;
  const Pack twx = tx * q.w, twy = ty * q.w, twz = tz * q.w;
  const Pack txx = tx * q.x, txy = ty * q.x, txz = tz * q.x;
  const Pack tyy = ty * q.y, tyz = tz * q.y, tzz = tz * q.z;
  MLanes r;
  r.m[0][0] = 1.0 - (tyy + tzz);
  r.m[0][1] = txy - twz;
  r.m[0][2] = txz + twy;
  r.m[1][0] = txy + twz;
  r.m[1][1] = 1.0 - (txx + tzz);
  r.m[1][2] = tyz - twx;
  r.m[2][0] = txz - twy;
  r.m[2][1] = tyz + twx;
  r.m[2][2] = 1.0 - (txx + tyy);
  return r;
}

// MoveClump's RotateAboutBodyAxis without its sin/cos branch: false (and nothing to use)
// when some lane's |phi / 2| is 0.1 or more, or not a number.
template <int K>
[[gnu::always_inline]] inline bool RotateLanes(Pack h, const V3<Pack>& inv, V3<Pack>& lb,
                                               QLanes& q) {
  const Pack lk = K == 0 ? lb.x : (K == 1 ? lb.y : lb.z);
  const Pack ik = K == 0 ? inv.x : (K == 1 ? inv.y : inv.z);
  const Pack phi = h * lk * ik;
  const Pack x = 0.5 * phi;
  const Pack ax = Abs(x);
  const Pack x2 = x * x;
  Pack ch = 1 - x2 * (0.5 - x2 * (1.0 / 24));
  Pack sh = x * (1 - x2 * (1.0 / 6 - x2 * (1.0 / 120)));
  const Mask small = ax < 4e-3;
  if (Any(!small)) {
    if (Any(!(ax < 0.1))) return false;
    const Pack chl = 1 - x2 / 2 * (1 - x2 / 12 * (1 - x2 / 30 * (1 - x2 / 56 * (1 - x2 / 90))));
    const Pack shl = x * (1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72))));
    ch = Select(small, ch, chl);
    sh = Select(small, sh, shl);
  }
  const Pack cp = 1 - 2 * sh * sh, sp = 2 * sh * ch;
  if (K == 0) {
    const Pack y = cp * lb.y + sp * lb.z, z = -sp * lb.y + cp * lb.z;
    lb.y = y;
    lb.z = z;
  } else if (K == 1) {
    const Pack z = cp * lb.z + sp * lb.x, xx = -sp * lb.z + cp * lb.x;
    lb.z = z;
    lb.x = xx;
  } else {
    const Pack xx = cp * lb.x + sp * lb.y, y = -sp * lb.x + cp * lb.y;
    lb.x = xx;
    lb.y = y;
  }
  const Pack w = q.w, a = q.x, b = q.y, c = q.z;
  if (K == 0) {
    q = {a * ch + w * sh, b * ch + c * sh, c * ch - b * sh, w * ch - a * sh};
  } else if (K == 1) {
    q = {a * ch - c * sh, b * ch + w * sh, c * ch + a * sh, w * ch - b * sh};
  } else {
    q = {a * ch + b * sh, b * ch - a * sh, c * ch + w * sh, w * ch - c * sh};
  }
  return true;
}

inline V3<Pack> GatherV3(const Vec3* v) {
  V3<Pack> out;
  for (int l = 0; l < kLanes; ++l) {
    out.x[l] = v[l].x;
    out.y[l] = v[l].y;
    out.z[l] = v[l].z;
  }
  return out;
}
inline void ScatterV3(const V3<Pack>& in, Vec3* v) {
  for (int l = 0; l < kLanes; ++l) v[l] = {in.x[l], in.y[l], in.z[l]};
}

// Clumps k .. k + kLanes - 1 by one step, as MoveClump does each; their rotation matrices
// (after the step) into rot[0 .. kLanes). False, with nothing written, when a lane's rotation
// needs MoveClump's sin/cos branch: the caller moves those clumps one at a time.
inline bool MoveClumpLanes(ClumpArrays& c, long k, const ClumpStep& p, Eigen::Matrix3d* rot) {
  const Pack h = Splat(p.h), dt = Splat(p.dt), hd = Splat(p.hd);
  const V3<Pack> grav{Splat(p.grav.x), Splat(p.grav.y), Splat(p.grav.z)};
  Pack inv_m;
  QLanes q;
  for (int l = 0; l < kLanes; ++l) {
    inv_m[l] = c.mass[k + l];
    const Eigen::Quaterniond& ql = c.q[k + l];
    q.x[l] = ql.x();
    q.y[l] = ql.y();
    q.z[l] = ql.z();
    q.w[l] = ql.w();
  }
  inv_m = 1.0 / inv_m;
  const V3<Pack> f = GatherV3(&c.f[k]), t = GatherV3(&c.t[k]);
  V3<Pack> v = GatherV3(&c.v[k]), am = GatherV3(&c.ang_mom[k]), x = GatherV3(&c.x[k]);
  const V3<Pack> in = GatherV3(&c.inertia[k]);
  v += h * (inv_m * f + grav);
  am += h * t;
  x += dt * v;
  // lb = R^T L, R from q before the rotation.
  const MLanes r0 = ToMatrix(q);
  V3<Pack> lb{r0.m[0][0] * am.x + r0.m[1][0] * am.y + r0.m[2][0] * am.z,
              r0.m[0][1] * am.x + r0.m[1][1] * am.y + r0.m[2][1] * am.z,
              r0.m[0][2] * am.x + r0.m[1][2] * am.y + r0.m[2][2] * am.z};
  const V3<Pack> inv{1.0 / in.x, 1.0 / in.y, 1.0 / in.z};
  if (!RotateLanes<0>(hd, inv, lb, q) || !RotateLanes<1>(hd, inv, lb, q) ||
      !RotateLanes<2>(dt, inv, lb, q) || !RotateLanes<1>(hd, inv, lb, q) ||
      !RotateLanes<0>(hd, inv, lb, q))
    return false;
  // Eigen's normalize: the squared norm summed as its SSE2/AVX reduction of (x, y, z, w)
  // does, then each coefficient divided by the root.
  const Pack n = Sqrt((q.x * q.x + q.z * q.z) + (q.y * q.y + q.w * q.w));
  q = {q.x / n, q.y / n, q.z / n, q.w / n};
  const MLanes r = ToMatrix(q);
  const V3<Pack> wb{lb.x * inv.x, lb.y * inv.y, lb.z * inv.z};
  const V3<Pack> w{r.m[0][0] * wb.x + r.m[0][1] * wb.y + r.m[0][2] * wb.z,
                   r.m[1][0] * wb.x + r.m[1][1] * wb.y + r.m[1][2] * wb.z,
                   r.m[2][0] * wb.x + r.m[2][1] * wb.y + r.m[2][2] * wb.z};
  ScatterV3(v, &c.v[k]);
  ScatterV3(am, &c.ang_mom[k]);
  ScatterV3(x, &c.x[k]);
  ScatterV3(w, &c.w[k]);
  for (int l = 0; l < kLanes; ++l) {
    c.q[k + l] = Eigen::Quaterniond(q.w[l], q.x[l], q.y[l], q.z[l]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rot[l](i, j) = r.m[i][j][l];
  }
  return true;
}

}  // namespace DEMSVC_SIMD_NS
}  // namespace dem
