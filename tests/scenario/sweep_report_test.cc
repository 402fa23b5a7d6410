#include "worker/scenario/sweep_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace dem::scenario {
namespace {

std::string WriteResult(const std::string& name, double slope, double stone, int rep,
                        double runout) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream f(path);
  f << "{\"case\": {\"slope_deg\": " << slope << ", \"stone_pct\": " << stone
    << ", \"replicate\": " << rep << "}, \"runout_m\": " << runout
    << ", \"critical_distance_m\": null, \"stop_reason\": \"at_rest\"}\n";
  return path;
}

TEST(SweepReportTest, LoadsScalarsAndReportsGroups) {
  Result<analysis::CaseScalars> a = LoadCaseScalars(WriteResult("r0.json", 45, 30, 0, 1.0));
  Result<analysis::CaseScalars> b = LoadCaseScalars(WriteResult("r1.json", 45, 30, 1, 1.2));
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->slope_deg, 45);
  EXPECT_EQ(b->replicate, 1);
  EXPECT_EQ(a->values.at("runout_m"), 1.0);
  EXPECT_TRUE(std::isnan(a->values.at("critical_distance_m")));
  const analysis::SweepStats s = analysis::PaperSweepStats({*a, *b});
  ASSERT_EQ(s.groups.size(), 1u);
  EXPECT_NEAR(s.groups[0].values.at("runout_m").mean, 1.1, 1e-12);
  EXPECT_NEAR(s.groups[0].values.at("runout_m").std, std::sqrt(0.02), 1e-12);
  const std::string text = FormatSweepStats(s);
  EXPECT_NE(text.find("1.1 +- 0.14"), std::string::npos) << text;
}

TEST(SweepReportTest, RejectsAFileThatIsNotAResult) {
  const std::string path = testing::TempDir() + "/not_result.json";
  std::ofstream(path) << "{\"materials\": []}\n";
  Result<analysis::CaseScalars> r = LoadCaseScalars(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not a case result"), std::string::npos);
  EXPECT_FALSE(LoadCaseScalars(testing::TempDir() + "/missing.json").ok());
}

}  // namespace
}  // namespace dem::scenario
