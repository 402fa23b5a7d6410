// The sphere-wall candidate lists (worker/engine/wall_search.h) against brute force: every
// (sphere, primitive) pair within r + skin is listed, and each sphere's wall gap is its
// surface's distance to the nearest active primitive it is not listed with, capped at the
// gaps' reach. Both with a few primitives tested against every sphere and with a mesh (more
// than 16 finite primitives: the hashed grid).
#include "worker/engine/wall_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "worker/engine/simulation.h"

namespace dem {
namespace {

// A floor plane, a tilted rectangle, a vertical rectangle of an inactive wall and, with
// `mesh`, a bumpy triangulated patch of 2 x 12 x 12 triangles: the primitives as the engine
// makes them from its walls (walls 0-3 in that order).
std::vector<WallPrimitive> Scene(bool mesh) {
  Simulation sim;
  const int mat = sim.AddMaterial(Material{});
  sim.AddPlane("floor", {0, 0, 0}, {0, 0, 1}, mat);
  sim.AddRectangle("tilted", {0.01, 0.01, 0.012}, {0.008, 0, 0.002}, {0, 0.006, 0}, mat);
  sim.AddRectangle("inactive", {-0.012, 0, 0.01}, {0, 0.01, 0}, {0, 0, 0.01}, mat);
  if (mesh) {
    const int m = 12;
    const double h = 0.003, z0 = 0.02;
    TriangleMesh patch;
    for (int j = 0; j <= m; ++j)
      for (int i = 0; i <= m; ++i)
        patch.vertices.push_back({-0.018 + i * h, -0.018 + j * h,
                                  z0 + 0.001 * std::sin(1.3 * i) * std::cos(0.7 * j)});
    auto id = [m](int i, int j) { return j * (m + 1) + i; };
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        patch.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        patch.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    sim.AddMesh("patch", patch, mat);
  }
  return sim.primitives();
}

double Distance(const WallPrimitive& p, Vec3 x) {
  if (p.kind == PrimitiveKind::kPlane) return Dot(x - p.a, p.n);
  TriangleFeature f;
  return Norm(x - ClosestPoint(p, {0, 0, 0}, x, &f));
}

void CheckAgainstBruteForce(bool mesh, int threads) {
  const std::vector<WallPrimitive> prims = Scene(mesh);
  const std::vector<Vec3> offsets(4, Vec3{0, 0, 0});
  const std::vector<uint8_t> active = {1, 1, 0, 1};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-0.02, 0.02), uz(-0.001, 0.03), ur(0.5e-3, 2e-3);
  const int n = 4000;
  std::vector<Vec3> x(n);
  std::vector<double> r(n);
  for (int i = 0; i < n; ++i) {
    x[i] = {ux(rng), ux(rng), uz(rng)};
    r[i] = ur(rng);
  }
  const double skin = 0.25e-3, gap_reach = 4 * skin;
  NeighborList list;
  std::vector<double> gap;
  WallGridCache cache;
  BuildWallList(x, r, skin, prims, offsets, active, threads, false, NeighborList{}, &list,
                &cache, gap_reach, &gap);
  ASSERT_EQ(gap.size(), static_cast<size_t>(n));
  // The same rows without the gaps (the search reaching only the skin).
  NeighborList plain;
  BuildWallList(x, r, skin, prims, offsets, active, threads, false, NeighborList{}, &plain);
  long listed = 0, gaps_below_cap = 0;
  for (int i = 0; i < n; ++i) {
    std::vector<int> expect;
    double expect_gap = gap_reach;
    for (int p = 0; p < static_cast<int>(prims.size()); ++p) {
      if (!active[prims[p].wall]) continue;
      const double d = Distance(prims[p], x[i]);
      if (d < r[i] + skin) {
        expect.push_back(p);
      } else {
        expect_gap = std::min(expect_gap, d - r[i]);
      }
    }
    const std::vector<int> row(list.other.begin() + list.start[i],
                               list.other.begin() + list.start[i + 1]);
    const std::vector<int> plain_row(plain.other.begin() + plain.start[i],
                                     plain.other.begin() + plain.start[i + 1]);
    EXPECT_EQ(row, expect) << "sphere " << i;
    EXPECT_EQ(plain_row, expect) << "sphere " << i;
    EXPECT_NEAR(gap[i], expect_gap, 1e-12) << "sphere " << i;
    EXPECT_GE(gap[i], skin * (1 - 1e-9)) << "sphere " << i;
    listed += static_cast<long>(row.size());
    gaps_below_cap += gap[i] < gap_reach;
  }
  // Not vacuous: many rows are filled, and many gaps lie between the skin and the cap.
  EXPECT_GT(listed, n / 10);
  EXPECT_GT(gaps_below_cap, n / 40);
}

TEST(WallSearchTest, FewPrimitivesMatchBruteForce) { CheckAgainstBruteForce(false, 1); }
TEST(WallSearchTest, MeshOnTheGridMatchesBruteForce) { CheckAgainstBruteForce(true, 2); }

// A floor removed before the start is in no row and in no sphere's gap; a new schedule that
// brings it back mid-run must rebuild the lists, or a sphere falling towards it (its gap four
// skins, the floor three below it) would pass through. The sphere (r 5 mm, skin 2.5 mm) starts
// 7.5 mm above the floor at 0.3 m/s downwards; it must bounce off it.
TEST(WallSearchTest, AWallBroughtBackMidRunIsFound) {
  SimulationOptions o;
  o.threads = 1;
  Simulation sim(o);
  Material m;
  m.density = 2500;
  m.shear_modulus = 1e7;
  const int mat = sim.AddMaterial(m);
  ClumpTemplate t;
  t.spheres = {{Eigen::Vector3d::Zero(), 0.005}};
  BodyInit b;
  b.template_id = *sim.AddTemplate(t, mat);
  b.position = {0, 0, 0.005 + 0.0075};
  b.velocity = {0, 0, -0.3};
  ASSERT_TRUE(sim.AddBody(b).ok());
  const int floor = sim.AddRectangle("floor", {0, 0, 0}, {0.05, 0, 0}, {0, 0.05, 0}, mat);
  WallMotion gone;
  gone.remove_at = 0;
  ASSERT_TRUE(sim.SetWallMotion(floor, gone).ok());
  ASSERT_TRUE(sim.Initialize().ok());
  sim.Run(2);
  ASSERT_TRUE(sim.SetWallMotion(floor, WallMotion{}).ok());  // back, for good
  double lowest = 1;
  for (int k = 0; k < 3000; ++k) {
    sim.Step();
    lowest = std::min(lowest, sim.TakeSnapshot().bodies[0].position.z());
  }
  EXPECT_GT(lowest, 0.004);  // m: an overlap under 1 mm, not through the floor
  EXPECT_GT(sim.TakeSnapshot().bodies[0].position.z(), 0.004);
}

}  // namespace
}  // namespace dem
