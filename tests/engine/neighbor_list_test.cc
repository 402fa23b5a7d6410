// The sphere-sphere neighbour list against a brute-force search over all pairs: the same pairs,
// each under the same owner, rows ascending, for a compact pile (dense cell index) and a
// spread-out cloud (hashed cells), with two size levels and clumps, by the scalar candidate
// scan and by the AVX-512 one where this CPU has it; and contact histories carried over a
// rebuild in which a pair changes owner.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <tuple>
#include <random>
#include <vector>

#include "worker/engine/neighbor_list.h"

namespace dem {
namespace {

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r;
  std::vector<int> clump;
};

// n spheres uniformly in a box of side `side`; a fraction coarse (radius 7 mm, fine 2 mm);
// every fourth fine sphere in a two-sphere "clump" with the next one.
Cloud MakeCloud(int n, double side, double coarse_fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Cloud c;
  int next_clump = 0;
  for (int i = 0; i < n; ++i) {
    c.x.push_back({side * u(rng) - 0.3 * side, side * u(rng), side * u(rng) - 0.5 * side});
    c.r.push_back(u(rng) < coarse_fraction ? 0.007 : 0.002 * (1.0 + 0.2 * u(rng)));
    c.clump.push_back(-1);
  }
  for (int i = 0; i + 1 < n; i += 4) {
    if (c.r[i] > 0.005 || c.r[i + 1] > 0.005) continue;
    c.x[i + 1] = c.x[i] + Vec3{0.002, 0.0, 0.0};
    c.clump[i] = c.clump[i + 1] = next_clump++;
  }
  return c;
}

// Owner: the larger level (radii within a factor 2 share one, as the list defines them);
// within a level the sphere whose cell of the level's grid (side 2 r_max + skin) comes first
// by (z, y, x), then the lower index.
std::vector<std::vector<int>> BruteForce(const Cloud& c, double skin) {
  const int n = static_cast<int>(c.x.size());
  auto level = [&](double r) { return r > 0.005 ? 1 : 0; };
  double r_max[2] = {0, 0};
  for (double r : c.r) r_max[level(r)] = std::max(r_max[level(r)], r);
  auto cell_key = [&](int i) {
    const double inv = 1.0 / (2.0 * r_max[level(c.r[i])] + skin);
    return std::make_tuple(static_cast<int>(std::floor(c.x[i].z * inv)),
                           static_cast<int>(std::floor(c.x[i].y * inv)),
                           static_cast<int>(std::floor(c.x[i].x * inv)), i);
  };
  std::vector<std::vector<int>> rows(n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if (c.clump[i] >= 0 && c.clump[i] == c.clump[j]) continue;
      const double cut = c.r[i] + c.r[j] + skin;
      if (Norm2(c.x[i] - c.x[j]) >= cut * cut) continue;
      const int li = level(c.r[i]), lj = level(c.r[j]);
      if (lj > li || (lj == li && cell_key(j) < cell_key(i))) {
        rows[j].push_back(i);
      } else {
        rows[i].push_back(j);
      }
    }
  for (auto& row : rows) std::sort(row.begin(), row.end());
  return rows;
}

void ExpectSameAsBruteForce(const Cloud& c, double skin, int threads) {
  const auto want = BruteForce(c, skin);
  const int n = static_cast<int>(c.x.size());
  // (kSse2 is the scalar scan in every build, whatever its contact kernel's base width.)
  for (SimdLevel simd : {SimdLevel::kSse2, SimdLevel::kAvx512}) {
    if (simd == SimdLevel::kAvx512 && !SimdAvailable(simd)) {
      std::printf("  (no %s scan on this CPU or build)\n", SimdName(simd));
      continue;
    }
    SCOPED_TRACE(SimdName(simd));
    NeighborList list;
    BuildSphereList(c.x, c.r, c.clump, skin, threads, false, NeighborList{}, &list, nullptr,
                    simd);
    ASSERT_EQ(list.start.size(), static_cast<size_t>(n + 1));
    size_t pairs = 0;
    for (int i = 0; i < n; ++i) {
      const std::vector<int> got(list.other.begin() + list.start[i],
                                 list.other.begin() + list.start[i + 1]);
      ASSERT_EQ(got, want[i]) << "owner " << i;
      pairs += got.size();
    }
    std::printf("  %d spheres, %d threads, %s scan: %zu pairs, as brute force\n", n, threads,
                SimdName(simd), pairs);
    EXPECT_GT(pairs, static_cast<size_t>(n / 4));  // dense enough to test something
  }
}

TEST(NeighborListTest, CompactPileMatchesBruteForce) {
  // 3000 spheres in a 0.1 m box: a few cells per sphere, the dense index.
  const Cloud c = MakeCloud(3000, 0.1, 0.05, 7);
  ExpectSameAsBruteForce(c, 0.001, 1);
  ExpectSameAsBruteForce(c, 0.001, 2);
}

TEST(NeighborListTest, SpreadOutCloudMatchesBruteForce) {
  // 3000 spheres in a 0.6 m box with a dense cluster in one corner: far more cells than
  // spheres, the hashed index.
  Cloud c = MakeCloud(2000, 0.6, 0.05, 11);
  const Cloud cluster = MakeCloud(1000, 0.05, 0.05, 13);
  for (size_t k = 0; k < cluster.x.size(); ++k) {
    c.x.push_back(cluster.x[k]);
    c.r.push_back(cluster.r[k]);
    c.clump.push_back(cluster.clump[k] < 0 ? -1 : cluster.clump[k] + 100000);
  }
  ExpectSameAsBruteForce(c, 0.001, 1);
  ExpectSameAsBruteForce(c, 0.001, 2);
}

// Pairs of spheres whose distance is within a few double ulps of their cut r_i + r_j + skin,
// on either side (the search's float first pass must pass every pair the double test lists),
// in three frames: near the origin; 2 km from it with a lone sphere 400 m further (the
// float pass's margin grows with the spread: 0.4 mm); and with a lone sphere at 1e16 m (the
// float pass off). A sphere at infinity has no partner.
TEST(NeighborListTest, PairsAtTheCutAreListedAsInDoublesInEveryFrame) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double skin = 0.001;
  for (int frame = 0; frame < 3; ++frame) {
    const Vec3 offset = frame == 0 ? Vec3{0, 0, 0} : Vec3{2000.0, -1500.0, 300.0};
    Cloud c;
    for (int k = 0; k < 512; ++k) {
      const Vec3 a = offset + Vec3{0.05 * (k % 8), 0.05 * ((k / 8) % 8), 0.05 * (k / 64)};
      const double ra = u(rng) < 0.2 ? 0.007 : 0.002 * (1.0 + 0.2 * u(rng));
      const double rb = u(rng) < 0.2 ? 0.007 : 0.002 * (1.0 + 0.2 * u(rng));
      const double th = std::acos(2.0 * u(rng) - 1.0), ph = 6.283185307179586 * u(rng);
      const Vec3 dir{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      // Within 8 ulps of the cut (away from the origin, where a coordinate's ulp is 2e-13
      // m, within a few of those), more often inside than out.
      const double cut = ra + rb + skin;
      const double spread = frame == 0 ? 16.0 * 2.220446049250313e-16 : 4e-10;
      const double d = cut * (1.0 + (u(rng) - 0.7) * spread);
      c.x.push_back(a);
      c.x.push_back(a + d * dir);
      c.r.push_back(ra);
      c.r.push_back(rb);
      c.clump.push_back(-1);
      c.clump.push_back(-1);
    }
    if (frame == 1) c.x.push_back(offset + Vec3{400.0, 0.0, 0.0});
    if (frame == 2) c.x.push_back({1e16, 0.0, 0.0});
    if (frame >= 1) {
      c.r.push_back(0.002);
      c.clump.push_back(-1);
    }
    c.x.push_back({__builtin_inf(), 0.0, 0.0});
    c.r.push_back(0.002);
    c.clump.push_back(-1);
    SCOPED_TRACE("frame " + std::to_string(frame));
    ExpectSameAsBruteForce(c, skin, 1);
    ExpectSameAsBruteForce(c, skin, 2);
  }
}

// Two spheres in contact on either side of a cell boundary: the one in the lower cell owns
// the pair. Moved across the boundary (the other now in the lower cell), the pair changes
// owner at the next build and its history goes with it, negated (the tangential spring is
// the owner's), as does an EPSD rolling torque.
TEST(NeighborListTest, AHistoryFollowsAPairThatChangesOwner) {
  const double r = 0.002, skin = 0.001, cell = 2 * r + skin;
  Cloud c;
  c.x = {{cell - 0.1e-3, 0.5 * cell, 0.5 * cell}, {cell + 3.7e-3, 0.5 * cell, 0.5 * cell}};
  c.r = {r, r};
  c.clump = {-1, -1};
  NeighborList a;
  BuildSphereList(c.x, c.r, c.clump, skin, 1, true, NeighborList{}, &a);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(a.start[1] - a.start[0], 1);  // sphere 0, in cell x = 0, owns it
  a.active[0] = 1;
  a.hist[0].shear = {1e-6, -2e-6, 3e-6};
  a.rolling[0] = {4e-9, 5e-9, -6e-9};
  // They trade places: sphere 1 is now in the lower cell.
  std::swap(c.x[0], c.x[1]);
  NeighborList b;
  BuildSphereList(c.x, c.r, c.clump, skin, 1, true, a, &b);
  ASSERT_EQ(b.size(), 1u);
  ASSERT_EQ(b.start[2] - b.start[1], 1);  // sphere 1 owns it now
  EXPECT_EQ(b.other[0], 0);
  EXPECT_EQ(b.active[0], 1);
  EXPECT_EQ(b.hist[0].shear.x, -1e-6);
  EXPECT_EQ(b.hist[0].shear.y, 2e-6);
  EXPECT_EQ(b.hist[0].shear.z, -3e-6);
  EXPECT_EQ(b.rolling[0].z, 6e-9);
  // Rebuilt in place, the same owner: the history as it was.
  NeighborList d;
  BuildSphereList(c.x, c.r, c.clump, skin, 2, true, b, &d);
  EXPECT_EQ(d.hist[0].shear.x, -1e-6);
  EXPECT_EQ(d.active[0], 1);
}

}  // namespace
}  // namespace dem
