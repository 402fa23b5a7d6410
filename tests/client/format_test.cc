// demctl without a server: its columns and tables come from the one result table
// (model/result_scalars.h), and its flag parsing names the flag in every error.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "client/cli.h"
#include "client/format.h"
#include "model/result_scalars.h"

namespace dem::cli {
namespace {

v1::DepositResult AResult() {
  v1::DepositResult r;
  r.set_stop_reason("at_rest");
  r.set_settle_reason("settled");
  double v = 1;
  for (const ResultScalar& s : ResultScalars()) (*r.mutable_scalars())[s.name] = v++;
  (*r.mutable_scalars())["critical_distance_m"] = std::nan("");
  return r;
}

TEST(FormatTest, TheCsvColumnsAreTheReasonsThenEveryScalarOfTheTableInItsOrder) {
  const std::vector<std::string> cols = ScalarColumns();
  ASSERT_EQ(cols.size(), ResultScalars().size() + 2);
  EXPECT_EQ(cols[0], "stop_reason");
  EXPECT_EQ(cols[1], "settle_reason");
  for (size_t i = 0; i < ResultScalars().size(); ++i) EXPECT_EQ(cols[i + 2], ResultScalars()[i].name);
  // The columns of earlier releases are all still there (add, don't rename).
  for (const char* old : {"runout_m", "width_m", "max_thickness_m", "area_m2", "angle_pos_x_deg",
                          "angle_neg_x_deg", "critical_distance_m", "deposited_mass_kg",
                          "divergence_time_s", "mass_lost_fine_kg", "mass_lost_coarse_kg"})
    EXPECT_NE(std::find(cols.begin(), cols.end(), old), cols.end()) << old;
}

TEST(FormatTest, ScalarValuesComeFromTheMapToTenDigitsAndNaNIsEmpty) {
  v1::DepositResult r = AResult();
  (*r.mutable_scalars())["runout_m"] = 1.2345678901234;
  EXPECT_EQ(ScalarValue(r, "runout_m"), "1.23456789");
  EXPECT_EQ(ScalarValue(r, "critical_distance_m"), "");
  EXPECT_EQ(ScalarValue(r, "stop_reason"), "at_rest");
  EXPECT_EQ(ScalarValue(r, "settle_reason"), "settled");
  EXPECT_EQ(ScalarValue(r, "no_such_scalar"), "");
}

TEST(FormatTest, AResultStoredWithoutTheMapFallsBackToTheMessagesOwnFields) {
  v1::DepositResult r;
  r.set_runout_m(0.75);
  EXPECT_EQ(ScalarOf(r, "runout_m"), 0.75);
  EXPECT_TRUE(std::isnan(ScalarOf(r, "angle_mean_deg")));  // no field of that name
  EXPECT_EQ(ScalarValue(r, "angle_mean_deg"), "");
}

TEST(FormatTest, TheDepositTableShowsEverySummaryRowWithItsLabelAndUnit) {
  const std::string t = DepositTable(AResult());
  int rows = 0;
  for (const ResultScalar& s : ResultScalars()) {
    if (!s.summary) {
      EXPECT_EQ(t.find(s.label), std::string::npos) << s.label;
      continue;
    }
    ++rows;
    const size_t at = t.find(s.label);
    ASSERT_NE(at, std::string::npos) << s.label;
    const std::string line = t.substr(at, t.find('\n', at) - at);
    if (std::string(s.name) == "critical_distance_m") {
      EXPECT_NE(line.find(" -"), std::string::npos) << line;
    } else {
      EXPECT_NE(line.find(std::string(" ") + s.unit), std::string::npos) << line;
    }
  }
  EXPECT_GE(rows, 10);
  EXPECT_NE(t.find("stop reason: at_rest (settling: settled)"), std::string::npos);
}

TEST(FormatTest, StateNamesRoundTrip) {
  for (v1::JobState s : {v1::JOB_STATE_QUEUED, v1::JOB_STATE_RUNNING, v1::JOB_STATE_SUCCEEDED,
                         v1::JOB_STATE_FAILED, v1::JOB_STATE_CANCELLED}) {
    v1::JobState back = v1::JOB_STATE_UNSPECIFIED;
    ASSERT_TRUE(StateFromName(StateName(s), &back)) << StateName(s);
    EXPECT_EQ(back, s);
  }
  v1::JobState x;
  EXPECT_FALSE(StateFromName("done", &x));
}

TEST(FormatTest, HumanDurations) {
  EXPECT_EQ(HumanDuration(42), "42 s");
  EXPECT_EQ(HumanDuration(600), "10 min");
  EXPECT_EQ(HumanDuration(7200), "2.0 h");
  EXPECT_EQ(HumanDuration(-1), "?");
  EXPECT_EQ(HumanDuration(std::nan("")), "?");
}

TEST(CliTest, ConnectionFlagsAreKnownToEveryCommand) {
  const Args a({"--server", "h:1", "--token", "t", "--tls-ca", "ca.pem", "--limit", "3"}, {});
  EXPECT_EQ(UnknownFlag(a, {"limit"}), "");
  EXPECT_EQ(UnknownFlag(a, {}), "--limit");
  EXPECT_EQ(a.Unknown({"limit"}), "--server");  // the bare parser knows only what it is told
}

}  // namespace
}  // namespace dem::cli
