// Periodic boundaries (SimulationOptions::periodic, periodic.h): a body crossing a periodic face
// keeps its momentum and its contacts, and a pair colliding across the face moves exactly as
// the same pair away from any face; with two periodic axes the contacts the engine computes
// are those a search over all nearest images finds, and the momentum along both is kept.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "worker/engine/simulation.h"

namespace dem {
namespace {

constexpr double kR = 0.005;  // m
constexpr double kL = 0.1;    // m, the period

int AddBall(Simulation& sim, int mat, Eigen::Vector3d x, Eigen::Vector3d v) {
  static ClumpTemplate t = [] {
    ClumpTemplate c;
    c.spheres = {{Eigen::Vector3d::Zero(), kR}};
    return c;
  }();
  Result<int> id = sim.AddTemplate(t, mat);
  EXPECT_TRUE(id.ok());
  BodyInit b;
  b.template_id = *id;
  b.position = x;
  b.velocity = v;
  Result<int> body = sim.AddBody(b);
  EXPECT_TRUE(body.ok()) << body.status().message();
  return *body;
}

SimulationOptions NoGravity(bool periodic_x) {
  SimulationOptions o;
  o.threads = 1;
  o.gravity = Eigen::Vector3d::Zero();
  if (periodic_x) o.periodic[0] = {true, 0.0, kL};
  return o;
}

int Material1(Simulation& sim) {
  Material m;
  m.shear_modulus = 1e6;
  const int mat = sim.AddMaterial(m);
  InteractionProps ip;
  ip.restitution = 0.8;
  ip.sliding_friction = 0.5;
  sim.SetDefaultInteraction(ip);
  return mat;
}

// Two balls that collide obliquely (a tangential spring builds up) while drifting at 0.5 m/s
// through the face x = L of a periodic box, against the same two balls in a box without
// periodic faces, L/2 further from where the face would be. Every step: the same relative
// motion (to 1e-12 m), the same contact count, the same momentum; and the contact is alive
// while the two lie on opposite sides of the face.
TEST(PeriodicTest, APairCollidingAcrossTheFaceMovesAsOneAwayFromIt) {
  // A fine step (about 60 steps of contact) and a thin skin (a build every few steps, so that
  // builds wrap the balls while they touch).
  SimulationOptions op = NoGravity(true), oref = NoGravity(false);
  for (SimulationOptions* o : {&op, &oref}) {
    o->rayleigh_fraction = 0.05;
    o->skin = 1e-4;
  }
  Simulation per(op), ref(oref);
  const int mp = Material1(per), mr = Material1(ref);
  const Eigen::Vector3d va(0.6, 0.05, 0), vb(0.4, -0.05, 0);
  // b 0.6 mm below the face, a 2.02 radii behind it and 0.3 radii aside: they touch after
  // about 1 ms, when b crosses the face, for about 2.5 ms.
  const Eigen::Vector3d b0(kL - 0.12 * kR, 0.3 * kR, 0), a0 = b0 - Eigen::Vector3d(2.02 * kR, 0.3 * kR, 0);
  const Eigen::Vector3d offset(0.5 * kL, 0, 0);
  AddBall(per, mp, a0, va);
  AddBall(per, mp, b0, vb);
  AddBall(ref, mr, a0 - offset, va);
  AddBall(ref, mr, b0 - offset, vb);
  ASSERT_TRUE(per.Initialize().ok());
  ASSERT_TRUE(ref.Initialize().ok());
  ASSERT_EQ(per.time_step(), ref.time_step());
  int straddling_contacts = 0, contact_steps = 0;
  const int steps = static_cast<int>(0.06 / per.time_step());
  for (int step = 0; step < steps; ++step) {
    per.Step();
    ref.Step();
    ASSERT_EQ(per.num_contacts(), ref.num_contacts()) << "step " << step;
    const Snapshot a = per.TakeSnapshot(), b = ref.TakeSnapshot();
    Eigen::Vector3d dp = a.bodies[1].position - a.bodies[0].position;
    dp.x() -= kL * std::round(dp.x() / kL);
    const Eigen::Vector3d dr = b.bodies[1].position - b.bodies[0].position;
    ASSERT_LT((dp - dr).norm(), 1e-12) << "step " << step;
    for (int k = 0; k < 2; ++k) {
      EXPECT_GE(a.bodies[k].position.x(), 0.0);
      EXPECT_LT(a.bodies[k].position.x(), kL);
      ASSERT_LT((a.bodies[k].velocity - b.bodies[k].velocity).norm(), 1e-12) << "step " << step;
      ASSERT_LT((a.bodies[k].angular_velocity - b.bodies[k].angular_velocity).norm(), 1e-9);
    }
    // The wrapped body positions: one below the face, one just past it (near x = 0).
    if (per.num_contacts() == 1) {
      ++contact_steps;
      const double xa = a.bodies[0].position.x(), xb = a.bodies[1].position.x();
      if (std::abs(xa - xb) > 0.5 * kL) ++straddling_contacts;
    }
    const Eigen::Vector3d p = a.bodies[0].mass * a.bodies[0].velocity +
                              a.bodies[1].mass * a.bodies[1].velocity;
    const double m = a.bodies[0].mass;
    ASSERT_LT((p - m * (va + vb)).norm(), 1e-12 * m) << "step " << step;
  }
  EXPECT_GT(contact_steps, 20);
  EXPECT_GT(straddling_contacts, 5);  // the contact lived on across the face
  // After the collision the two drift on apart: they ended it moving away from each other.
  const Snapshot end = per.TakeSnapshot();
  EXPECT_GT(end.bodies[1].velocity.x(), end.bodies[0].velocity.x());
}

// One ball at 1 m/s through a 0.1 m period for 0.35 s: it crosses three times and ends where
// the period puts it, with its velocity unchanged. Alone, nothing moves against it, so only the
// rule of a build every quarter period moved puts it back into the box (14 builds).
TEST(PeriodicTest, ALoneBallCrossesAgainAndAgainWithItsMomentum) {
  Simulation sim(NoGravity(true));
  const int mat = Material1(sim);
  AddBall(sim, mat, {0.05, 0, 0}, {1.0, 0, 0});
  ASSERT_TRUE(sim.Initialize().ok());
  const long steps = std::lround(0.35 / sim.time_step());
  sim.Run(steps);
  const Snapshot s = sim.TakeSnapshot();
  const double travelled = 0.05 + 1.0 * steps * sim.time_step();
  EXPECT_NEAR(s.bodies[0].position.x(), travelled - kL * std::floor(travelled / kL), 1e-12);
  EXPECT_EQ(s.bodies[0].velocity.x(), 1.0);
  EXPECT_GE(sim.neighbor_builds(), 14);  // it was put back at builds
  EXPECT_LE(sim.neighbor_builds(), 15);
}

// 288 balls in a box periodic in x and y over a frictionless floor, given random horizontal
// velocities, 3000 steps: the contacts the engine counts are those of a brute-force search over
// the nearest images (every step of the last 200), and the momentum along x and y (no external
// force acts along them) stays what it was.
TEST(PeriodicTest, TwoPeriodicAxesContactsAreThoseOfAllNearestImagesAndMomentumIsKept) {
  SimulationOptions o;
  o.threads = 2;
  o.periodic[0] = {true, -0.05, 0.05};
  o.periodic[1] = {true, 0.0, 0.08};
  Simulation sim(o);
  Material m;
  m.shear_modulus = 1e6;
  const int mat = sim.AddMaterial(m);
  InteractionProps ip;
  ip.restitution = 0.5;
  ip.sliding_friction = 0.4;
  sim.SetDefaultInteraction(ip);
  Material slick = m;
  slick.name = "slick";
  const int floor_mat = sim.AddMaterial(slick);
  InteractionProps none = ip;
  none.sliding_friction = 0;
  sim.SetInteraction(mat, floor_mat, none);
  sim.AddPlane("floor", {0, 0, 0}, {0, 0, 1}, floor_mat);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  // A lattice of 8 x 6 x 6 sites 12.5, 13.3 and 10.5 mm apart, jittered by up to 1 mm
  // across: 288 balls falling onto the floor, some touching through the faces.
  int n = 0;
  for (int iz = 0; iz < 6; ++iz)
    for (int iy = 0; iy < 6; ++iy)
      for (int ix = 0; ix < 8; ++ix, ++n) {
        const Eigen::Vector3d x(-0.05 + 0.0125 * ix + 0.001 * u(rng),
                                0.0133 * iy + 0.001 * u(rng), kR + 0.0105 * iz);
        AddBall(sim, mat, x, {0.3 * u(rng), 0.3 * u(rng), 0});
      }
  ASSERT_TRUE(sim.Initialize().ok()) << sim.Initialize().message();
  auto momentum = [&] {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const BodyState& b : sim.TakeSnapshot().bodies) p += b.mass * b.velocity;
    return p;
  };
  const Eigen::Vector3d p0 = momentum();
  const double scale = sim.TakeSnapshot().bodies[0].mass * 0.3 * n;
  int across = 0;
  for (int step = 0; step < 3000; ++step) {
    sim.Step();
    if (step < 2800) continue;
    const Snapshot s = sim.TakeSnapshot();
    int brute = 0;
    for (size_t i = 0; i < s.spheres.size(); ++i)
      for (size_t j = i + 1; j < s.spheres.size(); ++j) {
        Eigen::Vector3d d = s.spheres[j].position - s.spheres[i].position;
        const Eigen::Vector3d raw = d;
        d.x() -= 0.1 * std::round(d.x() / 0.1);
        d.y() -= 0.08 * std::round(d.y() / 0.08);
        if (d.norm() < 2 * kR) {
          ++brute;
          if ((raw - d).norm() > 0.01) ++across;
        }
      }
    ASSERT_EQ(sim.num_contacts(), brute) << "step " << step;
  }
  EXPECT_GT(across, 0);  // some contacts were through the faces
  const Eigen::Vector3d p = momentum();
  EXPECT_NEAR(p.x(), p0.x(), 1e-9 * scale);
  EXPECT_NEAR(p.y(), p0.y(), 1e-9 * scale);
  for (const BodyState& b : sim.TakeSnapshot().bodies) {
    EXPECT_GE(b.position.x(), -0.05);
    EXPECT_LT(b.position.x(), 0.05);
    EXPECT_GE(b.position.y(), 0.0);
    EXPECT_LT(b.position.y(), 0.08);
  }
}

// A gas of 216 balls in a box periodic along all three axes, no gravity, no walls: the same
// checks (contacts against the brute-force nearest-image search, momentum along every axis).
TEST(PeriodicTest, ThreePeriodicAxesAGasKeepsItsMomentumAndItsContactsAreAllFound) {
  SimulationOptions o = NoGravity(false);
  o.threads = 2;
  for (int a = 0; a < 3; ++a) o.periodic[a] = {true, 0.0, 0.072};
  Simulation sim(o);
  const int mat = Material1(sim);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int iz = 0; iz < 6; ++iz)
    for (int iy = 0; iy < 6; ++iy)
      for (int ix = 0; ix < 6; ++ix)
        AddBall(sim, mat,
                Eigen::Vector3d(0.012 * ix + 0.0009 * u(rng), 0.012 * iy + 0.0009 * u(rng),
                                0.012 * iz + 0.0009 * u(rng)),
                {0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)});
  ASSERT_TRUE(sim.Initialize().ok());
  auto momentum = [&] {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const BodyState& b : sim.TakeSnapshot().bodies) p += b.mass * b.velocity;
    return p;
  };
  const Eigen::Vector3d p0 = momentum();
  const double scale = sim.TakeSnapshot().bodies[0].mass * 0.5 * 216;
  long touching = 0;
  for (int step = 0; step < 2000; ++step) {
    sim.Step();
    if (step % 10 != 0) continue;
    const Snapshot s = sim.TakeSnapshot();
    int brute = 0;
    for (size_t i = 0; i < s.spheres.size(); ++i)
      for (size_t j = i + 1; j < s.spheres.size(); ++j) {
        Eigen::Vector3d d = s.spheres[j].position - s.spheres[i].position;
        for (int a = 0; a < 3; ++a) d[a] -= 0.072 * std::round(d[a] / 0.072);
        brute += d.norm() < 2 * kR;
      }
    ASSERT_EQ(sim.num_contacts(), brute) << "step " << step;
    touching += brute;
  }
  EXPECT_GT(touching, 50);  // the gas collides
  EXPECT_LT((momentum() - p0).norm(), 1e-9 * scale);
}

TEST(PeriodicTest, APeriodTooShortOrEmptyIsRefusedNamingTheAxis) {
  SimulationOptions o = NoGravity(false);
  o.periodic[1] = {true, 0.0, 0.03};  // < 3 x (2 x 5 mm + 2.5 mm) = 37.5 mm
  Simulation sim(o);
  const int mat = Material1(sim);
  AddBall(sim, mat, {0, 0.01, 0}, {0, 0, 0});
  const Status st = sim.Initialize();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("periodic y: the period"), std::string::npos) << st.message();
  SimulationOptions bad = NoGravity(false);
  bad.periodic[2] = {true, 1.0, 1.0};
  EXPECT_NE(bad.Validate().message().find("periodic z: hi must exceed lo"), std::string::npos);
}

}  // namespace
}  // namespace dem
