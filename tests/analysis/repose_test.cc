// The angle of repose fit (worker/analysis/repose.h) on heaps of known slope, and the poured
// heap example (examples/poured_heap.json) on a small version.
#include "worker/analysis/repose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "worker/scene/body_import.h"
#include "worker/scene/runner.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"

namespace dem::analysis {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A cone of balls (radius 2 mm) of slope `deg` around (cx, cy): a surface layer on a square
// grid of 3 mm, each ball at the cone's height less its radius, and a filling below it.
std::vector<HeapBody> Cone(double deg, double cx, double cy) {
  std::vector<HeapBody> out;
  const double r = 0.002, apex = 0.04, t = std::tan(deg * kPi / 180);
  for (double x = -0.1; x <= 0.1; x += 0.003)
    for (double y = -0.1; y <= 0.1; y += 0.003) {
      const double h = apex - t * std::hypot(x, y);
      if (h < 2 * r) continue;
      for (double z = h - r; z > 0; z -= 0.006) out.push_back({cx + x, cy + y, z, r, 1.0});
    }
  return out;
}

TEST(ReposeTest, AConesAngleComesBack) {
  for (double deg : {20.0, 30.0, 38.0}) {
    ReposeOptions o;
    Result<ReposeResult> r = FitRepose(Cone(deg, 0.01, -0.02), o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_NEAR(r->angle_deg, deg, 0.5) << deg;  // the bins' maxima follow the surface
    EXPECT_GT(r->r2, 0.99);
    EXPECT_NEAR(r->cx, 0.01, 1e-3);  // the default axis: the centre of mass
    EXPECT_NEAR(r->cy, -0.02, 1e-3);
    EXPECT_GE(r->flank_bins, 5);
    EXPECT_NEAR(r->bin_width, 0.004, 1e-12);  // one mean diameter
  }
  // The axis given, and a wide flank: the same angle.
  ReposeOptions o;
  o.center_given = true, o.cx = 0.01, o.cy = -0.02, o.flank_lo = 0.1, o.flank_hi = 0.9;
  Result<ReposeResult> r = FitRepose(Cone(30, 0.01, -0.02), o);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->angle_deg, 30, 0.5);
}

TEST(ReposeTest, TooSmallAHeapOrFlankIsSaid) {
  std::vector<HeapBody> few(5, HeapBody{0, 0, 0.002, 0.002, 1});
  Result<ReposeResult> a = FitRepose(few, {});
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("at least 10 are needed"), std::string::npos);
  ReposeOptions wide;
  wide.bin_width = 0.05;  // two bins over the whole heap
  Result<ReposeResult> b = FitRepose(Cone(30, 0, 0), wide);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("at least 3 are needed"), std::string::npos)
      << b.status().message();
  ReposeOptions bad;
  bad.flank_lo = 0.9, bad.flank_hi = 0.2;
  EXPECT_FALSE(FitRepose(Cone(30, 0, 0), bad).ok());
  // One body 1e20 m away: refused by the bins' count (its bin index had overflowed and
  // written far outside the profile).
  std::vector<HeapBody> far = Cone(30, 0, 0);
  far.push_back({1e20, 0, 0.002, 0.002, 1});
  Result<ReposeResult> c = FitRepose(far, {});
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("more than 1e6 radial bins"), std::string::npos)
      << c.status().message();
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The example as it is (2000 balls, about 100 s on two threads): every ball inserted, the heap
// at rest, and its angle that of a heap of spheres with sliding friction 0.5 and rolling
// friction 0.1 on a rough floor, between 30 and 45 degrees (measured: 36.3-39.0 over bin widths
// of 4-8 mm). Smaller pours are not heaps yet: 600 balls gave 10.6 degrees, 1000 gave 19.1 (the
// skirt of a single layer around a low mound).
TEST(ReposeTest, ThePouredHeapExampleComesToRestWithAHeapsAngle) {
  std::string text = ReadAll(std::string(DEMSVC_SOURCE_DIR) + "/examples/poured_heap.json");
  Result<scene::Scene> s = scene::ParseScene(text, "poured_heap.json", "");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<scene::BuiltScene> b = scene::BuildSimulation(*s, {.threads = 2});
  ASSERT_TRUE(b.ok()) << b.status().message();
  scene::RunnerOptions ro;
  ro.out_dir = ::testing::TempDir() + "/poured_heap";
  ro.progress = nullptr;
  Result<scene::RunSummary> r = scene::RunScene(*s, &*b, ro);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->stop_reason, StopReason::kAtRest);
  ASSERT_EQ(r->factories.size(), 1u);
  EXPECT_EQ(r->factories[0].bodies, 2000);
  EXPECT_EQ(r->factories[0].short_insertions, 0);
  std::vector<HeapBody> heap;
  for (const BodyState& body : b->sim->TakeSnapshot().bodies) {
    const double radius = b->sim->prepared_template(body.template_id).bounding_radius * body.scale;
    heap.push_back({body.position.x(), body.position.y(), body.position.z(), radius, body.mass});
  }
  Result<ReposeResult> fit = FitRepose(heap, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_GT(fit->angle_deg, 30);
  EXPECT_LT(fit->angle_deg, 45);
  EXPECT_GT(fit->r2, 0.8);
  std::printf("  poured heap of %zu balls: %.2f deg (r2 %.3f, %d flank bins)\n", heap.size(),
              fit->angle_deg, fit->r2, fit->flank_bins);
}

}  // namespace
}  // namespace dem::analysis
