// Size distributions: the draws against their laws (moments within 4 standard errors, a sieve
// curve's mass per interval within two bodies), then through a scene: bodies of each class,
// the snapshot's scale column, and the same sizes read back by an imported block.
#include "worker/scene/size_distribution.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "worker/scene/scene.h"
#include "worker/engine/snapshot_writer.h"
#include "worker/scene/scene_builder.h"
#include "tests/scene/scene_test_util.h"

namespace dem::scene {
namespace {

using testutil::Patch;

struct Moments {
  double n = 0, mean = 0, sd = 0, lo = INFINITY, hi = 0;
};

Moments Of(const std::vector<SizeClass>& c, bool log_scale = false) {
  Moments m;
  double s1 = 0, s2 = 0;
  for (const SizeClass& k : c) {
    const double x = log_scale ? std::log(k.scale) : k.scale;
    m.n += k.count;
    s1 += k.count * x;
    s2 += k.count * x * x;
    m.lo = std::min(m.lo, k.scale);
    m.hi = std::max(m.hi, k.scale);
  }
  m.mean = s1 / m.n;
  m.sd = std::sqrt(s2 / m.n - m.mean * m.mean);
  return m;
}

TEST(SizeDistributionTest, ScalesAreOnTheGridAndQuantizingTwiceChangesNothing) {
  for (double s : {0.5, 0.8, 0.99, 1.0, 1.2345, 3.0}) {
    const double q = QuantizeScale(s);
    EXPECT_LE(std::abs(std::log(q / s)), 0.5 * std::log(kScaleStep) + 1e-15) << s;
    EXPECT_EQ(QuantizeScale(q), q) << s;
  }
  EXPECT_EQ(QuantizeScale(1.0), 1.0);
}

TEST(SizeDistributionTest, UniformNormalAndLogNormalMatchTheirMoments) {
  const long n = 20000;
  SizeDistribution u;
  u.kind = SizeDistribution::Kind::kUniform;
  u.min = 0.8, u.max = 1.2;
  Result<std::vector<SizeClass>> a = DrawSizes(u, 1.0, 1.0, n, 0, 7, 1e8);
  ASSERT_TRUE(a.ok()) << a.status().message();
  Moments m = Of(*a);
  EXPECT_EQ(m.n, n);
  const double se_u = 0.4 / std::sqrt(12.0) / std::sqrt(n);
  EXPECT_NEAR(m.mean, 1.0, 4 * se_u);
  EXPECT_NEAR(m.sd, 0.4 / std::sqrt(12.0), 0.02 * 0.4 / std::sqrt(12.0));
  EXPECT_GE(m.lo, 0.8 / std::sqrt(kScaleStep));
  EXPECT_LE(m.hi, 1.2 * std::sqrt(kScaleStep));

  // Normal, truncated at +-2 sd: the mean stays 1, the sd is 0.1 sqrt(1 - 4 phi(2) / 0.9545).
  SizeDistribution g;
  g.kind = SizeDistribution::Kind::kNormal;
  g.mean = 1, g.std = 0.1, g.min = 0.8, g.max = 1.2;
  Result<std::vector<SizeClass>> b = DrawSizes(g, 1.0, 1.0, n, 0, 8, 1e8);
  ASSERT_TRUE(b.ok());
  m = Of(*b);
  const double phi2 = std::exp(-2.0) / std::sqrt(2 * 3.14159265358979323846);
  const double sd_t = 0.1 * std::sqrt(1 - 4 * phi2 / std::erf(2 / std::sqrt(2.0)));  // 0.0880
  EXPECT_NEAR(m.mean, 1.0, 4 * sd_t / std::sqrt(n));
  EXPECT_NEAR(m.sd, sd_t, 0.03 * sd_t);
  EXPECT_GE(m.lo, 0.8 / std::sqrt(kScaleStep));
  EXPECT_LE(m.hi, 1.2 * std::sqrt(kScaleStep));

  // Log-normal with median 1 and sigma 0.3, cut at [0.5, 2] (beyond 2.3 sigma each side):
  // ln(scale) has mean 0 and an sd a little under 0.3.
  SizeDistribution l;
  l.kind = SizeDistribution::Kind::kLogNormal;
  l.median = 1, l.sigma = 0.3, l.min = 0.5, l.max = 2;
  Result<std::vector<SizeClass>> c = DrawSizes(l, 1.0, 1.0, n, 0, 9, 1e8);
  ASSERT_TRUE(c.ok());
  m = Of(*c, true);
  EXPECT_NEAR(m.mean, 0.0, 4 * 0.3 / std::sqrt(n));
  // The sd of ln(scale) is that of a normal cut at z = ln 2 / 0.3 = 2.31 each side: 0.2796.
  const double z = std::log(2.0) / 0.3;
  const double phi = std::exp(-0.5 * z * z) / std::sqrt(2 * 3.14159265358979323846);
  const double sd_l = 0.3 * std::sqrt(1 - 2 * z * phi / std::erf(z / std::sqrt(2.0)));
  EXPECT_NEAR(m.sd, sd_l, 0.03 * sd_l);
}

// A sieve curve: 40 % of the mass between 2 and 3 mm, 60 % between 3 and 4.5 mm, linear in
// ln(d) within each. By mass, each interval's mass is within two bodies of its share and the
// total within one; the mass below 3.674 mm (the 2nd interval's middle in ln d) is 70 %.
TEST(SizeDistributionTest, ASieveCurvesMassPerIntervalMatches) {
  SizeDistribution d;
  d.kind = SizeDistribution::Kind::kSieve;
  d.diameters = {0.002, 0.003, 0.0045};
  d.passing = {0, 0.4, 1};
  const double unit_d = 0.003, unit_m = 1e-5;
  const double mass = 2000 * unit_m;
  Result<std::vector<SizeClass>> r = DrawSizes(d, unit_m, unit_d, 0, mass, 11, 1e8);
  ASSERT_TRUE(r.ok()) << r.status().message();
  double in[2] = {0, 0}, below_mid = 0, total = 0;
  const double mid = std::sqrt(0.003 * 0.0045);
  for (const SizeClass& c : *r) {
    const double dia = c.scale * unit_d, m = c.count * unit_m * c.scale * c.scale * c.scale;
    EXPECT_GE(dia, 0.002 / std::sqrt(kScaleStep));
    EXPECT_LE(dia, 0.0045 * std::sqrt(kScaleStep));
    in[dia < 0.003 ? 0 : 1] += m;
    if (dia < mid) below_mid += m;
    total += m;
  }
  const double biggest = unit_m * 1.5 * 1.5 * 1.5;
  EXPECT_NEAR(total, mass, biggest);
  EXPECT_NEAR(in[0], 0.4 * mass, 2 * unit_m);
  EXPECT_NEAR(in[1], 0.6 * mass, 2 * biggest);
  EXPECT_NEAR(below_mid, 0.7 * mass, 0.02 * mass);

  // By count, the same curve: the intervals' shares of the mass come out 40 / 60 % (to 2 %).
  Result<std::vector<SizeClass>> n = DrawSizes(d, unit_m, unit_d, 20000, 0, 12, 1e8);
  ASSERT_TRUE(n.ok());
  double nm[2] = {0, 0};
  long bodies = 0;
  for (const SizeClass& c : *n) {
    nm[c.scale * unit_d < 0.003 ? 0 : 1] += c.count * c.scale * c.scale * c.scale;
    bodies += c.count;
  }
  EXPECT_EQ(bodies, 20000);
  EXPECT_NEAR(nm[0] / (nm[0] + nm[1]), 0.4, 0.02);

  // A mass that needs more bodies than allowed is refused.
  Result<std::vector<SizeClass>> big = DrawSizes(d, unit_m, unit_d, 0, 1e9 * unit_m, 1, 1e5);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.status().message().find("more than 100000 bodies"), std::string::npos);
}

const char kScene[] = R"({
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "templates": [
    {"name": "ball", "sphere": {"radius": 0.0015},
     "size": {"distribution": "sieve", "diameters": [0.002, 0.003, 0.0045], "passing": [0, 0.4, 1]}}
  ],
  "walls": [{"name": "floor", "type": "plane", "normal": [0, 0, 1]}],
  "insertion": [
    {"name": "fill", "template": "ball", "mass": 0.05, "seed": 4,
     "region": {"lo": [-0.05, -0.05, 0], "hi": [0.05, 0.05, 0.05]}}
  ],
  "stages": {"run": {"time": 0.001}},
  "outputs": {"snapshot_interval": 0, "formats": ["csv"]}
})";

TEST(SizeDistributionTest, ASceneInsertsBodiesOfTheCurvesSizesAndImportsThemBack) {
  Result<Scene> s = ParseScene(kScene, "scene.json", "");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  const Snapshot snap = b->sim->TakeSnapshot();
  // A 3 mm ball is the unit: 3.53e-5 kg; 0.05 kg is about 1400 bodies of 2-4.5 mm.
  const double unit_m = 2500 * 4.0 / 3.0 * 3.14159265358979323846 * 0.0015 * 0.0015 * 0.0015;
  double in[2] = {0, 0}, total = 0;
  for (const BodyState& body : snap.bodies) {
    EXPECT_EQ(body.template_id, 0);
    EXPECT_NEAR(body.mass, unit_m * std::pow(body.scale, 3), 1e-12 * body.mass);
    in[body.scale * 0.003 < 0.003 ? 0 : 1] += body.mass;
    total += body.mass;
  }
  EXPECT_GT(snap.bodies.size(), 1000u);
  EXPECT_NEAR(total, 0.05, unit_m * 3.375);
  EXPECT_NEAR(in[0], 0.02, 2 * unit_m);
  EXPECT_NEAR(in[1], 0.03, 2 * unit_m * 3.375);
  EXPECT_EQ(b->insertion[0].bodies, static_cast<long>(snap.bodies.size()));

  // Its snapshot CSV carries the scale; imported, every body comes back at its size.
  const std::string dir = ::testing::TempDir() + "/size_scene";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(WriteBodiesCsv(dir + "/packing.csv", snap).ok());
  std::string text = Patch(kScene, "{\"name\": \"fill\", \"template\": \"ball\", \"mass\": 0.05, \"seed\": 4,\n"
                                   "     \"region\": {\"lo\": [-0.05, -0.05, 0], \"hi\": [0.05, 0.05, 0.05]}}",
                           "{\"name\": \"packing\", \"file\": \"packing.csv\"}");
  Result<Scene> s2 = ParseScene(text, "scene.json", dir + "/");
  ASSERT_TRUE(s2.ok()) << s2.status().message();
  Result<BuiltScene> b2 = BuildSimulation(*s2, {.threads = 1});
  ASSERT_TRUE(b2.ok()) << b2.status().message();
  const Snapshot back = b2->sim->TakeSnapshot();
  ASSERT_EQ(back.bodies.size(), snap.bodies.size());
  for (size_t k = 0; k < back.bodies.size(); ++k) {
    EXPECT_EQ(back.bodies[k].scale, snap.bodies[k].scale) << k;
    EXPECT_EQ(back.bodies[k].mass, snap.bodies[k].mass) << k;
    EXPECT_EQ(back.bodies[k].position, snap.bodies[k].position) << k;
  }
}

TEST(SizeDistributionTest, BadDistributionsAreNamed) {
  struct Case {
    std::string from, to, expect;
  };
  const std::string size = "{\"distribution\": \"sieve\", \"diameters\": [0.002, 0.003, 0.0045], \"passing\": [0, 0.4, 1]}";
  const std::vector<Case> cases = {
      {size, "{\"distribution\": \"gamma\"}", "templates[0].size.distribution: unknown distribution \"gamma\""},
      {size, "{\"min\": 1}", "templates[0].size: \"distribution\" is required"},
      {size, "{\"distribution\": \"uniform\", \"min\": 1.2, \"max\": 0.8}", "templates[0].size.max: must be >= min (1.2)"},
      {size, "{\"distribution\": \"uniform\", \"min\": 0.8, \"max\": 1.2, \"mean\": 1}", "unknown key \"mean\""},
      {size, "{\"distribution\": \"normal\", \"mean\": 1, \"std\": 0.01, \"min\": 1.1, \"max\": 1.2}",
       "templates[0].size.max: [min, max] holds 0 of the distribution; at least 1e-3 is needed"},
      {size, "{\"distribution\": \"lognormal\", \"median\": 1, \"sigma\": 0, \"min\": 0.5, \"max\": 2}",
       "templates[0].size.sigma: must be > 0"},
      {"[0.002, 0.003, 0.0045]", "[0.002, 0.003, 0.003]", "templates[0].size.diameters[2]: diameters must increase"},
      {"[0, 0.4, 1]", "[0, 0.4, 0.9]", "templates[0].size.passing[2]: the last sieve must pass 1"},
      {"[0, 0.4, 1]", "[0.1, 0.4, 1]", "templates[0].size.passing[0]: the first sieve must pass 0"},
      {"[0, 0.4, 1]", "[0, 0.5, 0.4]", "templates[0].size.passing[2]: passing fractions must not decrease"},
      {"[0, 0.4, 1]", "[0, 1]", "templates[0].size.passing: must have one value per diameter (3), got 2"},
      {"\"seed\": 4", "\"seed\": 4, \"packing\": \"lattice\"",
       "insertion[0].packing: template \"ball\" has a size distribution"},
  };
  // 1,000 spheres in 1,386 classes (a range of 1000) are 1.4e6 sphere records: refused.
  std::string spheres;
  for (int k = 0; k < 1000; ++k)
    spheres += std::string(k ? ", " : "") + "{\"center\": [" + std::to_string(0.001 * k) + ", 0, 0], \"radius\": 0.002}";
  Result<Scene> big = ParseScene(
      Patch(Patch(kScene, "\"sphere\": {\"radius\": 0.0015}", "\"spheres\": [" + spheres + "]"), size,
            "{\"distribution\": \"uniform\", \"min\": 0.01, \"max\": 10}"),
      "scene.json", "");
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.status().message().find("templates[0].size: 1386 size classes of 1000 spheres each are "
                                        "1.386e+06 sphere records; at most 1e6"),
            std::string::npos)
      << big.status().message();
  for (const Case& c : cases) {
    Result<Scene> s = ParseScene(Patch(kScene, c.from, c.to), "scene.json", "");
    ASSERT_FALSE(s.ok()) << c.expect;
    EXPECT_NE(s.status().message().find(c.expect), std::string::npos)
        << "got: " << s.status().message() << "\nwant: " << c.expect;
  }
}

}  // namespace
}  // namespace dem::scene
