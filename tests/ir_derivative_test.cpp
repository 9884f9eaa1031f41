// Algorithmic differentiation on the IR (ir_derivative.hpp) and the partial-term sharing
// pass (ir_sharing.hpp): reverse and forward sweeps against pfgen's symbolic derivative for
// every operation, the Lagrangian right-hand side and the virtual-output pieces against
// the symbolic route on real models, and sharing that keeps values and saves what it says.
#include "pfgen/ir/ir_derivative.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "pfgen/emit/emitted_derivatives.hpp"
#include "pfgen/ir/ir_sharing.hpp"
#include "pfgen/symbolic/derivative.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using GiNaC::ex;

class IrDerivativeTest : public ::testing::Test {
 protected:
  GiNaC::realsymbol a{"a"}, b{"b"}, c{"c"};
  std::vector<std::pair<ex, int>> inputs() const { return {{a, 0}, {b, 1}, {c, 2}}; }
  const std::vector<double> at{0.3, -0.7, 1.1};
  // Every operation of the IR, integer powers of both signs, a quotient, shared nodes.
  std::vector<ex> cases() const {
    const ex shared = GiNaC::sin(a + b) * c;
    return {a * b * c / (a - 2),
            GiNaC::pow(a + b, 5) - GiNaC::pow(a - c, -3) + GiNaC::pow(b, 2) * GiNaC::pow(c, 3),
            GiNaC::sqrt(a * a + 1) * GiNaC::pow(b * b + 2, GiNaC::numeric(-3, 2)),
            GiNaC::pow(c, GiNaC::numeric(1, 3)) + GiNaC::pow(c + 1, a),
            GiNaC::sin(a * b) + GiNaC::cos(b - c) + GiNaC::tan(a / 2),
            GiNaC::asin(a / 3) + GiNaC::acos(b / 4) + GiNaC::atan(c),
            GiNaC::atan2(b - a, c) + GiNaC::atan2(a, b * c),
            GiNaC::sinh(b - a) + GiNaC::cosh(a * c) + GiNaC::tanh(a * b),
            GiNaC::exp(-a) * GiNaC::log(c + 3) + GiNaC::abs(b - 4),
            shared * shared + GiNaC::pow(shared, 3) - shared / (1 + c * c)};
  }
  double value(const ex& e) const {
    const GiNaC::exmap m = {
        {a, GiNaC::numeric(3, 10)}, {b, GiNaC::numeric(-7, 10)}, {c, GiNaC::numeric(11, 10)}};
    return GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(e.subs(m))).to_double();
  }
};

TEST_F(IrDerivativeTest, ReverseSweepGivesTheGradient) {
  for (const ex& e : cases()) {
    ir::Graph g;
    ir::Lowering low(g, inputs());
    const std::vector<int> grad = ir::gradient(g, low.lower(e), {0, 1, 2});
    const std::vector<double> v = ir::evaluate(g, at);
    const GiNaC::realsymbol* s[] = {&a, &b, &c};
    for (int i = 0; i < 3; ++i) {
      const double expected = value(derivative(e, *s[i]));
      EXPECT_NEAR(v[static_cast<std::size_t>(grad[static_cast<std::size_t>(i)])], expected,
                  1e-12 * (1 + std::abs(expected)))
          << e << " d/d" << *s[i];
    }
  }
}

TEST_F(IrDerivativeTest, ForwardSweepGivesDirectionalDerivativesAndSecondOnes) {
  for (const ex& e : cases()) {
    ir::Graph g;
    ir::Lowering low(g, inputs());
    const int root = low.lower(e);
    // Direction (a, b, c) -> (1, c, 0): the tangent is d/da + c d/db.
    const std::vector<int> seeds = {g.one(), g.input(2), -1};
    const int t1 = ir::tangent(g, {root}, seeds)[0];
    const int t2 = ir::tangent(g, {t1}, seeds)[0];
    const std::vector<double> v = ir::evaluate(g, at);
    const ex first = derivative(e, a) + c * derivative(e, b);
    const ex second = derivative(first, a) + c * derivative(first, b);
    EXPECT_NEAR(v[static_cast<std::size_t>(t1)], value(first), 1e-12 * (1 + std::abs(value(first))))
        << e;
    EXPECT_NEAR(v[static_cast<std::size_t>(t2)], value(second),
                1e-11 * (1 + std::abs(value(second))))
        << e;
  }
}

TEST_F(IrDerivativeTest, ConstantsHaveZeroDerivatives) {
  ir::Graph g;
  ir::Lowering low(g, inputs());
  const int root = low.lower(GiNaC::sin(a) * b);
  const std::vector<int> grad = ir::gradient(g, root, {2});
  EXPECT_EQ(g.node(grad[0]).op, ir::Op::kConst);
  EXPECT_EQ(g.node(grad[0]).value, 0.0);
  const int t = ir::tangent(g, {root}, {-1, -1, g.one()})[0];
  EXPECT_EQ(g.node(t).op, ir::Op::kConst);
}

// The sharing pass on sums whose terms contain each other's: values unchanged, and the
// additions of the nested sums a+b, a+b+c, a+b+c+d drop from 1 + 2 + 3 to 1 + 1 + 1.
TEST_F(IrDerivativeTest, SharingReusesNestedSumsAndProducts) {
  GiNaC::realsymbol d{"d"};
  ir::Graph g;
  ir::Lowering low(g, {{a, 0}, {b, 1}, {c, 2}, {d, 3}});
  const std::vector<int> sums = {low.lower(GiNaC::sin(a + b)), low.lower(GiNaC::sin(a + b + c)),
                                 low.lower(GiNaC::sin(a + b + c + d)),
                                 low.lower(GiNaC::sin(2 * a + 2 * b + d))};
  EXPECT_EQ(ir::count_ops(g, ir::schedule(g, sums)).adds, 1 + 2 + 3 + 2);
  const std::vector<int> shared = ir::share_partial_terms(g, sums);
  const ir::OpCounts counts = ir::count_ops(g, ir::schedule(g, shared));
  EXPECT_EQ(counts.adds, 1 + 1 + 1 + 1);  // 2a + 2b + d = 2 (a + b) + d
  const std::vector<int> products = {low.lower(a * b), low.lower(3 * a * b * c),
                                     low.lower(a * b * c / d)};
  EXPECT_EQ(ir::count_ops(g, ir::schedule(g, products)).muls, 1 + 3 + 2);
  const std::vector<int> shared_products = ir::share_partial_terms(g, products);
  // a b; (a b) c times 3; (3 a b c) / 3 / d: one multiplication (by 1/3) and the division.
  const ir::OpCounts product_counts = ir::count_ops(g, ir::schedule(g, shared_products));
  EXPECT_EQ(product_counts.muls, 1 + 2 + 1);
  EXPECT_EQ(product_counts.divs, 1);
  const std::vector<double> v = ir::evaluate(g, {0.3, -0.7, 1.1, 0.9});
  for (std::size_t i = 0; i < sums.size(); ++i) {
    EXPECT_NEAR(v[static_cast<std::size_t>(shared[i])], v[static_cast<std::size_t>(sums[i])],
                1e-15);
  }
  for (std::size_t i = 0; i < products.size(); ++i) {
    EXPECT_NEAR(v[static_cast<std::size_t>(shared_products[i])],
                v[static_cast<std::size_t>(products[i])], 1e-15);
  }
}

// Every derivative case through the sharing pass: the same values.
TEST_F(IrDerivativeTest, SharingKeepsEveryValue) {
  ir::Graph g;
  ir::Lowering low(g, inputs());
  std::vector<int> roots;
  for (const ex& e : cases()) {
    const int r = low.lower(e);
    roots.push_back(r);
    for (int d : ir::gradient(g, r, {0, 1, 2})) roots.push_back(d);
  }
  const std::vector<int> shared = ir::share_partial_terms(g, roots);
  const std::vector<double> v = ir::evaluate(g, at);
  for (std::size_t i = 0; i < roots.size(); ++i) {
    const double expected = v[static_cast<std::size_t>(roots[i])];
    EXPECT_NEAR(v[static_cast<std::size_t>(shared[i])], expected, 1e-12 * (1 + std::abs(expected)));
  }
}

// The right-hand side -(C dq + dR/d dq + G) by differentiation of the Lagrangian (of
// 1/2 dq' M dq for the acrobot's equations of motion) against the symbolic Christoffel form, and
// grad, Lf, dq' Hess dq of lambda and pi against the symbolic ones, at seeded random states of real
// models.
class EmittedDerivativesTest : public ::testing::TestWithParam<const char*> {};

TEST_P(EmittedDerivativesTest, AgreeWithTheSymbolicRoute) {
  const testing::Derived d = testing::derive(GetParam());
  const Model& m = d.model;
  const int n = static_cast<int>(m.dof());
  const int params = static_cast<int>(m.parameters.size());
  std::vector<std::pair<ex, int>> inputs;
  for (const auto& p : m.parameters) inputs.emplace_back(p.symbol, static_cast<int>(inputs.size()));
  for (const auto& q : m.q) inputs.emplace_back(q, static_cast<int>(inputs.size()));
  for (const auto& dq : m.dq) inputs.emplace_back(dq, static_cast<int>(inputs.size()));
  const StateInputs state{params, params + n, params + 2 * n, n};
  ir::Graph g;
  ir::Lowering low(g, inputs);
  std::vector<int> ours, theirs;
  // Equations of motion without C (the acrobot): C dq from 1/2 dq' M dq.
  const std::vector<int> rhs = m.form == ModelForm::kLagrangian
                                   ? lagrangian_rhs(g, low, m, state)
                                   : equations_rhs(g, low, m, d.mechanics, state);
  for (int i = 0; i < n; ++i) {
    ex e = -d.mechanics.dissipation(i, 0) - d.mechanics.gravity(i, 0);
    for (int j = 0; j < n; ++j) e -= d.mechanics.coriolis(i, j) * m.dq[static_cast<std::size_t>(j)];
    ours.push_back(rhs[static_cast<std::size_t>(i)]);
    theirs.push_back(low.lower(e));
  }
  std::vector<const VirtualOutput*> outputs;
  for (const auto& l : d.control.lambda) outputs.push_back(&l);
  for (const auto& pi : d.control.pi) outputs.push_back(&pi);
  for (const VirtualOutput* o : outputs) {
    const OutputDerivatives od = output_derivatives(g, low.lower(o->value), state);
    for (int i = 0; i < n; ++i) {
      ours.push_back(od.gradient[static_cast<std::size_t>(i)]);
      theirs.push_back(low.lower(o->gradient(i, 0)));
    }
    ours.insert(ours.end(), {od.lie_f, od.velocity});
    theirs.insert(theirs.end(), {low.lower(o->lie_f), low.lower(o->velocity_term)});
  }
  testing::RandomStates rng(77);
  for (int k = 0; k < 5; ++k) {
    std::vector<double> values = m.parameter_values();
    const Eigen::VectorXd q = rng.configuration(m), dq = rng.vector(n, -1, 1);
    for (int i = 0; i < n; ++i) values.push_back(q[i]);
    for (int i = 0; i < n; ++i) values.push_back(dq[i]);
    const std::vector<double> v = ir::evaluate(g, values);
    for (std::size_t i = 0; i < ours.size(); ++i) {
      const double expected = v[static_cast<std::size_t>(theirs[i])];
      EXPECT_NEAR(v[static_cast<std::size_t>(ours[i])], expected, 1e-11 * (1 + std::abs(expected)))
          << GetParam() << " entry " << i << " state " << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, EmittedDerivativesTest,
                         ::testing::Values("models/five_bar.toml", "models/three_link_arm.toml",
                                           "models/puck_rotation_line.toml",
                                           "tests/models/spatial_arm.toml",
                                           "tests/models/acrobot.toml", "bench/models/chain6.toml"),
                         [](const ::testing::TestParamInfo<const char*>& param_info) {
                           std::string f = param_info.param;
                           f = f.substr(f.rfind('/') + 1);
                           return f.substr(0, f.size() - 5);
                         });

}  // namespace
}  // namespace pfgen
