// The sweep report's figures carry the replicates' spread as error bars and the paper's
// Table 2 beside ours (issue 17, part 6).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "client/report/figures.h"
#include "client/report/paper.h"
#include "client/report/report.h"
#include "client/report/svg_chart.h"

namespace dem::report {
namespace {

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

v1::SweepStats Grid(int replicates) {
  v1::SweepStats st;
  for (double slope : {30.0, 45.0, 50.0})
    for (double stone : {0.0, 30.0, 50.0}) {
      v1::GroupStats* g = st.add_groups();
      g->set_slope_deg(slope);
      g->set_stone_pct(stone);
      g->set_replicates(replicates);
      (*g->mutable_mean())["angle_mean_deg"] = 20 - slope / 5 - stone / 50;
      (*g->mutable_std())["angle_mean_deg"] = replicates > 1 ? 0.5 : 0;
      (*g->mutable_mean())["runout_m"] = slope / 30;
      (*g->mutable_std())["runout_m"] = replicates > 1 ? 0.01 * (1 + stone) : 0;
    }
  return st;
}

TEST(PaperTest, TableTwoAsPrintedWithTheMeanOfTheFlanks) {
  EXPECT_EQ(PaperTable2().size(), 12u);
  const PaperAngle* a = FindPaperAngle(45, 30);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->pos_x_deg, 6.85);
  EXPECT_EQ(a->neg_x_deg, 7.31);
  EXPECT_DOUBLE_EQ(a->mean_deg(), 7.08);  // as the paper prints it
  // At 65° the paper's printed mean (2.23) is not its flanks' mean; we use the flanks'.
  EXPECT_DOUBLE_EQ(PaperValue("angle_mean_deg", 65, 0), 0.5 * (4.17 + 4.28));
  EXPECT_EQ(FindPaperAngle(50, 30), nullptr);
  EXPECT_TRUE(std::isnan(PaperValue("runout_m", 45, 30)));
  EXPECT_TRUE(std::isnan(PaperValue("angle_mean_deg", 45, 40)));
}

TEST(SvgChartTest, ErrorBarsOnlyWherePositiveAndTheRangeHoldsThem) {
  SvgChart ch("t", "x (m)", "y (m)");
  Series s("ours");
  s.x = {1, 2, 3, 4};
  s.y = {1, 1, 1, 1};
  s.err = {0.5, 0, std::nan(""), 2};
  ch.Add(s);
  const std::string svg = ch.Render();
  EXPECT_EQ(Count(svg, "class=\"errbar\""), 2);
  // The y axis reaches the top of the last bar (1 + 2): a tick at 3 is drawn.
  EXPECT_NE(svg.find(">3</text>"), std::string::npos);
}

TEST(SvgChartTest, OpenMarkersAreWhiteInside) {
  SvgChart ch("t", "x (m)", "y (m)");
  Series s("paper");
  s.x = {1};
  s.y = {2};
  s.line = false;
  s.open = true;
  s.style = 0;
  ch.Add(s);
  const std::string svg = ch.Render();
  // The point and its legend entry.
  EXPECT_EQ(Count(svg, "<circle"), 2);
  EXPECT_EQ(Count(svg, "r=\"3.5\" fill=\"white\" stroke=\"#0072B2\""), 2);
}

TEST(FiguresTest, ScalarFiguresCarryTheReplicatesSpread) {
  const std::string three = ScalarFigure(Grid(3), "runout_m", "runout (m)", true);
  EXPECT_EQ(Count(three, "class=\"errbar\""), 9);
  const std::string one = ScalarFigure(Grid(1), "runout_m", "runout (m)", true);
  EXPECT_EQ(Count(one, "class=\"errbar\""), 0);
  // No paper values for runout.
  EXPECT_EQ(one.find("Table 2"), std::string::npos);
}

TEST(FiguresTest, AngleFiguresSetThePapersTableTwoBesideOurs) {
  const std::string fig = AngleFitFigure(Grid(3));
  EXPECT_EQ(Count(fig, "class=\"errbar\""), 9);
  EXPECT_NE(fig.find("paper θ = 30° (Table 2)"), std::string::npos);
  EXPECT_NE(fig.find("paper θ = 45° (Table 2)"), std::string::npos);
  EXPECT_EQ(fig.find("paper θ = 50°"), std::string::npos);  // not a slope of the paper's
  const std::string by_slope =
      ScalarFigure(Grid(3), "angle_mean_deg", "mean static angle γ (°)", false);
  EXPECT_NE(by_slope.find("paper σ = 30 % (Table 2)"), std::string::npos);
}

TEST(ReportTest, TheDepositTableHasThePapersAnglesWhereItGivesThem) {
  SweepBundle b;
  b.stats = Grid(3);
  const std::string html = SweepReportHtml(b);
  EXPECT_NE(html.find("<td>6.85 / 7.31</td>"), std::string::npos);   // 45° / 30 %
  EXPECT_NE(html.find("<td>13.58 / 13.46</td>"), std::string::npos);  // 30° / 0 %
  EXPECT_EQ(Count(html, "<td>–</td></tr>"), 3);  // the three groups at 50°
}

}  // namespace
}  // namespace dem::report
