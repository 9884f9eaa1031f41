// The IR: canonical forms, CSE independent of the order of outputs, numeric round trip,
// integer powers as multiplications, and the literal policy.
#include "pfgen/ir/ir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "pfgen/emit/emit.hpp"

namespace pfgen {
namespace {

using GiNaC::ex;

class IrTest : public ::testing::Test {
 protected:
  GiNaC::realsymbol a{"a"}, b{"b"}, c{"c"};
  std::vector<std::pair<ex, int>> inputs() const { return {{a, 0}, {b, 1}, {c, 2}}; }
};

TEST_F(IrTest, EqualValuesInDifferentFormsShareOneNode) {
  ir::Graph g;
  ir::Lowering low(g, inputs());
  EXPECT_EQ(low.lower(GiNaC::sin(b - a)), low.lower(-GiNaC::sin(a - b)));
  EXPECT_EQ(low.lower(GiNaC::cos(b - a)), low.lower(GiNaC::cos(a - b)));
  EXPECT_EQ(low.lower((a - b) * (c - a)), low.lower((b - a) * (a - c)));
  // 2a + 2b and 2(a + b) are one node.
  EXPECT_EQ(low.lower(2 * a + 2 * b), low.lower(ex(2) * (a + b)));
  EXPECT_EQ(low.lower(a * b * c), low.lower(c * (b * a)));
}

TEST_F(IrTest, CseResultDoesNotDependOnTheOrderOfOutputs) {
  const std::vector<ex> outputs = {GiNaC::pow(GiNaC::sin(a) + b, 3) * c,
                                   GiNaC::sin(a) * GiNaC::cos(a), (GiNaC::sin(a) + b) / (c + 1),
                                   GiNaC::sqrt(a * a + b * b)};
  auto build = [&](const std::vector<int>& order) {
    ir::Graph g;
    ir::Lowering low(g, inputs());
    std::vector<int> roots(outputs.size());
    for (int i : order)
      roots[static_cast<std::size_t>(i)] = low.lower(outputs[static_cast<std::size_t>(i)]);
    const std::vector<int> scheduled = ir::schedule(g, roots);
    // The roots' values too, bit for bit: the same expressions, not only as many operations.
    std::vector<double> values(g.size());
    const double in[3] = {0.3, -1.7, 2.9};
    ir::evaluate_nodes(g, scheduled, in, values.data());
    std::vector<double> results;
    for (int r : roots) results.push_back(values[static_cast<std::size_t>(r)]);
    return std::tuple{ir::count_ops(g, scheduled).total(), scheduled.size(), results};
  };
  const auto forward = build({0, 1, 2, 3});
  EXPECT_EQ(build({3, 2, 1, 0}), forward);
  EXPECT_EQ(build({2, 0, 3, 1}), forward);
}

TEST_F(IrTest, LoweringRoundTripsNumerically) {
  const std::vector<ex> exprs = {
      a * -b + c,
      GiNaC::pow(a + b, 5) - GiNaC::pow(a - c, -3),
      GiNaC::atan2(b - a, c) + GiNaC::tanh(a * b) - GiNaC::sinh(b - a),
      GiNaC::sqrt(a * a + 1) * GiNaC::pow(b * b + 2, GiNaC::numeric(-3, 2)),
      GiNaC::exp(-a) * GiNaC::log(c + 3) / GiNaC::abs(b - 4) +
          GiNaC::pow(a + 2, GiNaC::numeric(1, 3)),
      GiNaC::asin(a / 3) + GiNaC::acos(b / 4) + GiNaC::atan(c) + GiNaC::tan(a) + GiNaC::cosh(b)};
  const GiNaC::exmap at = {
      {a, GiNaC::numeric(3, 10)}, {b, GiNaC::numeric(-7, 10)}, {c, GiNaC::numeric(11, 10)}};
  for (const ex& e : exprs) {
    ir::Graph g;
    ir::Lowering low(g, inputs());
    const int root = low.lower(e);
    const double value = ir::evaluate(g, {0.3, -0.7, 1.1})[static_cast<std::size_t>(root)];
    const double expected = GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(e.subs(at))).to_double();
    EXPECT_NEAR(value, expected, 1e-14 * (1 + std::abs(expected))) << e;
  }
}

TEST_F(IrTest, IntegerPowersBecomeMultiplications) {
  ir::Graph g;
  ir::Lowering low(g, inputs());
  const int root = low.lower(GiNaC::pow(a, 8) + GiNaC::pow(a, 4) + GiNaC::pow(a, 2));
  const auto scheduled = ir::schedule(g, {root});
  const ir::OpCounts counts = ir::count_ops(g, scheduled);
  EXPECT_EQ(counts.calls, 0);
  EXPECT_EQ(counts.muls, 3);  // a2 = a*a, a4 = a2*a2, a8 = a4*a4
  EXPECT_EQ(counts.adds, 2);
}

TEST_F(IrTest, SinAndCosOfOneArgumentAreComputedOnce) {
  ir::Graph g;
  ir::Lowering low(g, inputs());
  const std::vector<int> roots = {low.lower(GiNaC::sin(a + b) * c),
                                  low.lower(GiNaC::cos(a + b) + GiNaC::sin(b + a)),
                                  low.lower(GiNaC::pow(GiNaC::cos(b + a), 2))};
  EXPECT_EQ(ir::count_ops(g, ir::schedule(g, roots)).calls, 2);
}

TEST(LiteralTest, ShortestRoundTripWithADecimalPoint) {
  EXPECT_EQ(format_literal(2.0, false), "2.0");
  EXPECT_EQ(format_literal(0.1, false), "0.1");
  EXPECT_EQ(format_literal(1e-9, false), "1.0e-09");
  EXPECT_EQ(format_literal(1.5e300, false), "1.5e+300");
  EXPECT_EQ(format_literal(M_PI, false), "3.141592653589793");
  EXPECT_EQ(format_literal(1.0 / 3.0, false), "0.3333333333333333");
  EXPECT_EQ(format_literal(0.32, true), "0.32f");
  EXPECT_EQ(format_literal(3.0, true), "3.0f");
  for (double v : {0.1, 1.0 / 3.0, 2.0 / 7.0, 1e-300, 123456.789, 6.02214076e23}) {
    EXPECT_EQ(std::stod(format_literal(v, false)), v);
  }
}

}  // namespace
}  // namespace pfgen
