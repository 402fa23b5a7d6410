#include "worker/analysis/footprint.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dem::analysis {
namespace {

// Area of the union of disks by sampling a 0.5 mm grid.
double UnionArea(const std::vector<Disk>& disks, double lo, double hi) {
  const double h = 0.0005;
  long in = 0;
  for (double x = lo + 0.5 * h; x < hi; x += h)
    for (double y = lo + 0.5 * h; y < hi; y += h)
      for (const Disk& d : disks)
        if ((x - d.x) * (x - d.x) + (y - d.y) * (y - d.y) < d.r * d.r) {
          ++in;
          break;
        }
  return in * h * h;
}

TEST(FootprintTest, OutlineEnclosesTheAreaOfTheDisks) {
  // Disks of radius 3 mm on a 4 mm lattice inside radius 0.1 m, 10 mm cells.
  std::vector<Disk> disks;
  for (double x = -0.1; x <= 0.1 + 1e-9; x += 0.004)
    for (double y = -0.1; y <= 0.1 + 1e-9; y += 0.004)
      if (std::hypot(x, y) <= 0.1 + 1e-9) disks.push_back({x, y, 0.003, static_cast<int>(disks.size())});
  Footprint fp(-0.2, -0.2, 0.2, 0.2, 0.01);
  for (const Disk& d : disks) fp.Add(d);
  ASSERT_EQ(fp.Label(), 1);
  const std::vector<Point2> outline = fp.Outline(1);
  const double area = PolygonArea(outline);
  EXPECT_GT(area, 0);  // counter-clockwise
  const double exact = UnionArea(disks, -0.11, 0.11);
  EXPECT_NEAR(area, exact, 0.02 * exact);
  EXPECT_EQ(fp.Particles(1).size(), disks.size());
}

TEST(FootprintTest, SeparatePartsAndHolesFilled) {
  Footprint fp(0, 0, 1, 1, 0.01);
  // A square ring 0.2..0.6 with a hole 0.3..0.5, and a separate blob at (0.9, 0.9).
  int id = 0;
  for (double x = 0.2; x < 0.6; x += 0.005)
    for (double y = 0.2; y < 0.6; y += 0.005)
      if (!(x > 0.3 && x < 0.5 && y > 0.3 && y < 0.5)) fp.Add({x, y, 0.003, id++});
  fp.Add({0.9, 0.9, 0.003, id++});
  ASSERT_EQ(fp.Label(), 2);
  const int ring = fp.LabelAt(0.21, 0.21);
  ASSERT_GT(ring, 0);
  EXPECT_NE(fp.LabelAt(0.9, 0.9), ring);
  EXPECT_EQ(fp.LabelAt(0.4, 0.4), 0);
  // The outline encloses the hole: the area is that of the outer square (0.2-0.6 spans
  // 0.197..0.598 with the disks), holes filled.
  const double a = PolygonArea(fp.Outline(ring));
  EXPECT_NEAR(a, 0.4 * 0.4, 0.02 * 0.16);
}

TEST(FootprintTest, DiagonalNeighboursConnect) {
  Footprint fp(0, 0, 0.1, 0.1, 0.01);
  fp.Add({0.015, 0.015, 0.001, 0});
  fp.Add({0.025, 0.025, 0.001, 1});
  EXPECT_EQ(fp.Label(), 1);
}

TEST(FootprintTest, PolygonAreaOfUnitSquare) {
  EXPECT_DOUBLE_EQ(PolygonArea({{0, 0}, {1, 0}, {1, 1}, {0, 1}}), 1.0);
  EXPECT_DOUBLE_EQ(PolygonArea({{0, 0}, {0, 1}, {1, 1}, {1, 0}}), -1.0);
}

}  // namespace
}  // namespace dem::analysis
