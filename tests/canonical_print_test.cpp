// The canonical printer and the condition simplifier.
#include "pfgen/symbolic/canonical_print.hpp"

#include <gtest/gtest.h>

#include "pfgen/symbolic/condition_simplify.hpp"
#include "pfgen/symbolic/expression_size.hpp"

namespace pfgen {
namespace {

using GiNaC::cos;
using GiNaC::ex;
using GiNaC::sin;

class CanonicalPrintTest : public ::testing::Test {
 protected:
  GiNaC::realsymbol q1{"q1"}, q2{"q2"}, a{"a"}, b{"b"}, M{"M"};
};

TEST_F(CanonicalPrintTest, SumsProductsAndQuotients) {
  EXPECT_EQ(canonical_string(b + a), "a+b");
  EXPECT_EQ(canonical_string(a - b), "a-b");
  EXPECT_EQ(canonical_string(b - a), "-a+b");
  EXPECT_EQ(canonical_string(2 * a * b / (3 * M)), "2*a*b/(3*M)");
  EXPECT_EQ(canonical_string(-a / M), "-a/M");
  EXPECT_EQ(canonical_string(1 / (a * b)), "1/(a*b)");
  EXPECT_EQ(canonical_string(GiNaC::pow(a + b, 2)), "(a+b)^2");
  EXPECT_EQ(canonical_string(GiNaC::sqrt(a)), "sqrt(a)");
  EXPECT_EQ(canonical_string(GiNaC::numeric(-3, 4)), "-3/4");
  EXPECT_EQ(canonical_string(2 * GiNaC::Pi), "2*Pi");
}

TEST_F(CanonicalPrintTest, SignsAreNormalizedInsideProductsAndOddFunctions) {
  EXPECT_EQ(canonical_string(sin(q2 - q1)), "-sin(q1-q2)");
  EXPECT_EQ(canonical_string(cos(q2 - q1)), "cos(q1-q2)");
  EXPECT_EQ(canonical_string(a * (b - a)), "-(a-b)*a");
  EXPECT_EQ(canonical_string(a * GiNaC::pow(b - a, 2)), "(a-b)^2*a");
  EXPECT_EQ(canonical_string(a * sin(q2 - q1)), "-a*sin(q1-q2)");
}

TEST_F(CanonicalPrintTest, TrigonometricIdentitiesCombineTerms) {
  EXPECT_EQ(canonical_string(combine_trig(sin(q1) * cos(q2) - cos(q1) * sin(q2))), "sin(q1-q2)");
  EXPECT_EQ(canonical_string(combine_trig(sin(q1) * cos(q2) + cos(q1) * sin(q2))), "sin(q1+q2)");
  EXPECT_EQ(canonical_string(combine_trig(cos(q1) * cos(q2) + sin(q1) * sin(q2))), "cos(q1-q2)");
  EXPECT_EQ(canonical_string(combine_trig(cos(q1) * cos(q2) - sin(q1) * sin(q2))), "cos(q1+q2)");
  EXPECT_EQ(canonical_string(combine_trig(a * GiNaC::pow(sin(q1), 2) + a * GiNaC::pow(cos(q1), 2))),
            "a");
}

TEST_F(CanonicalPrintTest, SinSquaredPlusCosSquaredIsOneWhereverItHides) {
  // Issue 20.7: a - a cos^2 = a sin^2, and the identity inside a perfect square of an
  // angle difference, which no pair of terms shows.
  EXPECT_EQ(canonical_string(combine_trig(4 * a - 4 * a * GiNaC::pow(cos(q2), 2))),
            "4*a*sin(q2)^2");
  const ex s1 = sin(q1), c1 = cos(q1), s12 = sin(q1 + q2), c12 = cos(q1 + q2);
  const ex square = 2 * c1 * c12 * s1 * s12 - GiNaC::pow(c1 * s12, 2) - GiNaC::pow(c12 * s1, 2);
  EXPECT_EQ(canonical_string(reduce_trig(square + GiNaC::pow(sin(q2), 2), true)), "0");
  EXPECT_EQ(canonical_string(reduce_trig(square + GiNaC::pow(sin(q2), 2), false)), "0");
  EXPECT_EQ(canonical_string(simplify_condition(a / (square * b - M))), "-a/(M+b*sin(q2)^2)");
  EXPECT_EQ(canonical_string(simplify_for_display(a * GiNaC::pow(s12, 2) + a * GiNaC::pow(c12, 2))),
            "a");
  // Two terms whose rests agree only once expanded merge to sin(x - x) = 0: both go (this
  // divided by a zero coefficient before).
  EXPECT_EQ(canonical_string(simplify_condition(sin(q1) * cos(q1) * (a + b) * b -
                                                cos(q1) * sin(q1) * (a * b + b * b))),
            "0");
}

TEST_F(CanonicalPrintTest, DeterminantOfTheFiveBarSimplifies) {
  const ex det =
      (-a * sin(q1) / M) * (-b * cos(q2) / (2 * M)) - (b * sin(q2) / (2 * M)) * (a * cos(q1) / M);
  EXPECT_EQ(canonical_string(simplify_condition(det)), "a*b*sin(q1-q2)/(2*M^2)");
}

TEST_F(CanonicalPrintTest, ExpressionSizeCountsNodes) {
  EXPECT_EQ(expression_size(a, 100), 1u);
  EXPECT_EQ(expression_size(a + b, 100), 3u);
}

}  // namespace
}  // namespace pfgen
