#include "worker/analysis/sweep_stats.h"

#include <gtest/gtest.h>

#include <cmath>

#include "worker/analysis/fit.h"
#include "worker/analysis/force_pdf.h"
#include "worker/analysis/time_series.h"

namespace dem::analysis {
namespace {

TEST(FitTest, QuadraticThroughExactPointsIsExact) {
  // The paper's eq. 20 at theta = 30: gamma = -0.0006 s^2 + 0.0173 s + 13.505.
  std::vector<double> x{0, 30, 50, 70}, y;
  for (double s : x) y.push_back(-0.0006 * s * s + 0.0173 * s + 13.505);
  const PolyFit f = FitPolynomial(x, y, 2);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.coeffs[0], 13.505, 1e-9);
  EXPECT_NEAR(f.coeffs[1], 0.0173, 1e-11);
  EXPECT_NEAR(f.coeffs[2], -0.0006, 1e-13);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
}

TEST(FitTest, LineR2AgainstHandComputedValue) {
  // y = x with one point off by 1: x = 0..3, y = 0, 1, 2, 4. Slope 1.3, intercept -0.2;
  // residuals 0.2, -0.1, -0.4, 0.3 -> SS_res = 0.3; SS_tot = 8.75; R^2 = 1 - 0.3/8.75.
  const PolyFit f = FitPolynomial({0, 1, 2, 3}, {0, 1, 2, 4}, 1);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.coeffs[1], 1.3, 1e-12);
  EXPECT_NEAR(f.coeffs[0], -0.2, 1e-12);
  EXPECT_NEAR(f.r2, 1 - 0.3 / 8.75, 1e-12);
}

TEST(FitTest, TooFewPointsIsNotOk) {
  EXPECT_FALSE(FitPolynomial({1, 2}, {1, 2}, 2).ok);
  EXPECT_FALSE(FitPolynomial({1, 1, 1}, {1, 2, 3}, 1).ok);  // all x equal
}

TEST(FitTest, MeanAndSampleStd) {
  const MeanStd m = MeanAndStd({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_NEAR(m.std, std::sqrt(32.0 / 7.0), 1e-12);
  EXPECT_EQ(MeanAndStd({3}).std, 0.0);
  EXPECT_TRUE(std::isnan(MeanAndStd({}).mean));
}

TEST(TrendTest, ClassifiesTheTableFourShapes) {
  EXPECT_EQ(ClassifyTrend({1.0, 1.1, 1.2}), "increases");
  EXPECT_EQ(ClassifyTrend({1.0, 1.5, 2.0}), "increases markedly");
  EXPECT_EQ(ClassifyTrend({1.0, 1.02, 1.03}), "increases slightly");
  EXPECT_EQ(ClassifyTrend({2.0, 1.8, 1.7}), "decreases");
  EXPECT_EQ(ClassifyTrend({1.0, 1.4, 1.3, 1.1}), "rises then falls");
  EXPECT_EQ(ClassifyTrend({1.4, 1.0, 1.1, 1.3}), "falls then rises");
  EXPECT_EQ(ClassifyTrend({1.0, 1.0, 1.0}), "no clear trend");
  EXPECT_EQ(ClassifyTrend({1.0, 2.0, 1.0, 2.0}), "no clear trend");
}

TEST(SweepStatsTest, ReplicateStatsFitsAndTrends) {
  std::vector<CaseScalars> cases;
  for (double slope : {30.0, 45.0, 65.0})
    for (double stone : {0.0, 30.0, 50.0, 70.0})
      for (int rep = 0; rep < 3; ++rep) {
        CaseScalars c;
        c.slope_deg = slope;
        c.stone_pct = stone;
        c.replicate = rep;
        // Exact quadratic in stone content, falling with slope; replicates +-0.1.
        c.values["angle_mean_deg"] =
            (20 - 0.2 * slope) + 0.01 * stone - 0.0002 * stone * stone + 0.1 * (rep - 1);
        c.values["runout_m"] = 0.01 * slope + 0.1 * rep;
        cases.push_back(c);
      }
  const SweepStats s = ComputeSweepStats(cases, {"angle_mean_deg"}, {"runout_m", "angle_mean_deg"});
  ASSERT_EQ(s.groups.size(), 12u);
  const GroupStats& g = s.groups[0];
  EXPECT_EQ(g.slope_deg, 30);
  EXPECT_EQ(g.stone_pct, 0);
  EXPECT_EQ(g.replicates, 3);
  EXPECT_NEAR(g.values.at("angle_mean_deg").mean, 14.0, 1e-12);
  EXPECT_NEAR(g.values.at("angle_mean_deg").std, 0.1, 1e-12);
  EXPECT_NEAR(g.values.at("runout_m").std, 0.1, 1e-12);
  // Fits against stone content per slope reproduce the quadratic (R^2 = 1).
  int stone_fits = 0;
  for (const QuadraticTrend& q : s.quadratic) {
    if (q.against != "stone_pct") continue;
    ++stone_fits;
    EXPECT_NEAR(q.fit.coeffs[2], -0.0002, 1e-12);
    EXPECT_NEAR(q.fit.coeffs[1], 0.01, 1e-10);
    EXPECT_NEAR(q.fit.coeffs[0], 20 - 0.2 * q.fixed, 1e-9);
    EXPECT_NEAR(q.fit.r2, 1.0, 1e-12);
  }
  EXPECT_EQ(stone_fits, 3);
  bool runout_slope = false;
  for (const Trend& t : s.trends) {
    if (t.scalar == "runout_m" && t.against == "slope_deg") {
      runout_slope = true;
      EXPECT_EQ(t.direction, "increases markedly");
    }
    if (t.scalar == "runout_m" && t.against == "stone_pct") {
      EXPECT_EQ(t.direction, "no clear trend");
    }
    if (t.scalar == "angle_mean_deg" && t.against == "slope_deg") {
      EXPECT_EQ(t.direction, "decreases markedly");
    }
  }
  EXPECT_TRUE(runout_slope);
}

TEST(TimeSeriesTest, DivergenceIsTheFirstSampleOverTheThreshold) {
  std::vector<Arrival> s;
  for (int k = 0; k <= 10; ++k) s.push_back({0.1 * k, 0.1 * k, 0.2 * k});
  // |coarse - fine| = 0.1 k: first above 0.5 at k = 6.
  EXPECT_NEAR(DivergenceTime(s, 0.5), 0.6, 1e-12);
  EXPECT_TRUE(std::isnan(DivergenceTime(s, 5.0)));
}

TEST(ForcePdfTest, UniformValuesGiveAFlatDensityThatIntegratesToOne) {
  std::vector<double> v;
  for (int k = 0; k < 1000; ++k) v.push_back((k + 0.5) / 1000.0 * (k % 2 ? 1 : -1));
  const Pdf p = MakePdf(v, 10);
  ASSERT_EQ(p.density.size(), 10u);
  double integral = 0;
  for (double d : p.density) {
    EXPECT_NEAR(d, 1.0 / 0.9995, 0.02);
    integral += d * p.bin_width;
  }
  EXPECT_NEAR(integral, 1.0, 1e-12);
  EXPECT_NEAR(p.mean, 0.5, 1e-9);
}

}  // namespace
}  // namespace dem::analysis

namespace dem::analysis {
namespace {

// A scene sweep's groups: the cases with the same labels pooled, in the order of their first
// case, each scalar's mean and sample standard deviation; no fits.
TEST(LabelledSweepStatsTest, CasesWithTheSameLabelsArePooled) {
  auto scene_case = [](const std::string& mu, double v) {
    CaseScalars c;
    c.labels = {{"default_interaction.sliding_friction", mu}};
    c.values["peak_N"] = v;
    return c;
  };
  const std::vector<CaseScalars> cases = {scene_case("0.5", 2), scene_case("0.3", 10),
                                          scene_case("0.5", 4), scene_case("0.3", 14),
                                          scene_case("0.5", 6)};
  const SweepStats st = LabelledSweepStats(cases);
  ASSERT_EQ(st.groups.size(), 2u);
  EXPECT_EQ(st.groups[0].labels[0].second, "0.5");
  EXPECT_EQ(st.groups[0].replicates, 3);
  EXPECT_DOUBLE_EQ(st.groups[0].values.at("peak_N").mean, 4.0);
  EXPECT_DOUBLE_EQ(st.groups[0].values.at("peak_N").std, 2.0);
  EXPECT_EQ(st.groups[1].labels[0].second, "0.3");
  EXPECT_DOUBLE_EQ(st.groups[1].values.at("peak_N").mean, 12.0);
  EXPECT_DOUBLE_EQ(st.groups[1].values.at("peak_N").std, std::sqrt(8.0));
  EXPECT_TRUE(st.quadratic.empty());
  EXPECT_TRUE(st.trends.empty());
}

}  // namespace
}  // namespace dem::analysis
