// The flume's time step (FlumeParams::rayleigh_fraction: 0.3 of the fine sphere's Rayleigh
// time since session 22, 0.2 before; docs/flume.md "Time step") on the flume's own grains and
// speeds, against the same impacts at a step 40-60x smaller: what the step costs in accuracy
// where the flow is fastest. Table 1's fine sphere (r = 2 mm, 2100 kg/m^3, nu 0.26) at the
// standard preset's G = 10 MPa, e = 0.40, mu 0.42, mu_r 0.05, at relative speeds of 0.5 to
// 6 m/s (the flow's front reaches about 5 m/s at the chute's toe at 65 deg). The ratio of
// contact duration to step depends on neither the grain size nor the speed much (t_c ~ r
// v^-1/5, T_R ~ r), so these impacts stand for every preset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "worker/engine/restitution.h"
#include "worker/engine/simulation.h"

namespace dem {
namespace {

constexpr double kRadius = 0.002, kDensity = 2100, kShear = 1.0e7, kPoisson = 0.26;

struct Outcome {
  double rebound = 0;      // separation speed over approach speed
  double max_overlap = 0;  // m
  double energy_after = 0; // J, translational + rotational, once apart
};

Material Grain() {
  Material m;
  m.density = kDensity;
  m.shear_modulus = kShear;
  m.poisson_ratio = kPoisson;
  return m;
}

InteractionProps Contact() {
  InteractionProps p;
  p.restitution = 0.40;
  p.sliding_friction = 0.42;
  p.rolling_friction = 0.05;
  return p;
}

// Steps until `time_s` (well after the impact), tracking the largest overlap.
void Run(Simulation& sim, double time_s, Outcome* out) {
  while (sim.time() < time_s) {
    sim.RequestContactStats();
    sim.Step();
    for (const auto& p : sim.Stats().contacts) out->max_overlap = std::max(out->max_overlap, p.max_overlap);
  }
}

// Two spheres head on at +-v/2.
Outcome SpherePair(double v, double fraction) {
  SimulationOptions o;
  o.gravity.setZero();
  o.rayleigh_fraction = fraction;
  o.threads = 1;
  Simulation sim(o);
  const int mat = sim.AddMaterial(Grain());
  sim.SetDefaultInteraction(Contact());
  ClumpTemplate t;
  t.spheres = {{Eigen::Vector3d::Zero(), kRadius}};
  const int tid = *sim.AddTemplate(t, mat);
  BodyInit b;
  b.template_id = tid;
  b.material = mat;
  b.position = {0, 0, -kRadius - 1e-6};
  b.velocity = {0, 0, 0.5 * v};
  EXPECT_TRUE(sim.AddBody(b).ok());
  b.position = {0, 0, kRadius + 1e-6};
  b.velocity = {0, 0, -0.5 * v};
  EXPECT_TRUE(sim.AddBody(b).ok());
  EXPECT_TRUE(sim.Initialize().ok());
  Outcome out;
  Run(sim, 3e-3, &out);
  const Snapshot snap = sim.TakeSnapshot();
  out.rebound = (snap.bodies[1].velocity.z() - snap.bodies[0].velocity.z()) / v;
  out.energy_after = sim.Stats().kinetic_energy;
  return out;
}

// A fine clump (four spheres on a regular tetrahedron of edge r, as the flume's) thrown at a
// floor with speed v at 60 deg from it, tilted so that one member meets the floor first and
// the clump rocks onto others.
Outcome ClumpOnFloor(double v, double fraction) {
  SimulationOptions o;
  o.gravity.setZero();
  o.rayleigh_fraction = fraction;
  o.threads = 1;
  Simulation sim(o);
  const int mat = sim.AddMaterial(Grain());
  sim.SetDefaultInteraction(Contact());
  const double s = kRadius / (2 * std::sqrt(2.0));  // edge 2 sqrt(2) s = r
  ClumpTemplate t;
  t.spheres = {{Eigen::Vector3d(s, s, s), kRadius},
               {Eigen::Vector3d(s, -s, -s), kRadius},
               {Eigen::Vector3d(-s, s, -s), kRadius},
               {Eigen::Vector3d(-s, -s, s), kRadius}};
  const int tid = *sim.AddTemplate(t, mat);
  BodyInit b;
  b.template_id = tid;
  b.material = mat;
  b.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 0.5).normalized()));
  b.position = {0, 0, 2.5 * kRadius};
  b.velocity = {v * std::cos(M_PI / 3), 0, -v * std::sin(M_PI / 3)};
  EXPECT_TRUE(sim.AddBody(b).ok());
  sim.AddPlane("floor", {0, 0, 0}, {0, 0, 1}, mat);
  EXPECT_TRUE(sim.Initialize().ok());
  Outcome out;
  Run(sim, 4e-3 + 2.5 * kRadius / (v * std::sin(M_PI / 3)), &out);
  const Snapshot snap = sim.TakeSnapshot();
  out.rebound = snap.bodies[0].velocity.z() / (v * std::sin(M_PI / 3));
  out.energy_after = sim.Stats().kinetic_energy;
  return out;
}

// Two spheres: the converged step realises the damping model's restitution (restitution.h,
// 0.472 for the requested 0.40 with Fn >= 0) within 0.003; the flume's steps realise more, the
// error growing with the step and the speed (fewer steps per contact: t_c = 1.9 T_R at 6 m/s,
// 6.3 steps at 0.3). Measured: +0.006 / +0.019 / +0.030 at 0.3 and -0.001 / +0.009 / +0.017 at
// 0.2 for 0.5 / 2 / 6 m/s; peak overlaps within 2.6 % of the converged ones.
// The clump, rocking onto a second member: kinetic energy after within 4 % of the converged
// one at 0.3 (measured +0.7 / -3.9 / -3.2 %), 2.5 % at 0.2 (-1.5 / -2.1 / -2.4 %). Before a
// fresh contact's first displacement covered only its time in contact (session 21,
// hertz_mindlin.h ContactOnsetTime) these were +0.8 / -2.9 / -1.9 % and -1.1 / -1.4 / -1.2 %:
// one impact came closer, but the flume's stall depended on the step through it
// (docs/flume.md "Time step").
TEST(FlumeStepTest, ImpactsAtTheFlumesStepMatchAConvergedStep) {
  const double theory = RealisedRestitution(DampingFactor(0.40), false);
  for (double v : {0.5, 2.0, 6.0}) {
    const Outcome ref = SpherePair(v, 0.005), at2 = SpherePair(v, 0.2), at3 = SpherePair(v, 0.3);
    std::printf("  spheres %.1f m/s: rebound %.4f (theory %.4f) / %.4f / %.4f, overlap %.4e / %.4e / %.4e\n",
                v, ref.rebound, theory, at2.rebound, at3.rebound, ref.max_overlap, at2.max_overlap,
                at3.max_overlap);
    EXPECT_NEAR(ref.rebound, theory, 0.003) << v;
    EXPECT_NEAR(at2.rebound, theory, 0.025) << v;
    EXPECT_NEAR(at3.rebound, theory, 0.04) << v;
    EXPECT_NEAR(at2.max_overlap / ref.max_overlap, 1.0, 0.04) << v;
    EXPECT_NEAR(at3.max_overlap / ref.max_overlap, 1.0, 0.04) << v;
    if (v == 6.0) {  // the error's order: larger at the larger step
      EXPECT_GT(at2.rebound - theory, 0.005);
      EXPECT_GT(at3.rebound - at2.rebound, 0.005);
    }
    const Outcome cref = ClumpOnFloor(v, 0.005), c2 = ClumpOnFloor(v, 0.2), c3 = ClumpOnFloor(v, 0.3);
    std::printf("  clump %.1f m/s: rebound %.4f / %.4f / %.4f, energy after %.4e / %.4e / %.4e J\n",
                v, cref.rebound, c2.rebound, c3.rebound, cref.energy_after, c2.energy_after,
                c3.energy_after);
    EXPECT_NEAR(c2.energy_after / cref.energy_after, 1.0, 0.025 + 0.005) << v;
    EXPECT_NEAR(c3.energy_after / cref.energy_after, 1.0, 0.04 + 0.005) << v;
    EXPECT_GT(cref.rebound, 0.3) << v;  // it left the floor
  }
}

}  // namespace
}  // namespace dem
