#include "worker/scene/scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>

#include "worker/scene/runner.h"
#include "worker/scene/scene_builder.h"
#include "tests/scene/scene_test_util.h"

namespace dem::scene {
namespace {

using testutil::Patch;
using testutil::ReadAll;

// A small valid scene; tests patch one piece of it at a time.
const char kBase[] = R"({
  "materials": [
    {"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25},
    {"name": "steel", "density": 7800, "youngs_modulus": 2e7}
  ],
  "default_interaction": {"restitution": 0.5, "sliding_friction": 0.5},
  "interactions": [{"materials": ["grain", "steel"], "sliding_friction": 0.3}],
  "templates": [
    {"name": "ball", "material": "grain", "sphere": {"radius": 0.002}},
    {"name": "pair", "spheres": [{"center": [-0.001, 0, 0], "radius": 0.002},
                                 {"center": [0.001, 0, 0], "radius": 0.002}]}
  ],
  "walls": [
    {"name": "floor", "type": "plane", "material": "steel", "normal": [0, 0, 1]},
    {"name": "bin", "type": "box", "lo": [-0.05, -0.05, 0], "hi": [0.05, 0.05, 0.1],
     "open_top": true},
    {"name": "gate", "type": "rectangle", "center": [0, 0, 0.05], "half_u": [0.01, 0, 0],
     "half_v": [0, 0.01, 0], "motion": {"keyframes": [{"time": 0, "offset": [0, 0, 0]},
                                                      {"time": 0.1, "offset": [0, 0, 0.01]}],
                                        "remove_at": 0.2}}
  ],
  "insertion": [
    {"name": "fill", "template": "ball", "count": 200, "seed": 3,
     "region": {"lo": [-0.05, -0.05, 0], "hi": [0.05, 0.05, 0.1]}}
  ],
  "stages": {"run": {"time": 0.01}},
  "outputs": {"timeseries_interval": 0.002, "snapshot_interval": 0.005}
})";

Result<Scene> Parse(const std::string& text) { return ParseScene(text, "scene.json", ""); }

TEST(SceneTest, BaseSceneParsesWithDefaults) {
  Result<Scene> s = Parse(kBase);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->materials.size(), 2u);
  EXPECT_DOUBLE_EQ(s->materials[1].YoungsModulus(), 2e7);
  EXPECT_DOUBLE_EQ(s->materials[1].poisson_ratio, 0.25);        // default
  EXPECT_EQ(s->templates[1].material, "grain");                 // default: the first material
  EXPECT_DOUBLE_EQ(s->interactions[0].props.restitution, 0.5);  // inherited from the default
  EXPECT_DOUBLE_EQ(s->interactions[0].props.sliding_friction, 0.3);
  EXPECT_EQ(s->walls[2].motion.keyframes.size(), 2u);
  EXPECT_TRUE(s->WallsMove());
  EXPECT_DOUBLE_EQ(s->LastWallEvent(), 0.2);
  EXPECT_FALSE(s->settle.enabled);
  EXPECT_DOUBLE_EQ(s->run.time, 0.01);
  EXPECT_TRUE(s->outputs.vtp);
  EXPECT_FALSE(s->outputs.csv);
  EXPECT_EQ(s->insertion[0].count, 200);
  EXPECT_DOUBLE_EQ(s->options.rayleigh_fraction, 0.2);
}

struct BadCase {
  const char* from;
  const char* to;
  const char* expect;  // substring of the one-line message
};

TEST(SceneTest, BadScenesGiveOneLineErrorsNamingFieldAndRange) {
  const BadCase cases[] = {
      {"\"density\": 7800", "\"density\": -5",
       "scene.json: materials[1].density: must be > 0 kg/m^3, got -5 (line 4"},
      {"\"poisson_ratio\": 0.25", "\"poisson_ratio\": 0.5",
       "materials[0].poisson_ratio: must be in [0, 0.5), got 0.5"},
      {"\"density\": 2500", "\"densty\": 2500",
       "materials[0]: unknown key \"densty\" (allowed: name, density, shear_modulus, "
       "youngs_modulus, poisson_ratio)"},
      {"\"youngs_modulus\": 2e7", "\"youngs_modulus\": 2e7, \"shear_modulus\": 1e6",
       "materials[1].youngs_modulus: give shear_modulus or youngs_modulus, not both"},
      {"{\"restitution\": 0.5,", "{\"restitution\": 0,",
       "default_interaction.restitution: must be in (0, 1], got 0"},
      {"\"sliding_friction\": 0.3", "\"rolling_model\": \"spring\"",
       "interactions[0].rolling_model: unknown rolling model \"spring\" (allowed: none, cdt, "
       "cdt_liggghts, epsd)"},
      {"[\"grain\", \"steel\"]", "[\"grain\", \"glass\"]",
       "interactions[0].materials[1]: unknown material \"glass\" (defined: grain, steel)"},
      {"\"sphere\": {\"radius\": 0.002}", "\"sphere\": {\"radius\": 0}",
       "templates[0].sphere.radius: must be > 0 m, got 0"},
      {"\"type\": \"plane\"", "\"type\": \"cylinder\"",
       "walls[0].type: unknown wall type \"cylinder\" (allowed: plane, rectangle, box, mesh, terrain)"},
      {"\"hi\": [0.05, 0.05, 0.1],", "\"hi\": [0.05, 0.05, -0.1],",
       "walls[1].hi[2]: must be > lo[2] (0 m), got -0.1"},
      {"{\"time\": 0.1, \"offset\"", "{\"time\": 0, \"offset\"",
       "walls[2].motion.keyframes[1].time: keyframe times must increase: 0 s follows 0 s"},
      {"\"remove_at\": 0.2", "\"remove_at\": -1", "walls[2].motion.remove_at: must be >= 0 s"},
      {"\"count\": 200", "\"count\": -3",
       "insertion[0].count: must be an integer in [1, 100000000], got -3"},
      {"\"count\": 200", "\"count\": 200, \"mass\": 1",
       "insertion[0]: give exactly one of \"count\" (bodies) or \"mass\" (kg)"},
      {"\"template\": \"ball\"", "\"template\": \"cube\"",
       "insertion[0].template: unknown template \"cube\" (defined: ball, pair)"},
      {"\"region\": {\"lo\": [-0.05, -0.05, 0], \"hi\": [0.05, 0.05, 0.1]}", "\"min_gap\": 0",
       "insertion[0].region: required field is missing"},
      {"\"template\": \"ball\", \"count\": 200",
       "\"templates\": [{\"template\": \"ball\", \"mass_fraction\": 0.5}, "
       "{\"template\": \"pair\", \"mass_fraction\": 0.4}], \"mass\": 0.1",
       "insertion[0].templates: mass_fraction values must sum to 1, got 0.9"},
      {"{\"run\": {\"time\": 0.01}}", "{\"run\": {}}",
       "stages.run: give an end \"time\" (s), an \"at_rest\" criterion, or both"},
      {"{\"run\": {\"time\": 0.01}}", "{\"run\": {\"at_rest\": {\"sustain\": 0.1}}}",
       "stages.run.at_rest.kinetic_energy_per_body: required field is missing"},
      {"\"snapshot_interval\": 0.005", "\"formats\": [\"png\"]",
       "outputs.formats[0]: unknown format \"png\" (allowed: vtp, csv)"},
      {"\"timeseries_interval\": 0.002", "\"timeseries_interval\": 0",
       "outputs.timeseries_interval: must be > 0 s, got 0"},
      {"\"materials\": [\n", "\"simulation\": {\"rayleigh_fraction\": 1.5},\n\"materials\": [\n",
       "simulation.rayleigh_fraction: must be in (0, 1], got 1.5"},
      {"\"materials\": [\n", "\"simulation\": {\"gravity\": [0, -9.81]},\n\"materials\": [\n",
       "simulation.gravity: must be an array of 3 numbers [x, y, z] in m/s^2, got 2 elements"},
      {"\"materials\": [\n", "\"simulation\": {\"threads\": 2.5},\n\"materials\": [\n",
       "simulation.threads: must be an integer in [0, 1024], got 2.5"},
      {"\"stages\"", "\"stage\"", "scene.json: unknown key \"stage\" (allowed: description,"},
      {"\"open_top\": true}", "\"open_top\": true,}", "scene.json: trailing comma before '}'"},
      {"\"normal\": [0, 0, 1]", "\"normal\": [0, 0, 0]",
       "walls[0].normal: must be a non-zero vector"},
      {"\"half_v\": [0, 0.01, 0]", "\"half_v\": [0.01, 0.01, 0]",
       "walls[2].half_v: must be perpendicular to half_u"},
      {"\"seed\": 3", "\"seed\": 3, \"packing\": \"hexagonal\"",
       "insertion[0].packing: unknown packing \"hexagonal\" (allowed: random, lattice)"},
      {"\"insertion\": [", "\"sinks\": [{\"type\": \"drain\"}],\n  \"insertion\": [",
       "sinks[0].type: unknown sink type \"drain\" (allowed: half_space, box)"},
      {"\"insertion\": [", "\"sinks\": [{\"name\": \"x\"}],\n  \"insertion\": [",
       "sinks[0]: \"type\" is required: one of \"half_space\", \"box\""},
      {"\"insertion\": [",
       "\"sinks\": [{\"type\": \"half_space\", \"point\": [0, 0, 0], \"normal\": [0, 0, 0]}],\n"
       "  \"insertion\": [",
       "sinks[0].normal: must not be zero"},
      {"\"insertion\": [",
       "\"sinks\": [{\"type\": \"box\", \"lo\": [0, 0, 0], \"hi\": [1, 1, 0]}],\n  \"insertion\": [",
       "sinks[0].hi[2]: must be > lo[2] (0 m), got 0"},
      {"\"insertion\": [",
       "\"sinks\": [{\"type\": \"box\", \"lo\": [0, 0, 0], \"hi\": [1, 1, 1], \"point\": [0, 0, 0]}],"
       "\n  \"insertion\": [",
       "sinks[0]: unknown key \"point\" (allowed: name, type, lo, hi)"},
      {"\"insertion\": [",
       "\"sinks\": [{\"name\": \"a\", \"type\": \"half_space\", \"point\": [0, 0, 0], "
       "\"normal\": [0, 0, 1]}, {\"name\": \"a\", \"type\": \"box\", \"lo\": [0, 0, 0], "
       "\"hi\": [1, 1, 1]}],\n  \"insertion\": [",
       "sinks[1]: duplicate sink name \"a\""},
  };
  for (const BadCase& c : cases) {
    Result<Scene> s = Parse(Patch(kBase, c.from, c.to));
    ASSERT_FALSE(s.ok()) << "accepted: " << c.to;
    const std::string& m = s.status().message();
    EXPECT_EQ(s.status().code(), Status::Code::kInvalidArgument);
    EXPECT_NE(m.find(c.expect), std::string::npos) << "message: " << m << "\nwanted: " << c.expect;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_EQ(m.rfind("scene.json: ", 0), 0u) << m;
    EXPECT_NE(m.find("line "), std::string::npos) << m;
  }
}

TEST(SceneTest, MissingFileIsAnIoError) {
  Result<Scene> s = LoadScene("/nonexistent/scene.json");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), Status::Code::kIoError);
  EXPECT_NE(s.status().message().find("/nonexistent/scene.json"), std::string::npos);
}

// Largest overlap of bounding spheres between any two bodies (negative: the closest gap).
double WorstOverlap(const Simulation& sim) {
  const Snapshot snap = sim.TakeSnapshot();
  double worst = -INFINITY;
  for (size_t i = 0; i < snap.bodies.size(); ++i) {
    const double ri = sim.prepared_template(snap.bodies[i].template_id).bounding_radius;
    for (size_t j = i + 1; j < snap.bodies.size(); ++j) {
      const double rj = sim.prepared_template(snap.bodies[j].template_id).bounding_radius;
      const double d = (snap.bodies[i].position - snap.bodies[j].position).norm();
      worst = std::max(worst, ri + rj - d);
    }
  }
  return worst;
}

TEST(InsertionTest, CountPlacesExactlyThatManyWithoutOverlapsInsideTheBox) {
  Result<Scene> s = Parse(Patch(kBase, "\"template\": \"ball\"", "\"template\": \"pair\""));
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b->sim->num_bodies(), 200);
  EXPECT_EQ(b->sim->num_spheres(), 400);
  EXPECT_EQ(b->insertion[0].bodies, 200);
  EXPECT_LE(WorstOverlap(*b->sim), 0.0);
  for (const SphereState& sp : b->sim->TakeSnapshot().spheres) {
    // Inside the box and clear of the gate rectangle (z = 0.05, |x|, |y| <= 0.01).
    for (int k = 0; k < 2; ++k) EXPECT_LE(std::abs(sp.position[k]) + sp.radius, 0.05 + 1e-12);
    EXPECT_GE(sp.position.z() - sp.radius, -1e-12);
    if (std::abs(sp.position.x()) <= 0.01 && std::abs(sp.position.y()) <= 0.01) {
      EXPECT_GE(std::abs(sp.position.z() - 0.05), sp.radius - 1e-12);
    }
  }
}

TEST(InsertionTest, SameSeedSameBodies) {
  Result<Scene> s = Parse(kBase);
  ASSERT_TRUE(s.ok());
  Result<BuiltScene> a = BuildSimulation(*s, {.threads = 1});
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(a.ok() && b.ok());
  const Snapshot sa = a->sim->TakeSnapshot(), sb = b->sim->TakeSnapshot();
  ASSERT_EQ(sa.bodies.size(), sb.bodies.size());
  for (size_t i = 0; i < sa.bodies.size(); ++i)
    EXPECT_EQ(sa.bodies[i].position, sb.bodies[i].position);
}

TEST(InsertionTest, MassPlacesTheTargetWithinOneBody) {
  const double target = 0.05;  // kg; one ball is 2500 * 4/3 pi (2 mm)^3 = 8.4e-5 kg
  Result<Scene> s = Parse(Patch(kBase, "\"count\": 200", "\"mass\": 0.05"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  const double m_ball = 2500 * 4.0 / 3.0 * M_PI * 8e-9;
  double placed = 0;
  for (const BodyState& body : b->sim->TakeSnapshot().bodies) placed += body.mass;
  EXPECT_LE(std::abs(placed - target), m_ball);
  EXPECT_NEAR(b->insertion[0].mass, placed, 1e-12);
  EXPECT_LE(WorstOverlap(*b->sim), 0.0);
}

// Issue 18: what a scene implies is refused before a body is placed, with the estimate and
// the limit: 6 million two-sphere clumps (1.2e7 spheres), or 200 balls for 1e9 s.
TEST(InsertionTest, AScenePastTheLimitsIsRefusedBeforePlacing) {
  Result<Scene> s = Parse(Patch(Patch(kBase, "\"count\": 200", "\"count\": 6000000"),
                                "\"template\": \"ball\", \"count\"",
                                "\"template\": \"pair\", \"count\""));
  ASSERT_TRUE(s.ok()) << s.status().message();
  int polls = 0;
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1}, [&] { return ++polls < 0; });
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(b.status().message().find("ask for 1.2e+07 spheres (about 18 GB of memory); at most "
                                      "1e+07"),
            std::string::npos)
      << b.status().message();
  EXPECT_EQ(polls, 0);  // refused before the placement began
  s = Parse(Patch(kBase, "\"run\": {\"time\": 0.01}", "\"run\": {\"time\": 1e9}"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  b = BuildSimulation(*s, {.threads = 1});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("sphere-steps; at most 1e+13"), std::string::npos)
      << b.status().message();
}

// 18.10: a worker told to stop while it placed millions of clumps kept on for over 40 s. The
// placement polls every 256 bodies and stops with Cancelled, saying how far it got.
TEST(InsertionTest, PlacementStopsOnRequestWithinAFewHundredBodies) {
  Result<Scene> s = Parse(Patch(kBase, "\"count\": 200", "\"count\": 600"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  int polls = 0;
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1}, [&] { return ++polls == 2; });
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), Status::Code::kCancelled);
  EXPECT_NE(b.status().message().find("stopped on request after placing 256 of 600 bodies"),
            std::string::npos)
      << b.status().message();
  EXPECT_EQ(polls, 2);
  polls = 0;
  ASSERT_TRUE(BuildSimulation(*s, {.threads = 1}, [&] { return ++polls > 10; }).ok());
  EXPECT_EQ(polls, 3);  // at bodies 0, 256 and 512
}

TEST(InsertionTest, MixPlacesEachShareWithinOneBodyAndUsesItsGroups) {
  const std::string mix =
      "\"templates\": [{\"template\": \"ball\", \"mass_fraction\": 0.7, \"group\": 0}, "
      "{\"template\": \"pair\", \"mass_fraction\": 0.3, \"group\": 1}], \"mass\": 0.04";
  Result<Scene> s = Parse(Patch(kBase, "\"template\": \"ball\", \"count\": 200", mix));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->Groups(), (std::vector<int>{0, 1}));
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  double by_group[2] = {0, 0}, body_mass[2] = {0, 0};
  for (const BodyState& body : b->sim->TakeSnapshot().bodies) {
    by_group[body.group] += body.mass;
    body_mass[body.group] = body.mass;
  }
  EXPECT_LE(std::abs(by_group[0] - 0.028), body_mass[0]);
  EXPECT_LE(std::abs(by_group[1] - 0.012), body_mass[1]);
  EXPECT_LE(WorstOverlap(*b->sim), 0.0);
}

TEST(InsertionTest, ABlockThatCannotFitSaysWhichAndHowMany) {
  Result<Scene> s =
      Parse(Patch(Patch(kBase, "\"count\": 200", "\"count\": 40000, \"max_attempts\": 200"),
                  "\"name\": \"fill\"", "\"name\": \"overfill\""));
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_FALSE(b.ok());
  const std::string& m = b.status().message();
  EXPECT_EQ(b.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(m.find("scene.json: insertion[0] (overfill): could not fit body "), std::string::npos)
      << m;
  EXPECT_NE(m.find("after 200 attempts (placed "), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
}

// Issue 18.1: 1e300 kg of 8.4e-5 kg balls is 1.2e304 bodies, past a long's range; lround's
// overflow came back negative, passed the 1e8 check and aborted in vector::insert. The
// scene's size check refuses it first now (the placer's own check stays behind it).
TEST(InsertionTest, AMassNeedingMoreBodiesThanALongHoldsIsRefused) {
  for (const char* mass : {"\"mass\": 1e300", "\"mass\": 1e10"}) {
    Result<Scene> s = Parse(Patch(kBase, "\"count\": 200", mass));
    ASSERT_TRUE(s.ok()) << s.status().message();
    Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
    ASSERT_FALSE(b.ok()) << mass;
    EXPECT_EQ(b.status().code(), Status::Code::kInvalidArgument);
    EXPECT_NE(b.status().message().find("spheres (about"), std::string::npos)
        << b.status().message();
    EXPECT_NE(b.status().message().find("at most 1e+07"), std::string::npos)
        << b.status().message();
  }
}

// A lattice block: 13,000 balls of 2 mm in the 0.1 m box fill 44 % of it with their bounding
// spheres, past random sequential insertion's jamming limit (about 38 %), which gives up; on the
// cubic lattice of pitch 4 mm (a hair more; 24^3 = 13,824 sites in the 96 mm the centres may
// span) they fit, each at a site, none overlapping; one more than there are sites is refused
// saying so.
TEST(InsertionTest, ALatticeBlockFitsWhatRandomInsertionCannot) {
  const std::string dense = Patch(kBase, "\"count\": 200", "\"count\": 13000, \"max_attempts\": 200");
  Result<Scene> random = Parse(dense);
  ASSERT_TRUE(random.ok()) << random.status().message();
  Result<BuiltScene> rb = BuildSimulation(*random, {.threads = 1});
  ASSERT_FALSE(rb.ok());
  EXPECT_NE(rb.status().message().find("after 200 attempts"), std::string::npos);

  Result<Scene> lattice = Parse(Patch(dense, "\"seed\": 3", "\"seed\": 3, \"packing\": \"lattice\""));
  ASSERT_TRUE(lattice.ok()) << lattice.status().message();
  EXPECT_TRUE(lattice->insertion[0].lattice);
  Result<BuiltScene> lb = BuildSimulation(*lattice, {.threads = 1});
  ASSERT_TRUE(lb.ok()) << lb.status().message();
  ASSERT_EQ(lb->sim->num_bodies(), 13000);
  // Sites: 24 per axis, pitch 4 mm (+1e-9 relative), centred in the region.
  const double pitch = 0.004 * (1 + 1e-9);
  for (const BodyState& b : lb->sim->TakeSnapshot().bodies) {
    for (int i = 0; i < 3; ++i) {
      const double start = (i < 2 ? 0.0 : 0.05) - 11.5 * pitch;
      const double k = (b.position[i] - start) / pitch;
      ASSERT_NEAR(k, std::round(k), 1e-6) << "body " << b.id << " axis " << i;
      ASSERT_GE(std::round(k), 0);
      ASSERT_LE(std::round(k), 23);
    }
  }
  EXPECT_LE(WorstOverlap(*lb->sim), 1e-15);

  Result<Scene> over = Parse(Patch(Patch(dense, "\"count\": 13000", "\"count\": 13825"), "\"seed\": 3",
                                   "\"seed\": 3, \"packing\": \"lattice\""));
  ASSERT_TRUE(over.ok());
  Result<BuiltScene> ob = BuildSimulation(*over, {.threads = 1});
  ASSERT_FALSE(ob.ok());
  EXPECT_NE(ob.status().message().find("could not fit body 13825 of 13825: every site of the "
                                       "lattice of template \"ball\" (13824) is taken or blocked"),
            std::string::npos)
      << ob.status().message();
}

TEST(InsertionTest, RegionSmallerThanTheBodyIsAnError) {
  Result<Scene> s =
      Parse(Patch(kBase, "\"hi\": [0.05, 0.05, 0.1]}}", "\"hi\": [0.05, 0.05, 0.003]}}"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("region is too small along z"), std::string::npos)
      << b.status().message();
}

TEST(RunnerTest, ShortRunWritesEveryOutput) {
  Result<Scene> s = Parse(Patch(kBase, "\"count\": 200", "\"count\": 30"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  s->outputs.csv = true;
  s->outputs.checkpoint_interval = 0.005;
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  const std::string dir = ::testing::TempDir() + "/scene_runner_test";
  std::filesystem::remove_all(dir);
  RunnerOptions ro;
  ro.out_dir = dir;
  ro.progress = nullptr;
  Result<RunSummary> r = RunScene(*s, &*b, ro);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->stop_reason, StopReason::kEndTime);
  EXPECT_NEAR(r->simulated_time, 0.01, b->sim->time_step());
  EXPECT_EQ(r->bodies, 30);
  EXPECT_EQ(r->snapshots, 3);  // t = 0, 0.005, 0.01
  for (const char* f : {"timeseries.csv", "summary.json", "snapshots.pvd", "snap_000000.vtp",
                        "snap_000002.csv", "walls_000002.vtp", "checkpoint.bin"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  }
  const std::string ts = ReadAll(dir + "/timeseries.csv");
  // The walls' loads follow (tests/scene/wall_loads_test.cc), six columns per wall.
  std::string header = "time_s,step,ke_trans_g0_J,ke_rot_g0_J,contacts_g0_g0,fn_mean_g0_g0_N,"
                       "contacts_g0_wall,fn_mean_g0_wall_N,ke_total_J,max_speed_m_s";
  for (const char* w : {"floor", "bin", "gate"})
    for (const char* p : {"fx_N", "fy_N", "fz_N", "tx_N_m", "ty_N_m", "tz_N_m"})
      header.append(",load_").append(w).append("_").append(p);
  EXPECT_EQ(ts.rfind(header + "\n", 0), 0u) << ts.substr(0, ts.find('\n'));
  EXPECT_GE(std::count(ts.begin(), ts.end(), '\n'), 6);  // header + t = 0, 0.002, ... 0.01
  const std::string summary = ReadAll(dir + "/summary.json");
  EXPECT_NE(summary.find("\"stop_reason\": \"end_time\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"bodies\": 30"), std::string::npos) << summary;
}

// A sink under a hole in the floor: the bodies that fall through are removed and counted in
// summary.json by sink and group.
TEST(RunnerTest, ASinkRemovesWhatFallsThroughAndTheSummaryCountsIt) {
  std::string text = Patch(kBase, "\"count\": 200", "\"count\": 30");
  // No floor plane and no bin: bodies fall freely from the region into the sink below.
  text = Patch(text, "{\"name\": \"floor\", \"type\": \"plane\", \"material\": \"steel\", \"normal\": [0, 0, 1]},\n", "");
  text = Patch(text, "{\"name\": \"bin\", \"type\": \"box\", \"lo\": [-0.05, -0.05, 0], \"hi\": [0.05, 0.05, 0.1],\n     \"open_top\": true},\n", "");
  text = Patch(text, "\"insertion\": [",
               "\"sinks\": [{\"name\": \"drain\", \"type\": \"half_space\", \"point\": [0, 0, -0.02], "
               "\"normal\": [0, 0, 1]}],\n  \"insertion\": [");
  text = Patch(text, "{\"run\": {\"time\": 0.01}}", "{\"run\": {\"time\": 0.2}}");
  Result<Scene> s = Parse(text);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->sinks.size(), 1u);
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  const double mass = 30 * b->sim->prepared_template(0).props.mass;
  const std::string dir = ::testing::TempDir() + "/scene_sink_test";
  std::filesystem::remove_all(dir);
  RunnerOptions ro;
  ro.out_dir = dir;
  ro.progress = nullptr;
  Result<RunSummary> r = RunScene(*s, &*b, ro);
  ASSERT_TRUE(r.ok()) << r.status().message();
  // From at most 0.1 m up, 0.12 m of fall takes 0.16 s: all of them are gone by 0.2 s.
  EXPECT_EQ(r->bodies, 30);
  EXPECT_EQ(r->bodies_at_end, 0);
  ASSERT_EQ(r->removed.size(), 1u);
  EXPECT_EQ(r->removed[0].bodies, 30);
  EXPECT_NEAR(r->removed[0].mass, mass, 1e-12 * mass);
  const std::string summary = ReadAll(dir + "/summary.json");
  EXPECT_NE(summary.find("\"bodies_at_end\": 0"), std::string::npos) << summary;
  EXPECT_NE(summary.find("{\"sink\": \"drain\", \"group\": 0, \"bodies\": 30, \"mass_kg\": "),
            std::string::npos)
      << summary;
  // timeseries.csv counts them as they go: nothing before the lowest can have fallen 22 mm
  // (0.067 s), never fewer than a row before, and all 30 (their whole mass) at the end.
  std::istringstream ts(ReadAll(dir + "/timeseries.csv"));
  std::string line;
  std::getline(ts, line);
  ASSERT_NE(line.find(",removed_g0_bodies,removed_g0_kg"), std::string::npos) << line;
  ASSERT_EQ(line.rfind(",removed_g0_bodies,removed_g0_kg"),
            line.size() - std::string(",removed_g0_bodies,removed_g0_kg").size());
  long last = 0;
  double t = 0, kg = 0;
  int rows = 0;
  while (std::getline(ts, line)) {
    const size_t c2 = line.rfind(','), c1 = line.rfind(',', c2 - 1);
    const long n = std::stol(line.substr(c1 + 1, c2 - c1 - 1));
    t = std::stod(line.substr(0, line.find(',')));
    kg = std::stod(line.substr(c2 + 1));
    if (t < 0.06) {
      EXPECT_EQ(n, 0) << line;
    }
    EXPECT_GE(n, last) << line;
    last = n;
    ++rows;
  }
  EXPECT_GT(rows, 90);
  EXPECT_EQ(last, 30);
  EXPECT_NEAR(kg, mass, 1e-8 * mass);
  std::filesystem::remove_all(dir);
}

TEST(RunnerTest, SettleThenStopAtRest) {
  // Bodies resting on the floor: settled and at rest as soon as the criteria allow.
  const std::string rest =
      "{\"settle\": {\"kinetic_energy_per_body\": 1, \"min_time\": 0.002, \"sustain\": 0.001}, "
      "\"run\": {\"time\": 1, \"at_rest\": {\"kinetic_energy_per_body\": 1, \"sustain\": 0.003, "
      "\"min_time\": 0.005}}}";
  Result<Scene> s = Parse(
      Patch(Patch(kBase, "{\"run\": {\"time\": 0.01}}", rest), "\"count\": 200", "\"count\": 10"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  const std::string dir = ::testing::TempDir() + "/scene_runner_rest";
  RunnerOptions ro;
  ro.out_dir = dir;
  ro.progress = nullptr;
  Result<RunSummary> r = RunScene(*s, &*b, ro);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->settle_reason, SettleReason::kSettled);
  EXPECT_GE(r->settle_time, 0.002);
  EXPECT_EQ(r->stop_reason, StopReason::kAtRest);
  EXPECT_GE(r->simulated_time, 0.005);
  EXPECT_LT(r->simulated_time, 0.02);
  // The gate's schedule was shifted onto the engine clock: removal at 0.2 s of the run stage.
  const int gate = b->sim->FindWall("gate");
  EXPECT_NEAR(b->sim->walls()[gate].motion.remove_at, r->settle_time + 0.2, 1e-12);
}

// A run stopped twice (while settling, then while running) and resumed each time writes the
// same files as one never stopped: timeseries.csv and the snapshots byte for byte, the same
// summary apart from the wall time; and the resume point is gone once it has finished.
class ResumeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string stages =
        "{\"settle\": {\"kinetic_energy_per_body\": 1e-9, \"min_time\": 0.01, \"max_time\": 0.03}, "
        "\"run\": {\"time\": 0.03}}";
    // The gate becomes a shelf across the bin at z = 0.02 m that the fill falls onto while
    // settling and that goes 0.01 s into the run (after the second stop): a resumed run must
    // put the schedule on the engine's clock again.
    std::string text = Patch(Patch(kBase, "{\"run\": {\"time\": 0.01}}", stages),
                             "\"count\": 200", "\"count\": 60");
    text = Patch(text, "\"center\": [0, 0, 0.05], \"half_u\": [0.01, 0, 0]",
                 "\"center\": [0, 0, 0.02], \"half_u\": [0.05, 0, 0]");
    text = Patch(text, "\"half_v\": [0, 0.01, 0]", "\"half_v\": [0, 0.05, 0]");
    text = Patch(text, "\"remove_at\": 0.2", "\"remove_at\": 0.01");
    text = Patch(text, "\"region\": {\"lo\": [-0.05, -0.05, 0]",
                 "\"region\": {\"lo\": [-0.05, -0.05, 0.025]");
    Result<Scene> s = Parse(text);
    ASSERT_TRUE(s.ok()) << s.status().message();
    scene_ = *s;
    scene_.outputs.csv = true;
    scene_.outputs.vtp = false;
  }

  // Runs the scene into `dir`; `cancel_at_poll` > 0 stops it at that cancellation poll.
  Result<RunSummary> Run(const std::string& dir, bool resume, int cancel_at_poll,
                         const std::string& key = "k", bool must_match = true,
                         std::function<void(long)> on_point_ignored = nullptr) {
    Result<BuiltScene> b = BuildSimulation(scene_, {.threads = 2});
    if (!b.ok()) return b.status();
    RunnerOptions ro;
    ro.out_dir = dir;
    ro.progress = nullptr;
    ro.resume_interval_s = 1e9;  // points on cancelling only
    ro.resume = resume;
    ro.resume_key = key;
    ro.resume_key_must_match = must_match;
    ro.on_point_ignored = std::move(on_point_ignored);
    int polls = 0;
    ro.cancelled = [&] { return ++polls == cancel_at_poll; };
    ro.save_state = [] { return std::string("caller state"); };
    ro.load_state = [this](const std::string& s) {
      loaded_ = s;
      return Status::Ok();
    };
    return RunScene(scene_, &*b, ro);
  }

  static std::string WithoutWallTime(const std::string& summary) {
    std::string out;
    std::istringstream in(summary);
    for (std::string line; std::getline(in, line);)
      if (line.find("wall_time_s") == std::string::npos) out += line + "\n";
    return out;
  }

  Scene scene_;
  std::string loaded_;
};

TEST_F(ResumeTest, StoppedAndResumedRunWritesTheSameFiles) {
  const std::string ref = ::testing::TempDir() + "/resume_ref";
  const std::string dir = ::testing::TempDir() + "/resume_cut";
  std::filesystem::remove_all(ref);
  std::filesystem::remove_all(dir);
  Result<RunSummary> a = Run(ref, false, 0);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_EQ(a->stop_reason, StopReason::kEndTime);
  ASSERT_GT(a->settle_steps, 100);

  // Stopped while settling (the 5th poll: step 50), then resumed and stopped again well into
  // the run stage, then resumed to the end.
  Result<RunSummary> b1 = Run(dir, true, 5);
  ASSERT_TRUE(b1.ok()) << b1.status().message();
  EXPECT_EQ(b1->stop_reason, StopReason::kInterrupted);
  EXPECT_EQ(b1->resumed_at_step, -1);
  EXPECT_TRUE(std::filesystem::exists(dir + "/resume_state.bin"));
  Result<ResumePointInfo> info = ReadResumePoint(dir);
  ASSERT_TRUE(info.ok()) << info.status().message();
  EXPECT_TRUE(info->exists);
  EXPECT_EQ(info->stage, Phase::kSettling);
  EXPECT_EQ(info->step, 50);

  const int run_poll = static_cast<int>(a->settle_steps / 10) + 7;  // 70 steps (5 ms) into the run
  Result<RunSummary> b2 = Run(dir, true, run_poll - 5);  // polls counted afresh from step 50
  ASSERT_TRUE(b2.ok()) << b2.status().message();
  EXPECT_EQ(b2->stop_reason, StopReason::kInterrupted);
  EXPECT_EQ(b2->resumed_at_step, 50);
  EXPECT_EQ(loaded_, "caller state");
  info = ReadResumePoint(dir);
  ASSERT_TRUE(info.ok()) << info.status().message();
  EXPECT_EQ(info->stage, Phase::kRunning);
  EXPECT_EQ(info->step, 10L * run_poll);

  Result<RunSummary> b3 = Run(dir, true, 0);
  ASSERT_TRUE(b3.ok()) << b3.status().message();
  EXPECT_EQ(b3->stop_reason, StopReason::kEndTime);
  EXPECT_EQ(b3->resumed_at_step, 10L * run_poll);
  EXPECT_EQ(b3->steps, a->steps);
  EXPECT_EQ(b3->settle_steps, a->settle_steps);
  EXPECT_EQ(b3->snapshots, a->snapshots);
  EXPECT_EQ(ReadAll(dir + "/timeseries.csv"), ReadAll(ref + "/timeseries.csv"));
  for (int k = 0; k < a->snapshots; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "/snap_%06d.csv", k);
    EXPECT_EQ(ReadAll(dir + name), ReadAll(ref + name)) << name;
  }
  EXPECT_EQ(WithoutWallTime(ReadAll(dir + "/summary.json")),
            WithoutWallTime(ReadAll(ref + "/summary.json")));
  EXPECT_FALSE(std::filesystem::exists(dir + "/resume_state.bin"));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().rfind("resume_", 0), std::string::npos)
        << e.path() << " left behind";
}

TEST_F(ResumeTest, APointOfAnotherRunIsRefusedOrIgnored) {
  const std::string dir = ::testing::TempDir() + "/resume_other";
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(Run(dir, true, 5, "case A").ok());
  Result<RunSummary> b = Run(dir, true, 0, "case B");
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), Status::Code::kFailedPrecondition);
  EXPECT_NE(b.status().message().find("resume point of another run (made for \"case A\", this "
                                      "run is \"case B\")"),
            std::string::npos)
      << b.status().message();
  // Not resuming (dem-worker run --fresh): starts afresh and discards the old point.
  Result<RunSummary> c = Run(dir, false, 0, "case B");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->resumed_at_step, -1);
  EXPECT_EQ(c->stop_reason, StopReason::kEndTime);
  EXPECT_FALSE(std::filesystem::exists(dir + "/resume_state.bin"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/resume_50.bin"));
  // demd's workers do not insist (resume_key_must_match off): the point is ignored and the
  // run starts afresh, the runner saying at which step the point stood (the worker logs it).
  ASSERT_TRUE(Run(dir, true, 5, "case A").ok());
  const Result<ResumePointInfo> point = ReadResumePoint(dir);
  ASSERT_TRUE(point.ok() && point->exists);
  std::vector<long> ignored;
  Result<RunSummary> d =
      Run(dir, true, 0, "case B", false, [&](long step) { ignored.push_back(step); });
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->resumed_at_step, -1);
  EXPECT_EQ(ignored, std::vector<long>{point->step});
  // Its own point is taken, not reported.
  ASSERT_TRUE(Run(dir, true, 5, "case B").ok());
  ignored.clear();
  Result<RunSummary> e =
      Run(dir, true, 0, "case B", false, [&](long step) { ignored.push_back(step); });
  ASSERT_TRUE(e.ok()) << e.status().message();
  EXPECT_GT(e->resumed_at_step, 0);
  EXPECT_TRUE(ignored.empty());
}

TEST(ExampleScenesTest, LoadAndBuild) {
  for (const char* name : {"hopper_spheres.json", "clump_column.json"}) {
    const std::string path = std::string(DEMSVC_SOURCE_DIR) + "/examples/" + name;
    Result<Scene> s = LoadScene(path);
    ASSERT_TRUE(s.ok()) << s.status().message();
    Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
    ASSERT_TRUE(b.ok()) << b.status().message();
    EXPECT_GT(b->sim->num_bodies(), 0) << name;
    EXPECT_LE(WorstOverlap(*b->sim), 0.0) << name;
  }
}

}  // namespace
}  // namespace dem::scene
