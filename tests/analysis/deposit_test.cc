// Deposit analysis on synthetic deposits whose answers are known exactly.
#include "worker/analysis/deposit.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dem::analysis {
namespace {

// Adds a one-sphere body of radius r at (x, y, z).
void AddParticle(Snapshot& s, double x, double y, double z, double r, int group, double mass) {
  BodyState b;
  b.id = static_cast<int>(s.bodies.size());
  b.group = group;
  b.mass = mass;
  b.position = {x, y, z};
  s.bodies.push_back(b);
  SphereState sp;
  sp.body = b.id;
  sp.radius = r;
  sp.position = b.position;
  s.spheres.push_back(sp);
}

// A cone of sphere centres on a cubic lattice of spacing h: base radius R on the plate
// (centres at z = 0, 1, ... h), apex at height H, axis at (0, yc). Only a shell 3h thick
// under the surface and the bottom layer are filled; the metrics see nothing else.
struct Cone {
  double R = 0.5, alpha_deg = 30, yc = 1.0, h = 0.005, r = 0.0036;
  double H() const { return R * std::tan(alpha_deg * M_PI / 180); }
};

Snapshot MakeCone(const Cone& c) {
  Snapshot s;
  const double t = std::tan(c.alpha_deg * M_PI / 180);
  const int n = static_cast<int>(std::lround(c.R / c.h));
  const int nz = static_cast<int>(std::floor(c.H() / c.h + 1e-9));
  for (int k = 0; k <= nz; ++k) {
    const double z = k * c.h;
    const double rho_max = (c.H() - z) / t;
    for (int j = -n; j <= n; ++j)
      for (int i = -n; i <= n; ++i) {
        const double x = i * c.h, y = j * c.h;
        const double rho = std::hypot(x, y);
        if (rho > rho_max + 1e-9) continue;
        if (k > 0 && rho < rho_max - 3 * c.h) continue;
        AddParticle(s, x, c.yc + y, z, c.r, 0, 1e-4);
      }
  }
  return s;
}

DepositOptions Options() {
  DepositOptions o;
  o.cell_size = 0.01;
  return o;
}

TEST(DepositTest, ConeScalarsWithinTwoPercent) {
  const Cone c;
  const Snapshot s = MakeCone(c);
  const DepositResult d = AnalyzeDeposit(s, Options());
  ASSERT_FALSE(d.empty);
  // Extents: the lattice reaches R exactly on the axes, and the spheres add r.
  EXPECT_NEAR(d.runout, c.yc + c.R + c.r, 0.02 * (c.yc + c.R + c.r));
  EXPECT_NEAR(d.width, 2 * (c.R + c.r), 0.02 * 2 * (c.R + c.r));
  // The apex lattice point lies at floor(H/h) h.
  const double top = std::floor(c.H() / c.h + 1e-9) * c.h + c.r;
  EXPECT_NEAR(d.max_thickness, top, 0.02 * top);
  const double area = M_PI * (c.R + c.r) * (c.R + c.r);
  EXPECT_NEAR(d.area, area, 0.02 * area);
  // Flanks of the silhouette are the cone's generators: the angle is alpha on both sides.
  EXPECT_NEAR(d.pos_x.angle_deg, c.alpha_deg, 0.02 * c.alpha_deg);
  EXPECT_NEAR(d.neg_x.angle_deg, c.alpha_deg, 0.02 * c.alpha_deg);
  EXPECT_GE(d.pos_x.points, 10);
  EXPECT_GT(d.pos_x.x_from, 0);
  EXPECT_LT(d.neg_x.x_to, 0);
  EXPECT_EQ(d.stray_bodies, 0);
  EXPECT_NEAR(d.deposited_mass, 1e-4 * s.bodies.size(), 1e-9);
}

TEST(DepositTest, SteeperConeGivesItsAngle) {
  Cone c;
  c.R = 0.3;
  c.alpha_deg = 40;
  const DepositResult d = AnalyzeDeposit(MakeCone(c), Options());
  EXPECT_NEAR(d.pos_x.angle_deg, 40, 0.8);
  EXPECT_NEAR(d.neg_x.angle_deg, 40, 0.8);
}

TEST(DepositTest, StrayParticlesDoNotMoveRunoutButCountAsDeposited) {
  const Cone c;
  Snapshot s = MakeCone(c);
  const DepositResult before = AnalyzeDeposit(s, Options());
  // Three isolated particles far ahead and to the side.
  AddParticle(s, 0.0, 2.6, 0.003, 0.003, 0, 1e-4);
  AddParticle(s, 0.05, 2.7, 0.003, 0.003, 0, 1e-4);
  AddParticle(s, 0.9, 1.0, 0.003, 0.003, 0, 1e-4);
  const DepositResult after = AnalyzeDeposit(s, Options());
  EXPECT_DOUBLE_EQ(after.runout, before.runout);
  EXPECT_DOUBLE_EQ(after.width, before.width);
  EXPECT_DOUBLE_EQ(after.area, before.area);
  EXPECT_EQ(after.stray_bodies, 3);
  EXPECT_NEAR(after.deposited_mass - before.deposited_mass, 3e-4, 1e-12);
}

TEST(DepositTest, ParticlesOffThePlateAreNotDeposited) {
  Snapshot s;
  AddParticle(s, 0.0, -0.2, 0.1, 0.003, 0, 1.0);   // still on the chute
  AddParticle(s, 0.0, 3.5, -0.4, 0.003, 0, 1.0);   // fell off the end
  AddParticle(s, 0.0, 0.5, 0.003, 0.003, 0, 2.0);  // on the plate
  const DepositResult d = AnalyzeDeposit(s, Options());
  EXPECT_DOUBLE_EQ(d.deposited_mass, 2.0);
  EXPECT_NEAR(d.runout, 0.503, 1e-12);
}

TEST(DepositTest, BandVolumesAndCriticalDistance) {
  // Fine material in bands A1-A2 (0-0.3 m), coarse in A3-A4 (0.3-0.6 m), a known mass each.
  Snapshot s;
  const double rho = 2000, m = 0.02;
  int fine = 0, coarse = 0;
  for (double y = 0.01; y < 0.6; y += 0.01)
    for (double x = -0.1; x <= 0.1; x += 0.01) {
      const bool is_coarse = y >= 0.3;
      AddParticle(s, x, y, 0.005, 0.005, is_coarse ? 1 : 0, m);
      (is_coarse ? coarse : fine)++;
    }
  DepositOptions o = Options();
  o.density = rho;
  const DepositResult d = AnalyzeDeposit(s, o);
  ASSERT_EQ(d.bands.size(), 10u);  // A1..A10 at least
  double fine_sum = 0, coarse_sum = 0;
  for (int k = 0; k < 10; ++k) {
    EXPECT_NEAR(d.bands[k].from, 0.15 * k, 1e-12);
    fine_sum += d.bands[k].fine_volume;
    coarse_sum += d.bands[k].coarse_volume;
    if (k >= 4) {
      EXPECT_EQ(d.bands[k].fine_volume + d.bands[k].coarse_volume, 0.0);
    }
    if (k < 2) {
      EXPECT_EQ(d.bands[k].coarse_volume, 0.0);
    } else {
      EXPECT_EQ(d.bands[k].fine_volume, 0.0);
    }
  }
  EXPECT_NEAR(fine_sum, fine * m / rho, 1e-12);
  EXPECT_NEAR(coarse_sum, coarse * m / rho, 1e-12);
  // Shares per band: fine 1/2, 1/2, 0, 0; coarse 0, 0, 1/2, 1/2 -> they cross between the
  // centres of A2 (0.225) and A3 (0.375): d = -1/2 there and +1/2 here, so halfway.
  EXPECT_NEAR(d.critical_distance, 0.30, 0.003);
}

TEST(DepositTest, CriticalDistanceIsNaNWithoutCoarse) {
  Snapshot s;
  for (double y = 0.01; y < 0.5; y += 0.02) AddParticle(s, 0, y, 0.005, 0.005, 0, 0.01);
  const DepositResult d = AnalyzeDeposit(s, Options());
  EXPECT_TRUE(std::isnan(d.critical_distance));
}

TEST(DepositTest, EmptyPlate) {
  Snapshot s;
  AddParticle(s, 0.0, -0.5, 0.3, 0.003, 0, 1.0);
  const DepositResult d = AnalyzeDeposit(s, Options());
  EXPECT_TRUE(d.empty);
  EXPECT_EQ(d.deposited_mass, 0.0);
}

TEST(DepositTest, DefinitionsNameTheGridAndFitRange) {
  DepositOptions o = Options();
  bool cell = false, fit = false;
  for (const auto& [k, v] : DepositDefinitions(o)) {
    if (k == "footprint") cell = v.find("0.01 m") != std::string::npos;
    if (k == "angle_deg") fit = v.find("0.2-0.8") != std::string::npos;
  }
  EXPECT_TRUE(cell);
  EXPECT_TRUE(fit);
}

}  // namespace
}  // namespace dem::analysis
