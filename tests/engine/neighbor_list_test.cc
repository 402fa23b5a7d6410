// The sphere-sphere neighbour list against a brute-force search over all pairs: the same pairs,
// each under the same owner, rows ascending, for a compact pile (dense cell index) and a
// spread-out cloud (hashed cells), with two size levels and clumps.
#include <gtest/gtest.h>

#include <cstdio>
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

// Owner: the larger level (radii within a factor 2 share one, as the list defines them), else
// the lower index.
std::vector<std::vector<int>> BruteForce(const Cloud& c, double skin) {
  const int n = static_cast<int>(c.x.size());
  auto level = [&](double r) { return r > 0.005 ? 1 : 0; };
  std::vector<std::vector<int>> rows(n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if (c.clump[i] >= 0 && c.clump[i] == c.clump[j]) continue;
      const double cut = c.r[i] + c.r[j] + skin;
      if (Norm2(c.x[i] - c.x[j]) >= cut * cut) continue;
      const int li = level(c.r[i]), lj = level(c.r[j]);
      if (lj > li) {
        rows[j].push_back(i);
      } else {
        rows[i].push_back(j);
      }
    }
  for (auto& row : rows) std::sort(row.begin(), row.end());
  return rows;
}

void ExpectSameAsBruteForce(const Cloud& c, double skin, int threads) {
  NeighborList list;
  BuildSphereList(c.x, c.r, c.clump, skin, threads, false, NeighborList{}, &list);
  const auto want = BruteForce(c, skin);
  const int n = static_cast<int>(c.x.size());
  ASSERT_EQ(list.start.size(), static_cast<size_t>(n + 1));
  size_t pairs = 0;
  for (int i = 0; i < n; ++i) {
    const std::vector<int> got(list.other.begin() + list.start[i],
                               list.other.begin() + list.start[i + 1]);
    ASSERT_EQ(got, want[i]) << "owner " << i;
    pairs += got.size();
  }
  std::printf("  %d spheres, %d threads: %zu pairs, as brute force\n", n, threads, pairs);
  EXPECT_GT(pairs, static_cast<size_t>(n / 4));  // the cloud is dense enough to test something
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

}  // namespace
}  // namespace dem
