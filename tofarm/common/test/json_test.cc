#include "tofarm/common/json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <random>
#include <string>

namespace tofarm::common {
namespace {

TEST(JsonTest, ScalarsAndEscapes) {
  EXPECT_EQ(Json().Dump(), "null");
  EXPECT_EQ(Json(true).Dump(), "true");
  EXPECT_EQ(Json(false).Dump(), "false");
  EXPECT_EQ(Json(42).Dump(), "42");
  EXPECT_EQ(Json(-7L).Dump(), "-7");
  EXPECT_EQ(Json(0.5).Dump(), "0.5");
  EXPECT_EQ(Json(1e20).Dump(), "1e+20");
  EXPECT_EQ(Json(std::numeric_limits<double>::quiet_NaN()).Dump(), "null");
  EXPECT_EQ(Json(std::numeric_limits<double>::infinity()).Dump(), "null");
  EXPECT_EQ(Json("a\"b\\c\nd\te\x01").Dump(), "\"a\\\"b\\\\c\\nd\\te\\u0001\"");
  EXPECT_EQ(Json(std::string("µm")).Dump(), "\"µm\"");
  EXPECT_EQ(Json(std::optional<double>()).Dump(), "null");
  EXPECT_EQ(Json(std::optional<double>(2.0)).Dump(), "2");
}

TEST(JsonTest, NumbersRoundTripThroughText) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> mant(-1, 1);
  std::uniform_int_distribution<int> expo(-300, 300);
  for (int k = 0; k < 20000; ++k) {
    const double v = std::ldexp(mant(rng), expo(rng));
    const std::string s = Json(v).Dump();
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
  EXPECT_EQ(Json(0.1).Dump(), "0.1");
  EXPECT_EQ(Json(1.0 / 3.0).Dump(), "0.33333333333333331");
}

TEST(JsonTest, ObjectsKeepOrderAndReplaceKeys) {
  Json j = Json::MakeObject();
  j.Set("b", 1).Set("a", "x").Set("b", 2);
  EXPECT_EQ(j.Dump(), "{\"b\":2,\"a\":\"x\"}");
  Json n;  // null becomes an object on Set, an array on Push
  n.Set("k", Json());
  EXPECT_EQ(n.Dump(), "{\"k\":null}");
  Json a;
  a.Push(1).Push("two");
  EXPECT_EQ(a.Dump(), "[1,\"two\"]");
  EXPECT_THROW(a.Set("k", 1), std::logic_error);
  EXPECT_THROW(j.Push(1), std::logic_error);
  EXPECT_EQ(Json::MakeObject().Dump(2), "{}");
  EXPECT_EQ(Json::MakeArray().Dump(2), "[]");
}

TEST(JsonTest, PrettyPrinting) {
  Json j = Json::MakeObject();
  const double xs[3] = {1, 2.5, 3};
  j.Set("v", Json::Numbers(xs, xs + 3));
  Json inner = Json::MakeObject();
  inner.Set("z", false);
  j.Set("o", inner);
  Json list = Json::MakeArray();
  list.Push(inner);
  j.Set("l", list);
  EXPECT_EQ(j.Dump(2),
            "{\n  \"v\": [1, 2.5, 3],\n  \"o\": {\n    \"z\": false\n  },\n  \"l\": [\n    {\n"
            "      \"z\": false\n    }\n  ]\n}");
  EXPECT_EQ(j.Dump(), "{\"v\":[1,2.5,3],\"o\":{\"z\":false},\"l\":[{\"z\":false}]}");
}

}  // namespace
}  // namespace tofarm::common
