// The expression parser: operator precedence and signs (where GiNaC's own parser is
// wrong), exact decimals, declared names only, positions and limits.
#include "pfgen/model/expression_parser.hpp"

#include <gtest/gtest.h>

namespace pfgen {
namespace {

using GiNaC::ex;

class ExpressionParserTest : public ::testing::Test {
 protected:
  ExpressionParserTest() {
    scope_.add("a", a_, NameKind::kParameter);
    scope_.add("b", b_, NameKind::kParameter);
    scope_.add("c", c_, NameKind::kParameter);
    scope_.add("x", x_, NameKind::kCoordinate);
    scope_.add("I", i_, NameKind::kParameter);
    scope_.add("dx", dx_, NameKind::kVelocity);
  }

  std::optional<ex> parse(const std::string& text, unsigned allowed = ~0u) {
    diagnostics_ = Diagnostics("m.toml");
    return parse_expression({text, {3, 5}, true, {}}, scope_, {"[t].k", allowed, "parameters"},
                            diagnostics_);
  }
  ex ok(const std::string& text) {
    auto e = parse(text);
    EXPECT_TRUE(e.has_value()) << text << ": " << diagnostics_.format();
    return e.value_or(ex(0));
  }
  std::string error(const std::string& text, unsigned allowed = ~0u) {
    auto e = parse(text, allowed);
    EXPECT_FALSE(e.has_value()) << text;
    return diagnostics_.format();
  }
  static bool same(const ex& a, const ex& b) { return (a - b).expand().is_zero(); }

  GiNaC::realsymbol a_{"a"}, b_{"b"}, c_{"c"}, x_{"x"}, i_{"I"}, dx_{"dx"};
  Scope scope_;
  Diagnostics diagnostics_{"m.toml"};
};

TEST_F(ExpressionParserTest, SignAfterBinaryOperatorBindsToTheNextOperandOnly) {
  EXPECT_TRUE(same(ok("a*-b+c"), -a_ * b_ + c_));
  EXPECT_TRUE(same(ok("a--b+c"), a_ + b_ + c_));
  EXPECT_TRUE(same(ok("a + -b*c"), a_ - b_ * c_));
  EXPECT_TRUE(same(ok("a^-b+c"), GiNaC::pow(a_, -b_) + c_));
  EXPECT_TRUE(same(ok("x^-1/2"), GiNaC::pow(x_, -1) / 2));
  EXPECT_TRUE(same(ok("2^-1"), GiNaC::numeric(1, 2)));
}

TEST_F(ExpressionParserTest, PowerIsRightAssociativeAndAboveUnaryMinus) {
  EXPECT_TRUE(same(ok("x^a^b"), GiNaC::pow(x_, GiNaC::pow(a_, b_))));
  EXPECT_TRUE(same(ok("-x^2"), -GiNaC::pow(x_, 2)));
  EXPECT_TRUE(same(ok("(-x)^2"), GiNaC::pow(x_, 2)));
  EXPECT_TRUE(same(ok("a/b/c"), a_ / (b_ * c_)));
  EXPECT_TRUE(same(ok("a-b-c"), a_ - b_ - c_));
}

TEST_F(ExpressionParserTest, DecimalsAreExactRationals) {
  EXPECT_TRUE(ok("0.32").is_equal(GiNaC::numeric(8, 25)));
  EXPECT_TRUE(ok("1e-3").is_equal(GiNaC::numeric(1, 1000)));
  EXPECT_TRUE(ok("2.5E2").is_equal(GiNaC::numeric(250)));
  EXPECT_TRUE(ok(".5").is_equal(GiNaC::numeric(1, 2)));
  EXPECT_TRUE(ok("0.1 + 0.2 - 0.3").is_zero());
}

TEST_F(ExpressionParserTest, DeclaredNamesOnlyAndIIsAnOrdinaryName) {
  EXPECT_TRUE(same(ok("I*x"), i_ * x_));  // GiNaC's parser would read the imaginary unit
  EXPECT_TRUE(same(ok("2*Pi"), 2 * GiNaC::Pi));
  EXPECT_EQ(error("x + zeta"), "m.toml:3:10: error: unknown name \"zeta\" in [t].k\n");
  EXPECT_EQ(error("a*dx", static_cast<unsigned>(NameKind::kParameter)),
            "m.toml:3:8: error: velocity \"dx\" may not appear in [t].k: it may use only "
            "parameters\n");
}

TEST_F(ExpressionParserTest, FunctionsFromTheListWithTheirArity) {
  EXPECT_TRUE(same(ok("atan2(a, b)"), GiNaC::atan2(a_, b_)));
  EXPECT_TRUE(same(ok("sqrt(x)^2"), x_));
  EXPECT_EQ(error("sec(x)"), "m.toml:3:6: error: unknown function \"sec\" in [t].k\n");
  EXPECT_EQ(error("atan2(x)"),
            "m.toml:3:6: error: function atan2 takes 2 arguments, 1 given in [t].k\n");
  EXPECT_EQ(error("x(2)"), "m.toml:3:6: error: \"x\" in [t].k is not a function\n");
  EXPECT_EQ(error("sin + 1"),
            "m.toml:3:6: error: function sin in [t].k needs arguments in parentheses\n");
}

TEST_F(ExpressionParserTest, SyntaxErrorsArePositioned) {
  EXPECT_EQ(error("(x + 1"), "m.toml:3:6: error: unbalanced '(' in [t].k\n");
  EXPECT_EQ(error("x +* 1"),
            "m.toml:3:9: error: expected a number, name or '(' in [t].k, found '*'\n");
  EXPECT_EQ(error("x**2"), "m.toml:3:8: error: unexpected '*' in [t].k (use ^ for powers)\n");
  EXPECT_EQ(error("x $ 1"), "m.toml:3:8: error: unexpected '$' in [t].k\n");
  EXPECT_EQ(error(""), "m.toml:3:6: error: empty expression in [t].k\n");
  EXPECT_EQ(error("x )"), "m.toml:3:8: error: unexpected ')' in [t].k\n");
}

TEST_F(ExpressionParserTest, UndefinedValuesAreErrors) {
  EXPECT_EQ(error("1/(a - a)"), "m.toml:3:7: error: division by zero in [t].k\n");
  EXPECT_EQ(error("log(0)"),
            "m.toml:3:6: error: function log in [t].k is undefined (division by zero or a pole)\n");
  EXPECT_EQ(error("0^-1"), "m.toml:3:7: error: 0 raised to a non-positive power in [t].k\n");
}

TEST_F(ExpressionParserTest, LimitsGiveErrorsNotCrashes) {
  const std::string deep = std::string(200000, '(') + "x" + std::string(200000, ')');
  EXPECT_EQ(error(deep),
            "m.toml:3:262: error: expression in [t].k is nested deeper than 256 "
            "levels\n");
  EXPECT_EQ(
      error("x^100000000"),
      "m.toml:3:8: error: exponent in [t].k is too large: its magnitude may be at most 100\n");
  EXPECT_EQ(
      error("10^10^8"),
      "m.toml:3:9: error: exponent in [t].k is too large: its magnitude may be at most 100\n");
  EXPECT_EQ(error("(10^99)^99"), "m.toml:3:14: error: number in [t].k is too large\n");
  EXPECT_EQ(error("1e400"),
            "m.toml:3:6: error: number 1e400 in [t].k is outside the range of double (magnitude "
            "2.2e-308 to 1.8e308)\n");
  EXPECT_EQ(error(std::string(200000, '-') + "x"),
            "m.toml:3:262: error: expression in [t].k is nested deeper than 256 levels\n");
  EXPECT_TRUE(same(ok("x^100"), GiNaC::pow(x_, 100)));
}

// Issue 14.6: a number is never rounded into a wrong double. Literals below double's normal
// range used to become 0 silently; constant products are folded exactly and checked.
TEST_F(ExpressionParserTest, NumbersOutsideDoublesNormalRangeAreRangeErrors) {
  const std::string range = " is outside the range of double (magnitude 2.2e-308 to 1.8e308)\n";
  EXPECT_EQ(error("x + 1e-331"), "m.toml:3:10: error: number 1e-331 in [t].k" + range);
  EXPECT_EQ(error("1e-310*x"), "m.toml:3:6: error: number 1e-310 in [t].k" + range);
  EXPECT_EQ(error("1e-999999*x"), "m.toml:3:6: error: number 1e-999999 in [t].k" + range);
  EXPECT_EQ(error("1e200*1e200"),
            "m.toml:3:11: error: '*' in [t].k gives 1e400, outside the range of double "
            "(magnitude 2.2e-308 to 1.8e308)\n");
  EXPECT_EQ(error("1e-200/1e200"),
            "m.toml:3:12: error: '/' in [t].k gives 1e-400, outside the range of double "
            "(magnitude 2.2e-308 to 1.8e308)\n");
  // The ends of the range are fine, and exact: 2.2250738585072014e-308 is the smallest
  // normal double, 1e308 is below the largest.
  EXPECT_TRUE(same(ok("1e308"), GiNaC::numeric(10).power(308)));
  EXPECT_TRUE(
      ok("2.2250738585072014e-308*x")
          .is_equal(GiNaC::numeric("22250738585072014") / GiNaC::numeric(10).power(324) * x_));
  EXPECT_TRUE(same(ok("0e-999"), GiNaC::numeric(0)));
}

TEST_F(ExpressionParserTest, ColumnsFallBackToTheStringStartWithoutExactColumns) {
  diagnostics_ = Diagnostics("m.toml");
  auto e = parse_expression({"x + zeta", {7, 2}, false, {}}, scope_, {"[t].k", ~0u, "all"},
                            diagnostics_);
  EXPECT_FALSE(e);
  EXPECT_EQ(diagnostics_.format(), "m.toml:7:2: error: unknown name \"zeta\" in [t].k\n");
}

}  // namespace
}  // namespace pfgen
