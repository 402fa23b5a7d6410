// Periodic boundaries in the scene format (simulation.periodic): a layer of balls flowing down
// an inclined, periodic strip (the chute flow the peers set up this way). The insertion keeps
// bodies clear of each other's images across the faces, the snapshots give every body inside
// the box, the flow runs on past the faces; bad periodic fields are named.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "worker/scene/runner.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"
#include "tests/scene/scene_test_util.h"

namespace dem::scene {
namespace {

using testutil::Patch;

// Gravity tilted 20 degrees along +x: a strip 60 x 40 mm, periodic in x and y, over a rough
// floor; 80 balls of 2 mm inserted at random over the whole strip (faces included), their
// centres within 2.5 mm of height: nearly one dense layer, so that without the images' check
// some would overlap through the faces.
const char kStrip[] = R"({
  "simulation": {"gravity": [3.355, 0, -9.218], "periodic": {"x": [0, 0.06], "y": [-0.02, 0.02]}},
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "default_interaction": {"restitution": 0.5, "sliding_friction": 0.5},
  "templates": [{"name": "ball", "sphere": {"radius": 0.002}}],
  "walls": [{"name": "floor", "type": "plane", "normal": [0, 0, 1]}],
  "insertion": [
    {"name": "layer", "template": "ball", "count": 80, "seed": 4, "min_gap": 0.0002,
     "max_attempts": 100000, "region": {"lo": [0, -0.02, 0], "hi": [0.06, 0.02, 0.0065]}}
  ],
  "stages": {"run": {"time": 0.15}},
  "outputs": {"timeseries_interval": 0.05, "snapshot_interval": 0.05, "formats": ["csv"]}
})";

struct Body {
  double x, y, z, vx;
};

// The bodies of a snapshot CSV (columns by name).
std::vector<Body> ReadBodies(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream h(line);
  for (std::string f; std::getline(h, f, ',');) names.push_back(f);
  auto col = [&](const std::string& n) {
    for (size_t k = 0; k < names.size(); ++k)
      if (names[k] == n) return static_cast<int>(k);
    ADD_FAILURE() << "no column " << n;
    return 0;
  };
  const int cx = col("x_m"), cy = col("y_m"), cz = col("z_m"), cv = col("vx_m_s");
  std::vector<Body> out;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream r(line);
    for (std::string f; std::getline(r, f, ',');) v.push_back(std::atof(f.c_str()));
    out.push_back({v[cx], v[cy], v[cz], v[cv]});
  }
  return out;
}

TEST(PeriodicSceneTest, AStripFlowsOnThroughItsFacesWithBodiesKeptClearOfImages) {
  Result<Scene> s = ParseScene(kStrip, "scene.json", "");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  const std::string dir = ::testing::TempDir() + "/periodic_strip";
  std::filesystem::remove_all(dir);
  RunnerOptions ro;
  ro.out_dir = dir;
  ro.progress = nullptr;
  Result<RunSummary> r = RunScene(*s, &*b, ro);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->bodies, 80);

  // At insertion: no two bodies closer than 2 r + gap through any face (nearest images).
  const std::vector<Body> first = ReadBodies(dir + "/snap_000000.csv");
  ASSERT_EQ(first.size(), 80u);
  int near_faces = 0;
  for (size_t i = 0; i < first.size(); ++i) {
    if (first[i].x < 0.004 || first[i].x > 0.056) ++near_faces;
    for (size_t j = i + 1; j < first.size(); ++j) {
      double dx = first[j].x - first[i].x, dy = first[j].y - first[i].y;
      dx -= 0.06 * std::round(dx / 0.06);
      dy -= 0.04 * std::round(dy / 0.04);
      const double dz = first[j].z - first[i].z;
      EXPECT_GE(std::sqrt(dx * dx + dy * dy + dz * dz), 0.004 + 0.0002 - 1e-12)
          << "bodies " << i << " and " << j;
    }
  }
  EXPECT_GT(near_faces, 5);

  // At the end: every body inside the box, on the floor, flowing down the slope; having
  // travelled further than the strip is long, the layer has crossed its face.
  const std::vector<Body> last = ReadBodies(dir + "/snap_000003.csv");
  ASSERT_EQ(last.size(), 80u);
  double vx = 0;
  for (const Body& body : last) {
    EXPECT_GE(body.x, 0.0);
    EXPECT_LT(body.x, 0.06);
    EXPECT_GE(body.y, -0.02);
    EXPECT_LT(body.y, 0.02);
    EXPECT_GT(body.z, 0.0);
    EXPECT_LT(body.z, 0.02);
    vx += body.vx / last.size();
  }
  EXPECT_GT(vx, 0.1);  // m/s, down the slope
}

// One body placed with its centre 1.85-2 mm below the face x = 0.06, a second in a region
// that leaves its centre 2 mm above x = 0: through the face they would be 3.85-4 mm apart,
// closer than 2 r = 4 mm, so the second cannot go in; 0.2 mm further on it can.
TEST(PeriodicSceneTest, ABodyIsNotPlacedOnAnotherThroughAFace) {
  const std::string blocks = R"("insertion": [
    {"name": "a", "template": "ball", "count": 1,
     "region": {"lo": [0.056, -0.002, 0], "hi": [0.06015, 0.002, 0.004]}},
    {"name": "b", "template": "ball", "count": 1, "max_attempts": 200,
     "region": {"lo": [0, -0.002, 0], "hi": [0.004, 0.002, 0.004]}}
  ],)";
  const size_t from = std::string(kStrip).find("\"insertion\"");
  const size_t to = std::string(kStrip).find("\"stages\"");
  std::string text = std::string(kStrip).substr(0, from) + blocks + std::string(kStrip).substr(to);
  Result<Scene> s = ParseScene(text, "scene.json", "");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("insertion[1] (b): could not fit body 1 of 1"),
            std::string::npos) << b.status().message();
  Result<Scene> s2 = ParseScene(
      Patch(text, "\"lo\": [0, -0.002, 0], \"hi\": [0.004,", "\"lo\": [0.0002, -0.002, 0], \"hi\": [0.00425,"),
      "scene.json", "");
  ASSERT_TRUE(s2.ok()) << s2.status().message();
  Result<BuiltScene> b2 = BuildSimulation(*s2, {.threads = 1});
  EXPECT_TRUE(b2.ok()) << b2.status().message();
}

// The same two places with the second body coming from a factory (no gravity): its one body
// due at t = 0.01 s does not fit through the face, and the summary says so; 0.2 mm further on
// it goes in.
TEST(PeriodicSceneTest, AFactoryKeepsClearOfBodiesThroughAFace) {
  const std::string scene = R"({
  "simulation": {"gravity": [0, 0, 0], "periodic": {"x": [0, 0.06]}},
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "templates": [{"name": "ball", "sphere": {"radius": 0.002}}],
  "insertion": [
    {"name": "a", "template": "ball", "count": 1,
     "region": {"lo": [0.056, -0.002, 0], "hi": [0.06015, 0.002, 0.004]}}
  ],
  "factories": [
    {"name": "b", "template": "ball", "rate": 100, "start": 0, "end": 0.01, "interval": 0.01,
     "max_attempts": 200, "region": {"type": "box", "lo": [0, -0.002, 0], "hi": [0.004, 0.002, 0.004]}}
  ],
  "stages": {"run": {"time": 0.015}},
  "outputs": {"snapshot_interval": 0, "timeseries_interval": 0.005}
})";
  auto run = [](const std::string& text, const std::string& name) -> Result<RunSummary> {
    Result<Scene> s = ParseScene(text, "scene.json", "");
    if (!s.ok()) return s.status();
    Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
    if (!b.ok()) return b.status();
    RunnerOptions ro;
    ro.out_dir = ::testing::TempDir() + "/" + name;
    std::filesystem::remove_all(ro.out_dir);
    ro.progress = nullptr;
    return RunScene(*s, &*b, ro);
  };
  Result<RunSummary> blocked = run(scene, "periodic_factory_blocked");
  ASSERT_TRUE(blocked.ok()) << blocked.status().message();
  ASSERT_EQ(blocked->factories.size(), 1u);
  EXPECT_EQ(blocked->factories[0].bodies, 0);
  EXPECT_GE(blocked->factories[0].short_insertions, 1);
  Result<RunSummary> fits = run(
      Patch(scene, "\"lo\": [0, -0.002, 0], \"hi\": [0.004,", "\"lo\": [0.0002, -0.002, 0], \"hi\": [0.00425,"),
      "periodic_factory_fits");
  ASSERT_TRUE(fits.ok()) << fits.status().message();
  EXPECT_EQ(fits->factories[0].bodies, 1);
}

TEST(PeriodicSceneTest, BadPeriodicFieldsAreNamed) {
  struct Case {
    std::string to, expect;
  };
  const std::vector<Case> cases = {
      {"\"periodic\": {}", "simulation.periodic: give at least one periodic axis"},
      {"\"periodic\": {\"x\": [0]}", "simulation.periodic.x: must be [lo, hi] in m"},
      {"\"periodic\": {\"x\": [0.06, 0]}", "simulation.periodic.x: hi must exceed lo, got [0.06, 0]"},
      {"\"periodic\": {\"w\": [0, 1]}", "simulation.periodic"},
  };
  for (const Case& c : cases) {
    Result<Scene> s = ParseScene(
        Patch(kStrip, "\"periodic\": {\"x\": [0, 0.06], \"y\": [-0.02, 0.02]}", c.to), "scene.json", "");
    ASSERT_FALSE(s.ok()) << c.to;
    EXPECT_NE(s.status().message().find(c.expect), std::string::npos) << s.status().message();
  }
  // Shorter than three times (a body's width + skin): refused when the scene is built.
  std::string short_x = Patch(kStrip, "\"x\": [0, 0.06]", "\"x\": [0, 0.01]");
  short_x = Patch(short_x, "\"count\": 80", "\"count\": 5");
  short_x = Patch(short_x, "\"hi\": [0.06,", "\"hi\": [0.01,");
  Result<Scene> s = ParseScene(short_x, "scene.json", "");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("periodic x: the period 0.01"), std::string::npos)
      << b.status().message();
}

}  // namespace
}  // namespace dem::scene
