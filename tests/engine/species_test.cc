// Contacts without the species table: more distinct (radius, mass) pairs than it holds (a size
// distribution's classes), or no body at the start (a scene filled by factories). The lane
// loop read the table's entry 0 before it saw that a sphere had no species, and an empty
// table is a null pointer: both crashed the worker at the first contact.
#include <gtest/gtest.h>

#include <cmath>

#include "worker/engine/simulation.h"

namespace dem {
namespace {


// 40 spheres of 40 radii (past the table's 32) dropped in a column onto a plane: they touch
// each other and the floor, every contact through the per-contact path; the run stays finite
// and, with no friction loss of height beyond rest, ends with every sphere above the floor.
TEST(SpeciesTest, MoreSpeciesThanTheTableHoldsStepsThroughContacts) {
  SimulationOptions o;
  o.threads = 1;
  Simulation sim(o);
  Material m;
  m.shear_modulus = 1e6;
  const int mat = sim.AddMaterial(m);
  sim.AddPlane("floor", {0, 0, 0}, {0, 0, 1}, mat);
  double z = 0;
  for (int k = 0; k < 40; ++k) {
    ClumpTemplate t;
    const double r = 0.002 * (1 + 0.01 * k);
    t.spheres = {{Eigen::Vector3d::Zero(), r}};
    Result<int> id = sim.AddTemplate(t, mat);
    ASSERT_TRUE(id.ok());
    z += 2 * r * 0.999;  // each touches the one below
    BodyInit b;
    b.template_id = *id;
    b.position = {0.0001 * k, 0, z - r};
    ASSERT_TRUE(sim.AddBody(b).ok());
  }
  ASSERT_TRUE(sim.Initialize().ok());
  sim.Run(2000);
  EXPECT_GT(sim.num_contacts(), 0);
  const StepStats st = sim.Stats();
  EXPECT_TRUE(std::isfinite(st.kinetic_energy));
  for (const SphereState& s : sim.TakeSnapshot().spheres) EXPECT_GT(s.position.z(), 0.0);
}

// No body at Initialize (the step and skin given), bodies added after it, falling onto each
// other: the same per-contact path from the start.
TEST(SpeciesTest, BodiesAddedToAnEmptySimulationCollide) {
  SimulationOptions o;
  o.threads = 1;
  o.time_step = 5e-5;
  o.skin = 0.001;
  Simulation sim(o);
  Material m;
  m.shear_modulus = 1e6;
  const int mat = sim.AddMaterial(m);
  sim.AddPlane("floor", {0, 0, 0}, {0, 0, 1}, mat);
  ClumpTemplate t;
  t.spheres = {{Eigen::Vector3d::Zero(), 0.002}};
  const int id = *sim.AddTemplate(t, mat);
  ASSERT_TRUE(sim.Initialize().ok());
  EXPECT_EQ(sim.time_step(), 5e-5);
  for (int k = 0; k < 5; ++k) {
    BodyInit b;
    b.template_id = id;
    b.position = {0, 0, 0.002 + 0.00399 * k};
    ASSERT_TRUE(sim.AddBody(b).ok());
  }
  sim.Run(2000);
  EXPECT_GT(sim.num_contacts(), 0);
  for (const SphereState& s : sim.TakeSnapshot().spheres) EXPECT_GT(s.position.z(), 0.0);
}

}  // namespace
}  // namespace dem
