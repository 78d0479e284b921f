#include "firmware/cli_args.hpp"

#include <cstdint>

#include <gtest/gtest.h>

namespace sf::fw {
namespace {

TEST(CliArgs, PositiveIntegerIsDigitsOnlyAndAboveZero) {
  std::uint64_t n = 7;
  EXPECT_EQ(parse_positive_integer("360", n), "");
  EXPECT_EQ(n, 360u);
  EXPECT_EQ(parse_positive_integer("18446744073709551615", n), "");
  EXPECT_EQ(n, UINT64_MAX);
  for (const char* bad : {"", "0", "-1", "+1", " 1", "1 ", "1.5", "1e3", "abc", "0x10", "18446744073709551616"}) {
    n = 7;
    EXPECT_EQ(parse_positive_integer(bad, n), "must be a positive whole number") << "'" << bad << "'";
    EXPECT_EQ(n, 7u) << "'" << bad << "' changed the output";
  }
}

TEST(CliArgs, PositiveNumberIsFiniteAndAboveZero) {
  double s = 1;
  EXPECT_EQ(parse_positive_number("5000", s), "");
  EXPECT_EQ(s, 5000.0);
  EXPECT_EQ(parse_positive_number("1e-3", s), "");
  EXPECT_EQ(s, 1e-3);
  for (const char* bad : {"", "0", "-5000", "nan", "inf", "5k", " 5", "1e999", "+5"}) {
    s = 1;
    EXPECT_EQ(parse_positive_number(bad, s), "must be a positive number") << "'" << bad << "'";
    EXPECT_EQ(s, 1.0) << "'" << bad << "' changed the output";
  }
}

TEST(CliArgs, IntrinsicsAreFourNumbersWithNormalPositiveFocalLengths) {
  IntrinsicsArg k;
  EXPECT_EQ(parse_intrinsics("517.3,516.5,318.6,255.3", k), "");
  EXPECT_FLOAT_EQ(k.fx, 517.3f);
  EXPECT_FLOAT_EQ(k.fy, 516.5f);
  EXPECT_FLOAT_EQ(k.cx, 318.6f);
  EXPECT_FLOAT_EQ(k.cy, 255.3f);
  EXPECT_EQ(parse_intrinsics(" 525 , 525,-3, 0 ", k), "");  // spaces around values; any finite centre
  EXPECT_EQ(k.cx, -3.0f);
  for (const char* bad : {"", "525,525,319.5", "525,525,319.5,239.5,1", "525,,319.5,239.5", "525;525;319.5;239.5",
                          "0,525,319.5,239.5", "-525,525,319.5,239.5", "1e-45,525,319.5,239.5", "525,inf,1,2",
                          "525,525,nan,2", "525,525,1,1e39", "525,525,1,2,", "a,b,c,d"}) {
    IntrinsicsArg untouched{1, 2, 3, 4};
    EXPECT_EQ(parse_intrinsics(bad, untouched), "expected fx,fy,cx,cy with fx and fy positive (pixels)") << bad;
    EXPECT_TRUE(untouched.fx == 1 && untouched.fy == 2 && untouched.cx == 3 && untouched.cy == 4) << bad;
  }
}

}  // namespace
}  // namespace sf::fw
