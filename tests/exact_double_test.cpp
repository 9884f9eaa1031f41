// Exact numbers into doubles (issue 14.6): the conversion is correctly rounded, checked
// against strtod (correctly rounded for decimal text in glibc) on random decimals, and a
// value outside double's normal range is a RangeError, never 0 or inf.
#include "pfgen/model/exact_double.hpp"

#include <gtest/gtest.h>

#include <cfloat>
#include <cstdlib>
#include <random>
#include <string>

namespace pfgen {
namespace {

using GiNaC::numeric;

numeric decimal(const std::string& digits, long exponent) {
  const numeric ten = numeric(10);
  const numeric m(digits.c_str());
  return exponent >= 0 ? m * ten.power(exponent) : m / ten.power(-exponent);
}

TEST(ExactDoubleTest, RandomDecimalsRoundLikeStrtod) {
  std::mt19937 rng(20261215);
  std::uniform_int_distribution<int> length(1, 30), digit(0, 9), exponent(-320, 300);
  int checked = 0;
  for (int k = 0; k < 20000; ++k) {
    std::string digits(1, static_cast<char>('1' + digit(rng) % 9));
    const int n = length(rng);
    for (int i = 1; i < n; ++i) digits += static_cast<char>('0' + digit(rng));
    const long e = exponent(rng);
    const std::string text = digits + "e" + std::to_string(e);
    const double expected = std::strtod(text.c_str(), nullptr);
    const numeric exact = decimal(digits, e);
    if (expected != 0.0 && std::abs(expected) >= DBL_MIN && std::abs(expected) <= DBL_MAX) {
      EXPECT_EQ(exact_to_double(exact), expected) << text;
      EXPECT_EQ(exact_to_double(-exact), -expected) << text;
      ++checked;
    } else {
      EXPECT_THROW(exact_to_double(exact), RangeError) << text;
    }
  }
  EXPECT_GT(checked, 15000);
}

TEST(ExactDoubleTest, TiesGoToEvenAndFractionsToTheNearest) {
  // 2^53 + 1 lies halfway between two doubles: to the even one, 2^53.
  EXPECT_EQ(exact_to_double(numeric("9007199254740993")), 9007199254740992.0);
  EXPECT_EQ(exact_to_double(numeric("9007199254740995")), 9007199254740996.0);
  EXPECT_EQ(exact_to_double(numeric(1, 10)), 0.1);
  EXPECT_EQ(exact_to_double(numeric(1, 3)), 1.0 / 3.0);
  EXPECT_EQ(exact_to_double(numeric(10007, 7)), 1429.5714285714287);
  EXPECT_EQ(exact_to_double(numeric(0)), 0.0);
}

TEST(ExactDoubleTest, TheNormalRangeEndsAreKeptAndBeyondThemIsARangeError) {
  const numeric two = numeric(2);
  EXPECT_EQ(exact_to_double(two.power(-1022)), DBL_MIN);
  EXPECT_EQ(exact_to_double((two - two.power(-52)) * two.power(1023)), DBL_MAX);
  EXPECT_THROW(exact_to_double(two.power(-1023)), RangeError);  // subnormal
  EXPECT_THROW(exact_to_double(decimal("1", -310)), RangeError);
  EXPECT_THROW(exact_to_double(decimal("1", 309)), RangeError);
  try {
    exact_to_double(decimal("1", -310));
    FAIL() << "no RangeError";
  } catch (const RangeError& e) {
    EXPECT_EQ(e.value(), "1e-310");
    EXPECT_FALSE(e.overflow());
    EXPECT_EQ(std::string(e.what()), "1e-310 is below double's range");
  }
}

TEST(ExactDoubleTest, FoldedProductsThatLeaveTheRangeThrow) {
  EXPECT_EQ(checked_product(3.0, 0.5), 1.5);
  EXPECT_EQ(checked_product(0.0, 1e-300), 0.0);
  EXPECT_THROW(checked_product(1e-200, 1e-200), RangeError);
  EXPECT_THROW(checked_product(1e200, 1e200), RangeError);
  EXPECT_THROW(checked_quotient(1e-300, 1e100), RangeError);
  EXPECT_THROW(checked_quotient(1e300, 1e-100), RangeError);
  EXPECT_EQ(checked_value(1e-30, "double"), 1e-30);
  EXPECT_THROW(checked_value(1e-40, "float"), RangeError);  // subnormal in float
  EXPECT_THROW(checked_value(1e39, "float"), RangeError);
}

TEST(ExactDoubleTest, ApproximateTextNeedsNoDouble) {
  EXPECT_EQ(approximate_text(decimal("1", -310)), "1e-310");
  EXPECT_EQ(approximate_text(-decimal("3", 400)), "-3e400");
  EXPECT_EQ(approximate_text(numeric(1, 3)), "3.33e-1");
  EXPECT_EQ(approximate_text(numeric(0)), "0");
}

}  // namespace
}  // namespace pfgen
