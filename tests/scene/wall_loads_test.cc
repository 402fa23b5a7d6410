// Loads on walls: the force and torque each wall carries, in timeseries.csv (the mean over each
// row's interval) and summary.json (peaks, impulses), checked against statics (a settled
// column's weight and its moment), momentum (the impulse of a layer of spheres that bounce
// off a plate) and Hertz's impact theory (the peak force of one elastic impact).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "worker/scene/json.h"
#include "worker/scene/runner.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"
#include "tests/scene/scene_test_util.h"

namespace dem::scene {
namespace {

using testutil::Patch;
using testutil::ReadAll;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius = 0.002, kDensity = 2500;
const double kBallMass = kDensity * 4.0 / 3.0 * kPi * kRadius * kRadius * kRadius;

// timeseries.csv as columns by header name (plain names only: no quoted fields).
std::map<std::string, std::vector<double>> ReadColumns(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream h(line);
  for (std::string f; std::getline(h, f, ',');) names.push_back(f);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream r(line);
    size_t k = 0;
    for (std::string f; std::getline(r, f, ',') && k < names.size(); ++k)
      cols[names[k]].push_back(std::stod(f));
  }
  return cols;
}

struct Ran {
  RunSummary summary;
  std::string dir;
  Json json;  // summary.json
  std::unique_ptr<Simulation> sim;
};

Ran RunText(const std::string& text, const std::string& name) {
  Ran out;
  Result<Scene> s = ParseScene(text, "scene.json", "");
  EXPECT_TRUE(s.ok()) << s.status().message();
  if (!s.ok()) return out;
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  EXPECT_TRUE(b.ok()) << b.status().message();
  if (!b.ok()) return out;
  out.dir = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(out.dir);
  RunnerOptions ro;
  ro.out_dir = out.dir;
  ro.progress = nullptr;
  Result<RunSummary> r = RunScene(*s, &*b, ro);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (r.ok()) out.summary = *r;
  Result<Json> j = ParseJson(ReadAll(out.dir + "/summary.json"), "summary.json");
  EXPECT_TRUE(j.ok()) << j.status().message();
  if (j.ok()) out.json = std::move(*j);
  out.sim = std::move(b->sim);
  return out;
}

const Json& WallEntry(const Json& summary, const std::string& wall) {
  static const Json none;
  const Json* loads = summary.Find("wall_loads");
  if (loads == nullptr) return none;
  for (const Json& e : loads->items())
    if (e.Find("wall")->string() == wall) return e;
  return none;
}

double Component(const Json& entry, const char* key, int i) {
  const Json* v = entry.Find(key);
  return v == nullptr ? NAN : v->items()[i].number();
}

// 300 balls settle in a square bin whose four sides are frictionless: the floor then carries
// the whole weight (statics: a frictionless vertical face can push only horizontally), and the
// moment of all the walls' loads about one point P is that of the weight acting at the centre
// of mass, (x_com - P) x M g.
const char kColumn[] = R"({
  "materials": [
    {"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25},
    {"name": "steel", "density": 7800, "youngs_modulus": 2e7},
    {"name": "slick", "density": 7800, "youngs_modulus": 2e7}
  ],
  "default_interaction": {"restitution": 0.5, "sliding_friction": 0.5},
  "interactions": [{"materials": ["grain", "slick"], "sliding_friction": 0}],
  "templates": [{"name": "ball", "material": "grain", "sphere": {"radius": 0.002}}],
  "walls": [
    {"name": "floor", "type": "plane", "material": "steel", "normal": [0, 0, 1],
     "load_point": [0.03, -0.02, 0]},
    {"name": "xlo", "type": "rectangle", "material": "slick", "center": [-0.02, 0, 0.045],
     "half_u": [0, 0.021, 0], "half_v": [0, 0, 0.055], "load_point": [0.03, -0.02, 0]},
    {"name": "xhi", "type": "rectangle", "material": "slick", "center": [0.02, 0, 0.045],
     "half_u": [0, 0.021, 0], "half_v": [0, 0, 0.055], "load_point": [0.03, -0.02, 0]},
    {"name": "ylo", "type": "rectangle", "material": "slick", "center": [0, -0.02, 0.045],
     "half_u": [0.021, 0, 0], "half_v": [0, 0, 0.055], "load_point": [0.03, -0.02, 0]},
    {"name": "yhi", "type": "rectangle", "material": "slick", "center": [0, 0.02, 0.045],
     "half_u": [0.021, 0, 0], "half_v": [0, 0, 0.055], "load_point": [0.03, -0.02, 0]}
  ],
  "insertion": [
    {"name": "fill", "template": "ball", "count": 300, "seed": 5, "packing": "lattice",
     "region": {"lo": [-0.0195, -0.0195, 0], "hi": [0.0195, 0.0195, 0.06]}}
  ],
  "stages": {
    "settle": {"kinetic_energy_per_body": 1e-11, "sustain": 0.02, "min_time": 0.2,
               "max_time": 3},
    "run": {"time": 0.04}
  },
  "outputs": {"timeseries_interval": 0.01, "snapshot_interval": 0}
})";

TEST(WallLoadsTest, ASettledColumnsWeightIsOnTheFloorAndItsMomentAboutAPointIsTheWeights) {
  Ran r = RunText(kColumn, "wall_loads_column");
  ASSERT_EQ(r.summary.settle_reason, SettleReason::kSettled);
  const double weight = 300 * kBallMass * 9.81;  // 0.24655 N
  std::map<std::string, std::vector<double>> ts = ReadColumns(r.dir + "/timeseries.csv");
  ASSERT_EQ(ts.count("load_floor_fz_N"), 1u);
  // The last row: the mean over its 0.01 s. The floor holds the weight to 0.5 %.
  EXPECT_NEAR(-ts["load_floor_fz_N"].back(), weight, 0.005 * weight);
  double fz_sides = 0;
  Vec3 force{}, torque{};
  for (const char* w : {"floor", "xlo", "xhi", "ylo", "yhi"}) {
    const std::string p = std::string("load_") + w + "_";
    if (w != std::string("floor")) fz_sides += std::abs(ts[p + "fz_N"].back());
    force += Vec3{ts[p + "fx_N"].back(), ts[p + "fy_N"].back(), ts[p + "fz_N"].back()};
    torque += Vec3{ts[p + "tx_N_m"].back(), ts[p + "ty_N_m"].back(), ts[p + "tz_N_m"].back()};
  }
  EXPECT_LT(fz_sides, 1e-9 * weight);  // frictionless sides carry nothing vertical
  EXPECT_NEAR(force.z, -weight, 0.005 * weight);
  EXPECT_NEAR(force.x, 0, 0.005 * weight);
  EXPECT_NEAR(force.y, 0, 0.005 * weight);

  // The weight's moment about P = (0.03, -0.02, 0): with g = -9.81 z,
  // (x_com - P) x (0, 0, -W) = W (-(y_com - P_y), x_com - P_x, 0).
  double mx = 0, my = 0, m = 0;
  for (const BodyState& b : r.sim->TakeSnapshot().bodies) {
    mx += b.mass * b.position.x();
    my += b.mass * b.position.y();
    m += b.mass;
  }
  const double xc = mx / m, yc = my / m;
  const double arm_scale = weight * 0.05;  // N m: the weight times the bin's size
  EXPECT_NEAR(torque.x, -weight * (yc + 0.02), 0.005 * arm_scale);
  EXPECT_NEAR(torque.y, weight * (xc - 0.03), 0.005 * arm_scale);
  EXPECT_NEAR(torque.z, 0, 0.005 * arm_scale);

  // The summary names every wall with its load point and the floor's peak at least the mean.
  const Json& floor = WallEntry(r.json, "floor");
  ASSERT_FALSE(floor.is_null());
  EXPECT_EQ(Component(floor, "load_point_m", 0), 0.03);
  EXPECT_EQ(Component(floor, "load_point_m", 1), -0.02);
  EXPECT_GE(floor.Find("peak_force_N")->number(), 0.99 * weight);
  // Over the run's 0.04 s at rest, the floor's impulse is the weight's.
  EXPECT_NEAR(Component(floor, "impulse_N_s", 2), -weight * 0.04, 0.005 * weight * 0.04);
}

// A layer of 25 balls, no gravity, moving at 0.5 m/s onto a plate with restitution 0.5
// (calibrated): each gives the plate m v (1 + e), so the plate's impulse is 25 m v 1.5. The
// rows' means times their intervals add up to it too (nothing touches after the last row).
const char kLayer[] = R"({
  "simulation": {"gravity": [0, 0, 0], "calibrate_restitution": true},
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "default_interaction": {"restitution": 0.5, "sliding_friction": 0.5},
  "templates": [{"name": "ball", "sphere": {"radius": 0.002}}],
  "walls": [{"name": "plate", "type": "plane", "normal": [0, 0, 1]}],
  "insertion": [
    {"name": "layer", "template": "ball", "count": 25, "packing": "lattice", "min_gap": 0.001,
     "velocity": [0, 0, -0.5],
     "region": {"lo": [-0.0132, -0.0132, 0.004], "hi": [0.0132, 0.0132, 0.0101]}}
  ],
  "stages": {"run": {"time": 0.03}},
  "outputs": {"timeseries_interval": 0.002, "snapshot_interval": 0}
})";

TEST(WallLoadsTest, APlatesImpulseIsTheMomentumABouncingLayerGivesIt) {
  Ran r = RunText(kLayer, "wall_loads_layer");
  ASSERT_EQ(r.summary.bodies, 25);
  const double e = 0.5, v = 0.5;
  const double expected = -25 * kBallMass * v * (1 + e);  // N s, on the plate, -z
  const Json& plate = WallEntry(r.json, "plate");
  ASSERT_FALSE(plate.is_null());
  EXPECT_NEAR(Component(plate, "impulse_N_s", 2), expected, 0.01 * std::abs(expected));
  EXPECT_NEAR(Component(plate, "impulse_N_s", 0), 0, 1e-9 * std::abs(expected));
  // Momentum: what the plate took is what the balls lost, to rounding (velocity Verlet kicks
  // by the mean of a step's two forces, and no ball touches at the start or the end). The
  // realised restitution is 0.491 at this step (0.2 of the Rayleigh time), hence 1 % above.
  double lost = 0;
  for (const BodyState& b : r.sim->TakeSnapshot().bodies) {
    EXPECT_GT(b.velocity.z(), 0.95 * e * v) << "body " << b.id;  // every ball bounced
    lost += b.mass * (b.velocity.z() + v);
  }
  EXPECT_NEAR(Component(plate, "impulse_N_s", 2), -lost, 1e-9 * lost);

  std::map<std::string, std::vector<double>> ts = ReadColumns(r.dir + "/timeseries.csv");
  const std::vector<double>& t = ts["time_s"];
  const std::vector<double>& fz = ts["load_plate_fz_N"];
  ASSERT_EQ(t.size(), fz.size());
  ASSERT_GT(t.size(), 10u);
  double sum = 0, prev = 0;
  for (size_t k = 0; k < t.size(); ++k) sum += fz[k] * (t[k] - prev), prev = t[k];
  EXPECT_NEAR(sum, Component(plate, "impulse_N_s", 2), 1e-6 * std::abs(expected));
}

// One ball, restitution 1 (no damping), 0.5 m/s onto a plate of its own material: Hertz's
// peak force F = 4/3 E* sqrt(R) d^(3/2) at the deepest overlap d = (15 m v^2 / (16 E* sqrt(R)))
// ^(2/5), with 1/E* = 2 (1 - nu^2) / E. A small step (0.05 of the Rayleigh time, about 55
// steps in contact) samples the peak to better than 0.2 %; 1 % is asked.
const char kOneBall[] = R"({
  "simulation": {"gravity": [0, 0, 0], "rayleigh_fraction": 0.05},
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "default_interaction": {"restitution": 1, "sliding_friction": 0.5},
  "templates": [{"name": "ball", "sphere": {"radius": 0.002}}],
  "walls": [{"name": "plate", "type": "plane", "normal": [0, 0, 1], "load_point": [0, 0, 0]}],
  "insertion": [
    {"name": "one", "template": "ball", "count": 1, "velocity": [0, 0, -0.5],
     "region": {"lo": [-0.0021, -0.0021, 0.003], "hi": [0.0021, 0.0021, 0.0072]}}
  ],
  "stages": {"run": {"time": 0.02}},
  "outputs": {"timeseries_interval": 0.001, "snapshot_interval": 0}
})";

TEST(WallLoadsTest, OneElasticImpactsPeakForceIsHertzs) {
  Ran r = RunText(kOneBall, "wall_loads_hertz");
  const double g = 1e6, nu = 0.25, e_mod = 2 * g * (1 + nu), v = 0.5;
  const double e_star = e_mod / (2 * (1 - nu * nu));
  const double d = std::pow(15 * kBallMass * v * v / (16 * e_star * std::sqrt(kRadius)), 0.4);
  const double f_max = 4.0 / 3.0 * e_star * std::sqrt(kRadius) * std::pow(d, 1.5);  // 0.1627 N
  const Json& plate = WallEntry(r.json, "plate");
  ASSERT_FALSE(plate.is_null());
  EXPECT_NEAR(plate.Find("peak_force_N")->number(), f_max, 0.01 * f_max);
  EXPECT_NEAR(Component(plate, "peak_force_vector_N", 2), -f_max, 0.01 * f_max);
  // An elastic bounce: the impulse is 2 m v.
  EXPECT_NEAR(Component(plate, "impulse_N_s", 2), -2 * kBallMass * v, 0.005 * kBallMass * v);
  // A normal impact straight down on the plate's load point's vertical line is nearly
  // torque-free about it: the ball's x, y lie within 2.1 mm of it, so |T| <= 2.1 mm x F.
  EXPECT_LE(plate.Find("peak_torque_N_m")->number(), 0.0021 * 1.01 * f_max);
}

TEST(WallLoadsTest, BadLoadFieldsAreNamedAndLoadsCanBeTurnedOff) {
  Result<Scene> bad = ParseScene(Patch(kLayer, "\"normal\": [0, 0, 1]}",
                                       "\"normal\": [0, 0, 1], \"load_point\": [0, 1]}"),
                                 "scene.json", "");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("walls[0].load_point"), std::string::npos)
      << bad.status().message();
  Result<Scene> bad2 = ParseScene(
      Patch(kLayer, "\"snapshot_interval\": 0}", "\"snapshot_interval\": 0, \"wall_loads\": 1}"),
      "scene.json", "");
  ASSERT_FALSE(bad2.ok());
  EXPECT_NE(bad2.status().message().find("outputs.wall_loads"), std::string::npos)
      << bad2.status().message();

  Ran off = RunText(Patch(kLayer, "\"snapshot_interval\": 0}",
                          "\"snapshot_interval\": 0, \"wall_loads\": false}"),
                    "wall_loads_off");
  EXPECT_EQ(off.json.Find("wall_loads"), nullptr);
  const std::string header = ReadAll(off.dir + "/timeseries.csv").substr(0, 400);
  EXPECT_EQ(header.find("load_"), std::string::npos) << header;

  // A wall's name with a comma is quoted in the header (RFC 4180), so the columns still count.
  Ran comma = RunText(Patch(kLayer, "\"name\": \"plate\"", "\"name\": \"plate, north\""),
                      "wall_loads_comma");
  const std::string h = ReadAll(comma.dir + "/timeseries.csv");
  EXPECT_NE(h.find(",\"load_plate, north_fx_N\","), std::string::npos) << h.substr(0, 600);
}

}  // namespace
}  // namespace dem::scene
