// Clump motion for one step: MoveClump (one clump) and its lane kernels (clump_motion-inl.h,
// kLanes clumps at once), compiled for SSE2, AVX2 and AVX-512 like the contact loop and, like
// it, with -ffp-contract=off: every lane is the IEEE arithmetic of MoveClump, so which kernel
// moves a clump, and how many clumps it takes at once, never changes its bits.
#include <cmath>

#include "worker/engine/engine.h"
#include "worker/engine/simd_dispatch.h"

#define DEMSVC_LANES DEMSVC_BASE_LANES
#define DEMSVC_SIMD_NS simd_base
#include "worker/engine/lanes-inl.h"
#include "worker/engine/clump_motion-inl.h"
#undef DEMSVC_LANES
#undef DEMSVC_SIMD_NS

#if defined(DEMSVC_DISPATCH_X86)
#pragma GCC push_options
#pragma GCC target("avx2")
#define DEMSVC_LANES 4
#define DEMSVC_SIMD_NS simd4
#include "worker/engine/lanes-inl.h"
#include "worker/engine/clump_motion-inl.h"
#undef DEMSVC_LANES
#undef DEMSVC_SIMD_NS
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq,avx512vl")
#define DEMSVC_LANES 8
#define DEMSVC_SIMD_NS simd8
#include "worker/engine/lanes-inl.h"
#include "worker/engine/clump_motion-inl.h"
#undef DEMSVC_LANES
#undef DEMSVC_SIMD_NS
#pragma GCC pop_options
#endif

namespace dem {
namespace {

// Rotates body-frame angular momentum `lb` and orientation `q` by the exact flow of the
// sub-Hamiltonian L_k^2 / 2 I_k over time h: a rotation about body axis k by phi = h L_k / I_k
// (`inv_inertia` holds the 1 / I_k).
inline void RotateAboutBodyAxis(int k, double h, const Vec3& inv_inertia, Vec3& lb,
                                Eigen::Quaterniond& q) {
  const double lk = k == 0 ? lb.x : (k == 1 ? lb.y : lb.z);
  const double ik = k == 0 ? inv_inertia.x : (k == 1 ? inv_inertia.y : inv_inertia.z);
  const double phi = h * lk * ik;
  // cos and sin of phi/2 (for the quaternion) and, by the double-angle formulas, of phi. The
  // angle is tiny in a time step (|w| dt << 1): Taylor series are exact to rounding and far
  // cheaper than sincos (8 % of a clump flow step). Below |phi/2| = 4e-3 (|w| < 800 rad/s at
  // dt = 1e-5 s) the first omitted terms, x^6/720 and x^7/5040, are under 6e-18 of the value,
  // and the short series with constant multipliers (x2 / 12 etc. are divisions: GCC may not
  // turn them into products) shortens the dependent chain of a step's five rotations; below
  // 0.1, terms to x^9.
  const double x = 0.5 * phi;
  double ch, sh;
  if (std::abs(x) < 4e-3) {
    const double x2 = x * x;
    ch = 1 - x2 * (0.5 - x2 * (1.0 / 24));
    sh = x * (1 - x2 * (1.0 / 6 - x2 * (1.0 / 120)));
  } else if (std::abs(x) < 0.1) {
    const double x2 = x * x;
    ch = 1 - x2 / 2 * (1 - x2 / 12 * (1 - x2 / 30 * (1 - x2 / 56 * (1 - x2 / 90))));
    sh = x * (1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72))));
  } else {
    ch = std::cos(x);
    sh = std::sin(x);
  }
  const double cp = 1 - 2 * sh * sh, sp = 2 * sh * ch;
  // lb <- Rot_k(-phi) lb
  if (k == 0) {
    const double y = cp * lb.y + sp * lb.z, z = -sp * lb.y + cp * lb.z;
    lb.y = y;
    lb.z = z;
  } else if (k == 1) {
    const double z = cp * lb.z + sp * lb.x, x = -sp * lb.z + cp * lb.x;
    lb.z = z;
    lb.x = x;
  } else {
    const double x = cp * lb.x + sp * lb.y, y = -sp * lb.x + cp * lb.y;
    lb.x = x;
    lb.y = y;
  }
  // q <- q * (ch, sh e_k): the product with a quaternion of one imaginary part, written out
  // (Eigen's general product spends 16 multiplications where 8 give the same bits: the terms
  // it adds for the zero parts are exact zeros).
  const double w = q.w(), a = q.x(), b = q.y(), c = q.z();
  if (k == 0) {
    q = Eigen::Quaterniond(w * ch - a * sh, a * ch + w * sh, b * ch + c * sh, c * ch - b * sh);
  } else if (k == 1) {
    q = Eigen::Quaterniond(w * ch - b * sh, a * ch - c * sh, b * ch + w * sh, c * ch + a * sh);
  } else {
    q = Eigen::Quaterniond(w * ch - c * sh, a * ch + b * sh, b * ch - a * sh, c * ch + w * sh);
  }
}

}  // namespace

void MoveClump(ClumpArrays& c, long k, const ClumpStep& p, Eigen::Matrix3d* rot) {
  c.v[k] += p.h * ((1.0 / c.mass[k]) * c.f[k] + p.grav);
  c.ang_mom[k] += p.h * c.t[k];
  c.x[k] += p.dt * c.v[k];
  // Free rotation over dt by the symmetric splitting x(h/2) y(h/2) z(h) y(h/2) x(h/2).
  Eigen::Quaterniond q = c.q[k];
  Vec3 lb = RotateT(q.toRotationMatrix(), c.ang_mom[k]);
  const Vec3 in = c.inertia[k];
  const Vec3 inv{1.0 / in.x, 1.0 / in.y, 1.0 / in.z};
  RotateAboutBodyAxis(0, p.hd, inv, lb, q);
  RotateAboutBodyAxis(1, p.hd, inv, lb, q);
  RotateAboutBodyAxis(2, p.dt, inv, lb, q);
  RotateAboutBodyAxis(1, p.hd, inv, lb, q);
  RotateAboutBodyAxis(0, p.hd, inv, lb, q);
  q.normalize();
  c.q[k] = q;
  *rot = q.toRotationMatrix();
  c.w[k] = Rotate(*rot, {lb.x * inv.x, lb.y * inv.y, lb.z * inv.z});
}

MoveClumpLanesFn ClumpLanes(SimdLevel level, int* lanes) {
#if defined(DEMSVC_DISPATCH_X86)
  if (level == SimdLevel::kAvx2) {
    *lanes = 4;
    return simd4::MoveClumpLanes;
  }
  if (level == SimdLevel::kAvx512) {
    *lanes = 8;
    return simd8::MoveClumpLanes;
  }
#endif
  (void)level;
  *lanes = DEMSVC_BASE_LANES;
  return simd_base::MoveClumpLanes;
}

}  // namespace dem
