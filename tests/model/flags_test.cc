// The one flag parser of demctl, demd and dem-worker (model/flags.h).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "model/flags.h"

namespace dem {
namespace {

TEST(ArgsTest, ValuesBooleansAndPositionals) {
  const Args a({"c-1", "--slope", "45", "--stone=30", "--json", "--set", "a=1", "--set", "b=2",
                "--", "--odd"},
               {"json"});
  EXPECT_EQ(a.error(), "");
  EXPECT_EQ(a.Get("slope"), "45");
  EXPECT_EQ(a.Get("stone"), "30");
  EXPECT_TRUE(a.Has("json"));
  EXPECT_EQ(a.GetAll("set"), (std::vector<std::string>{"a=1", "b=2"}));
  EXPECT_EQ(a.positional(), (std::vector<std::string>{"c-1", "--odd"}));
  EXPECT_EQ(a.Unknown({"slope", "stone", "set"}), "");
  EXPECT_EQ(a.Unknown({"slope", "set"}), "--stone");
}

TEST(ArgsTest, AFlagWithoutItsValueIsNamed) {
  EXPECT_EQ(Args({"--slope"}, {}).error(), "--slope needs a value");
  EXPECT_EQ(Args({"--json"}, {"json"}).error(), "");
}

TEST(ParseTest, NumbersAreCheckedAndTheFlagNamed) {
  double d = 0;
  std::string err;
  EXPECT_TRUE(ParseDouble("--slope", "45.5", &d, &err));
  EXPECT_EQ(d, 45.5);
  for (const char* bad : {"", "45x", "nan", "inf", "1e999"}) {
    err.clear();
    EXPECT_FALSE(ParseDouble("--slope", bad, &d, &err)) << bad;
    EXPECT_EQ(err.rfind("--slope expects a number", 0), 0u) << err;
  }
  std::vector<double> v;
  EXPECT_TRUE(ParseDoubles("--slopes", "30,45,65", &v, &err));
  EXPECT_EQ(v, (std::vector<double>{30, 45, 65}));
  EXPECT_FALSE(ParseDoubles("--slopes", "30,,65", &v, &err));
  EXPECT_NE(err.find("--slopes"), std::string::npos);
  EXPECT_FALSE(ParseDoubles("--slopes", "", &v, &err));
  long n = 0;
  EXPECT_TRUE(ParseInt("--limit", "12", 1, 100, &n, &err));
  EXPECT_EQ(n, 12);
  for (const char* bad : {"0", "101", "1.5", "", "99999999999999999999"}) {
    EXPECT_FALSE(ParseInt("--limit", bad, 1, 100, &n, &err)) << bad;
    EXPECT_EQ(err, std::string("--limit expects an integer in [1, 100], got '") + bad + "'");
  }
}

TEST(ParseTest, ANumberInARange) {
  double d = 0;
  std::string err;
  EXPECT_TRUE(ParseNumberIn("--lease-seconds", "30", 1, 3600, &d, &err));
  EXPECT_EQ(d, 30);
  for (const char* bad : {"0.5", "3601", "x", "", "nan"}) {
    EXPECT_FALSE(ParseNumberIn("--lease-seconds", bad, 1, 3600, &d, &err)) << bad;
    EXPECT_EQ(err, std::string("--lease-seconds expects a number in [1, 3600], got '") + bad + "'");
  }
}

}  // namespace
}  // namespace dem
