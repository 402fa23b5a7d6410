// Local non-viscous damping (Simulation::SetLocalDamping) against its closed form. A body
// bouncing on a plane with no other loss (restitution 1) moves in a conservative potential
// (Hertz's plus gravity's). The damping scales the net load by (1 - alpha) while the body
// speeds up towards the equilibrium and by (1 + alpha) while it slows down beyond it, so each
// swing's kinetic energy at the equilibrium is (1 - alpha) / (1 + alpha) times the last one's:
// the ratio of successive maxima of the kinetic energy, whatever the potential.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "worker/engine/simulation.h"

namespace dem {
namespace {

// Successive maxima of the kinetic energy of one body dropped from touching the floor, at
// damping alpha; the clump is two spheres side by side (the clump path), else one sphere.
std::vector<double> KineticMaxima(double alpha, bool clump) {
  SimulationOptions o;
  o.threads = 1;
  o.rayleigh_fraction = 0.05;  // many steps per swing: maxima found to a small fraction
  Simulation sim(o);
  Material m;
  m.shear_modulus = 1e6;
  const int mat = sim.AddMaterial(m);
  InteractionProps ip;
  ip.restitution = 1.0;
  ip.sliding_friction = 0.0;
  sim.SetDefaultInteraction(ip);
  sim.AddPlane("floor", {0, 0, 0}, {0, 0, 1}, mat);
  const double r = 0.01;
  ClumpTemplate t;
  if (clump) {
    t.spheres = {{Eigen::Vector3d(-r, 0, 0), r}, {Eigen::Vector3d(r, 0, 0), r}};
  } else {
    t.spheres = {{Eigen::Vector3d::Zero(), r}};
  }
  Result<int> id = sim.AddTemplate(t, mat);
  EXPECT_TRUE(id.ok());
  BodyInit b;
  b.template_id = *id;
  b.position = {0, 0, r};  // touching, at rest
  EXPECT_TRUE(sim.AddBody(b).ok());
  EXPECT_TRUE(sim.Initialize().ok());
  EXPECT_TRUE(sim.SetLocalDamping(alpha).ok());
  std::vector<double> ke, maxima;
  for (int i = 0; i < 200000 && maxima.size() < 6; ++i) {
    sim.Step();
    ke.push_back(sim.Stats().kinetic_energy);
    const size_t n = ke.size();
    if (n >= 3 && ke[n - 2] > ke[n - 3] && ke[n - 2] >= ke[n - 1]) maxima.push_back(ke[n - 2]);
  }
  return maxima;
}

TEST(LocalDampingTest, EachSwingKeepsOneMinusAlphaOverOnePlusAlphaOfTheEnergy) {
  for (bool clump : {false, true}) {
    for (double alpha : {0.0, 0.2, 0.5}) {
      const std::vector<double> maxima = KineticMaxima(alpha, clump);
      ASSERT_GE(maxima.size(), 4u) << "alpha " << alpha;
      const double expected = (1 - alpha) / (1 + alpha);
      for (size_t k = 1; k < 4; ++k) {
        // 1 %: the maximum is sampled at steps (a swing is a few hundred steps).
        EXPECT_NEAR(maxima[k] / maxima[k - 1], expected, 0.01 * expected)
            << (clump ? "clump" : "sphere") << ", alpha " << alpha << ", swing " << k;
      }
    }
  }
}

TEST(LocalDampingTest, OutOfRangeIsRefusedAndZeroIsTheDefault) {
  Simulation sim;
  EXPECT_EQ(sim.local_damping(), 0.0);
  EXPECT_FALSE(sim.SetLocalDamping(1.0).ok());
  EXPECT_FALSE(sim.SetLocalDamping(-0.1).ok());
  EXPECT_FALSE(sim.SetLocalDamping(std::nan("")).ok());
  EXPECT_TRUE(sim.SetLocalDamping(0.7).ok());
  EXPECT_EQ(sim.local_damping(), 0.7);
}

}  // namespace
}  // namespace dem
