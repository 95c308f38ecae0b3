// The shared text helpers (parse.hpp): numbers as OpenSim and motion-capture tools write them,
// trimming, and ASCII case.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "osimskin/core/parse.hpp"

namespace osimskin {
namespace {

TEST(Parse, NumbersInTheSpellingsTheFilesUse) {
  EXPECT_EQ(parse_double("1.5e-3"), 1.5e-3);
  EXPECT_EQ(parse_double("+2"), 2.0);
  EXPECT_TRUE(std::isinf(*parse_double("-1.#INF")));
  EXPECT_LT(*parse_double("-Inf"), 0.0);
  EXPECT_TRUE(std::isnan(*parse_double("1.#QNAN")));
  EXPECT_TRUE(std::isnan(*parse_double("NaN")));
  EXPECT_FALSE(parse_double("1.5x").has_value());
  EXPECT_FALSE(parse_double("").has_value());
  const auto values = parse_doubles(" 1\t2\r\n3 ");
  ASSERT_TRUE(values.has_value());
  EXPECT_EQ(*values, (std::vector<double>{1, 2, 3}));
  EXPECT_FALSE(parse_doubles("1 two 3").has_value());
}

TEST(Parse, TrimAndAsciiCase) {
  EXPECT_EQ(trim(" \t x y \r\n"), "x y");
  EXPECT_EQ(trim("   "), "");
  EXPECT_TRUE(iequals("Hand_R", "hand_r"));
  EXPECT_FALSE(iequals("hand", "hands"));
  EXPECT_EQ(ascii_lower("Hand_R.VTP"), "hand_r.vtp");
  // Only ASCII letters change: digits, punctuation and UTF-8 bytes are kept.
  EXPECT_EQ(ascii_lower("Z9-\xC3\x84x"), "z9-\xC3\x84x");
  EXPECT_EQ(ascii_lower(""), "");
}

}  // namespace
}  // namespace osimskin
