// The clump lane kernels (clump_motion-inl.h) against MoveClump, one clump at a time: every
// width gives MoveClump's bits for every clump it takes, and takes none whose rotation needs
// MoveClump's sin/cos branch. MoveClump itself is checked against theory by the conservation
// and friction tests (a torque-free clump keeps its angular momentum and energy).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "worker/engine/engine.h"

namespace dem {
namespace {

// `n` clumps spinning with |w| up to `w_max` rad/s (random axes), random loads.
ClumpArrays RandomClumps(int n, double w_max, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.5, 2.0);
  ClumpArrays c;
  for (int k = 0; k < n; ++k) {
    const Vec3 in{1e-6 * pos(rng), 2e-6 * pos(rng), 3e-6 * pos(rng)};
    Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
    q.normalize();
    // L = R I w_body for a body-frame w of about w_max.
    const Vec3 wb{w_max * u(rng), w_max * u(rng), w_max * u(rng)};
    const Vec3 lb{in.x * wb.x, in.y * wb.y, in.z * wb.z};
    c.x.push_back({u(rng), u(rng), u(rng)});
    c.v.push_back({u(rng), u(rng), u(rng)});
    c.w.push_back({});
    c.ang_mom.push_back(Rotate(q.toRotationMatrix(), lb));
    c.f.push_back({1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng)});
    c.t.push_back({1e-7 * u(rng), 1e-7 * u(rng), 1e-7 * u(rng)});
    c.q.push_back(q);
    c.inertia.push_back(in);
    c.mass.push_back(1e-3 * pos(rng));
    c.first_sphere.push_back(4 * k);
    c.num_spheres.push_back(4);
    c.body.push_back(k);
  }
  return c;
}

bool SameBits(const void* a, const void* b, size_t n) { return std::memcmp(a, b, n) == 0; }

// Whether clump k of a and b hold the same bits in every field a step writes.
bool SameClump(const ClumpArrays& a, const ClumpArrays& b, int k) {
  return SameBits(&a.x[k], &b.x[k], sizeof(Vec3)) && SameBits(&a.v[k], &b.v[k], sizeof(Vec3)) &&
         SameBits(&a.w[k], &b.w[k], sizeof(Vec3)) &&
         SameBits(&a.ang_mom[k], &b.ang_mom[k], sizeof(Vec3)) &&
         SameBits(a.q[k].coeffs().data(), b.q[k].coeffs().data(), 4 * sizeof(double));
}

std::vector<SimdLevel> Levels() {
  std::vector<SimdLevel> out;
  for (SimdLevel l : {SimdLevel::kSse2, SimdLevel::kAvx2, SimdLevel::kAvx512})
    if (SimdAvailable(l)) out.push_back(l);
  return out;
}

const ClumpStep kStep{1e-5, 1e-5, 0.5e-5, {0.0, 0.0, -9.81}};

// w_max 100 rad/s: |phi / 2| = |w| dt / 2 up to 1e-3 (the short series); 2e3: up to 0.02
// (both series, mixed within a group); 3e4: as 2e3 but clumps 2 and 20 spin at 3e4 rad/s
// about each body axis (|w| dt / 2 = 0.26: they need sin and cos, so the groups holding them
// are refused at every width and the others taken; at 3e4 for all clumps every group of 8
// held one).
TEST(ClumpMotionTest, EveryWidthGivesMoveClumpsBits) {
  for (double w_max : {100.0, 2e3, 3e4}) {
    const int n = 37;  // not a multiple of any width: the tail goes one at a time
    ClumpArrays start = RandomClumps(n, std::min(w_max, 2e3), 7);
    if (w_max > 1e4) {
      for (int k : {2, 20}) {
        const Vec3 in = start.inertia[k];
        start.ang_mom[k] = Rotate(start.q[k].toRotationMatrix(),
                                  Vec3{in.x * w_max, -in.y * w_max, in.z * w_max});
      }
    }
    ClumpArrays ref = start;
    std::vector<Eigen::Matrix3d> ref_rot(n);
    for (int k = 0; k < n; ++k) MoveClump(ref, k, kStep, &ref_rot[k]);
    for (SimdLevel level : Levels()) {
      int lanes = 0;
      const MoveClumpLanesFn kernel = ClumpLanes(level, &lanes);
      ASSERT_GE(lanes, 2);
      ASSERT_LE(lanes, 8);
      ClumpArrays got = start;
      int taken = 0, refused = 0;
      for (int k0 = 0; k0 + lanes <= n; k0 += lanes) {
        Eigen::Matrix3d rot[8];
        ClumpArrays before = got;
        if (!kernel(got, k0, kStep, rot)) {
          ++refused;
          for (int k = k0; k < k0 + lanes; ++k)
            EXPECT_TRUE(SameClump(got, before, k)) << "a refused group was written, clump " << k;
          // Some clump of the group needs the sin/cos branch: |w| dt / 2 of 0.1 or more
          // somewhere in the splitting, so at least 0.05 rad per half step at the start.
          double w_top = 0;
          for (int k = k0; k < k0 + lanes; ++k) {
            const Vec3 lb = RotateT(start.q[k].toRotationMatrix(), start.ang_mom[k]);
            const Vec3 in = start.inertia[k];
            w_top = std::max({w_top, std::abs(lb.x / in.x), std::abs(lb.y / in.y),
                              std::abs(lb.z / in.z)});
          }
          EXPECT_GT(w_top * kStep.hd, 0.05) << "refused a group that needs no sin/cos";
          continue;
        }
        ++taken;
        for (int k = k0; k < k0 + lanes; ++k) {
          EXPECT_TRUE(SameClump(got, ref, k))
              << SimdName(level) << ", w_max " << w_max << ", clump " << k;
          EXPECT_TRUE(SameBits(rot[k - k0].data(), ref_rot[k].data(), 9 * sizeof(double)))
              << SimdName(level) << ", clump " << k << ": the rotation matrix";
        }
      }
      EXPECT_GT(taken, 0) << SimdName(level) << ", w_max " << w_max;
      if (w_max < 1e4) {
        EXPECT_EQ(refused, 0) << SimdName(level) << ", w_max " << w_max;
      } else {
        EXPECT_GT(refused, 0) << SimdName(level) << ", w_max " << w_max;
      }
    }
  }
}

// A clump whose angular momentum is not finite (a blown-up contact) is never taken by a lane
// kernel: MoveClump carries the NaN on as before.
TEST(ClumpMotionTest, ANonFiniteSpinIsLeftToMoveClump) {
  ClumpArrays start = RandomClumps(8, 100.0, 3);
  start.ang_mom[1].y = std::nan("");
  for (SimdLevel level : Levels()) {
    int lanes = 0;
    const MoveClumpLanesFn kernel = ClumpLanes(level, &lanes);
    ClumpArrays got = start;
    Eigen::Matrix3d rot[8];
    EXPECT_FALSE(kernel(got, 0, kStep, rot)) << SimdName(level);
    EXPECT_TRUE(SameClump(got, start, 1));
  }
}

}  // namespace
}  // namespace dem
