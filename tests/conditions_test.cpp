// Known answers of the conditions from the thesis: the five-bar determinant (4.12),
// (5.20) for the flexible five-bar (with the sign of errata 2), Examples 3.3.2, 3.3.3 and
// 3.3.5, and the along-path search finding failures between samples.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "pfgen/analysis/check.hpp"
#include "pfgen/mechanics/model_validation.hpp"
#include "pfgen/model/model_loader.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Derived;
using testing::RandomStates;

double det_dh_gv(const Derived& d, const Eigen::VectorXd& q) {
  const Evaluation e = d.evaluator->evaluate(q, Eigen::VectorXd::Zero(q.size()));
  const long n = q.size();
  return (e.dh * e.g.bottomRows(n)).determinant();
}

TEST(ConditionsTest, FiveBarDeterminantSymbolicAndAtRandomStates) {
  Derived d = testing::derive("models/five_bar.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  ASSERT_TRUE(c326.expression.has_value());
  EXPECT_EQ(*c326.expression, "l1*l4*sin(q1-q2)/(M11*M22)");
  EXPECT_EQ(c326.form, "det(dh*g_v)");
  EXPECT_TRUE(c315.sufficient_only);
  RandomStates rng(3);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = rng.vector(2, -M_PI, M_PI);
    const double expected = 0.3 * 0.593 * std::sin(q[0] - q[1]) / (0.32 * 0.05);  // (4.12)
    EXPECT_NEAR(det_dh_gv(d, q), expected, 1e-13 * std::abs(expected) + 1e-14);
  }
}

// The value of a printed condition at configuration q (parameters at their defaults).
double printed_value(const Model& model, const std::string& text, const Eigen::VectorXd& q) {
  EXPECT_EQ(text.find("*-"), std::string::npos);  // GiNaC's parser misreads a*-b+c
  GiNaC::symtab names;
  GiNaC::exmap values;
  for (const auto& p : model.parameters) {
    names[p.name] = p.symbol;
    values[p.symbol] = p.value;
  }
  for (std::size_t i = 0; i < model.dof(); ++i) {
    names[model.q[i].get_name()] = model.q[i];
    values[model.q[i]] = q[static_cast<long>(i)];
  }
  GiNaC::parser reader(names);
  reader.strict = true;
  const GiNaC::ex v = GiNaC::evalf(reader(text).subs(values));
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

// Issue 20.7: the three-link arm's M is dense (3 x 3). g_v = adj(M) B / det(M) and the
// Cauchy–Binet sum give det((dh g_v)(dh g_v)') symbolically within the default budget, equal
// to the numeric Gram determinant at random configurations; (3.15) is decided through (3.26)
// (Remark 3.3.1), and its form says so (issue 20.8).
TEST(ConditionsTest, TheRedundantArmsDenseMassMatrixGetsASymbolicCondition) {
  Derived d = testing::derive("models/three_link_arm.toml");
  ASSERT_EQ(d.model.inputs(), 3u);
  ASSERT_EQ(d.model.outputs(), 2u);
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  ASSERT_TRUE(c326.expression.has_value()) << c326.note;
  EXPECT_EQ(c326.form, "det((dh*g_v)*(dh*g_v)')");
  EXPECT_EQ(c315.form, "det((dh*g_v)*(dh*g_v)')");
  EXPECT_EQ(c315.expression, c326.expression);
  EXPECT_TRUE(c315.sufficient_only);
  // det(M) = l1^2 l2^2 l3^2 m3 (m1 m2 + m1 m3 sin(q3)^2 + m2 (m2 + m3) sin(q2)^2), in its
  // smallest form: every sin^2 + cos^2 of the expanded adjugate has gone.
  EXPECT_NE(c326.expression->find("(m1*m2+m1*m3*sin(q3)^2+m2*m3*sin(q2)^2+m2^2*sin(q2)^2)^2"),
            std::string::npos)
      << *c326.expression;
  EXPECT_LT(c326.expression->size(), 600u) << *c326.expression;
  RandomStates rng(7);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = rng.vector(3, -M_PI, M_PI);
    const Evaluation e = d.evaluator->evaluate(q, Eigen::VectorXd::Zero(3));
    const Eigen::MatrixXd a = e.dh * e.g.bottomRows(3);
    const double expected = (a * a.transpose()).determinant();
    EXPECT_NEAR(printed_value(d.model, *c326.expression, q), expected, 1e-9 * std::abs(expected))
        << q.transpose();
  }
  // m = p - 1: the kappa form, and (3.15) is not only sufficient.
  Derived one = testing::derive("models/puck_one_force_circle.toml");
  const auto [o315, o326] = symbolic_conditions(one.model, one.mechanics, one.control);
  EXPECT_EQ(o315.form, "det([dh*g_v | kappa])");
  EXPECT_FALSE(o315.sufficient_only);
  EXPECT_FALSE(o326.applies);
}

// m = p - 1 with a dense 3 x 3 M: the three-link arm driven at its shoulder only. The
// printed det([dh g_v | kappa]) equals the numeric one (it once carried an extra det(M)).
TEST(ConditionsTest, TheKappaFormOfADenseMassMatrixIsTheDeterminantItNames) {
  std::string text = testing::read_file(testing::source_path("models/three_link_arm.toml"));
  const std::string inputs = "u = [\"tau1\", \"tau2\", \"tau3\"]";
  ASSERT_NE(text.find(inputs), std::string::npos);
  text.replace(text.find(inputs), inputs.size(),
               "u = [\"tau1\"]\nforces = [\"tau1\", \"0\", \"0\"]");
  const std::string file = ::testing::TempDir() + "pfgen_three_link_one_input.toml";
  testing::write_file(file, text);
  Derived d;
  d.model = load_valid_model(file);
  std::filesystem::remove(file);
  d.mechanics = derive_mechanics(d.model);
  d.control = derive_control(d.model);
  d.evaluator = std::make_unique<Evaluator>(d.model, d.mechanics, d.control);
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  ASSERT_TRUE(c315.expression.has_value()) << c315.note;
  EXPECT_EQ(c315.form, "det([dh*g_v | kappa])");
  RandomStates rng(9);
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = rng.vector(3, -M_PI, M_PI);
    const Evaluation e = d.evaluator->evaluate(q, Eigen::VectorXd::Zero(3));
    const Eigen::MatrixXd s = d.evaluator->constraint_jacobian(e.y);
    Eigen::Matrix2d full;
    full << (e.dh * e.g.bottomRows(3)), Eigen::Vector2d(-s(0, 1), s(0, 0));  // kappa
    const double expected = full.determinant();
    EXPECT_NEAR(printed_value(d.model, *c315.expression, q), expected, 1e-9 * std::abs(expected))
        << q.transpose();
  }
}

TEST(ConditionsTest, DisplayedDeterminantsUseSinSquaredPlusCosSquared) {
  // The two-link arm: det(M) = l1^2 l2^2 m2 (m1 + m2 sin(q2)^2), not five products of sines
  // and cosines of q1 and q1 + q2.
  Derived d = testing::derive("tests/models/two_link_ellipse.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  ASSERT_TRUE(c326.expression.has_value());
  EXPECT_EQ(*c326.expression, "sin(q2)/((m1+m2*sin(q2)^2)*l1*l2*m2)");
  // The spatial arm (3 x 3 M, m = p = 3).
  Derived s = testing::derive("tests/models/spatial_arm.toml");
  const auto [s315, s326] = symbolic_conditions(s.model, s.mechanics, s.control);
  ASSERT_TRUE(s326.expression.has_value());
  EXPECT_NE(s326.expression->find("(m2+m3*sin(q3)^2)"), std::string::npos) << *s326.expression;
  RandomStates rng(8);
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q2 = rng.vector(2, -M_PI, M_PI);
    EXPECT_NEAR(printed_value(d.model, *c326.expression, q2), det_dh_gv(d, q2),
                1e-10 * std::abs(det_dh_gv(d, q2)));
    const Eigen::VectorXd q3 = rng.vector(3, -M_PI, M_PI);
    EXPECT_NEAR(printed_value(s.model, *s326.expression, q3), det_dh_gv(s, q3),
                1e-10 * std::abs(det_dh_gv(s, q3)));
  }
}

TEST(ConditionsTest, ALargerDenseMassMatrixSaysWhyThereIsNoSymbolicForm) {
  Derived d = testing::derive("tests/models/chain4_equations.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  EXPECT_FALSE(c326.expression.has_value());
  EXPECT_EQ(c326.note,
            "M is dense and has more than 3 rows: no symbolic form of g_v = M^-1 B is attempted; "
            "checked numerically only");
}

TEST(ConditionsTest, SymbolicFormIsTheSameInSeparateRuns) {
  // GiNaC's term order follows memory addresses; the canonical printer must not.
  std::string first;
  for (int run = 0; run < 3; ++run) {
    std::string out, err;
    ASSERT_EQ(testing::run_pfgen({"check", "models/flexible_five_bar.toml", "--json"}, out, err),
              0);
    if (run == 0) first = out;
    EXPECT_EQ(out, first);
  }
}

TEST(ConditionsTest, FlexibleFiveBarDeterminantIsMinus5_20) {
  Derived d = testing::derive("models/flexible_five_bar.toml");
  const Model& m = d.model;
  auto param = [&](const std::string& name) {
    for (const auto& p : m.parameters) {
      if (p.name == name) return p.value;
    }
    return std::nan("");
  };
  const double M11 = param("M11"), M22 = param("M22"), I0 = param("I0"), l1 = param("l1"),
               l = param("l"), rho = param("rho");
  const double Phi[3] = {param("Phi4"), param("Phi5"), param("Phi6")};
  const double Phia[3] = {param("Phi4a"), param("Phi5a"), param("Phi6a")};
  const double phil[3] = {param("phi4l"), param("phi5l"), param("phi6l")};
  RandomStates rng(17);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = rng.vector(6, -1.5, 1.5);
    const double c1 = std::cos(q[0]), c2 = std::cos(q[1]);
    double sum_psi2 = 0, sum_psi_phi = 0;
    for (int j = 0; j < 3; ++j) {
      const double psi = l1 * Phi[j] * c1 - Phia[j] * c2;
      sum_psi2 += psi * psi;
      sum_psi_phi += psi * phil[j];
    }
    const double mprime = M11 * c1 * c1 + M22 * c2 * c2 + I0 - rho * rho * sum_psi2;
    const double printed = l * l1 / (M11 * M22 * mprime) * std::sin(q[0] - q[1]) *
                           (l1 * c1 - l * c2 - rho * sum_psi_phi);  // (5.20)
    EXPECT_NEAR(det_dh_gv(d, q), -printed, 1e-12 * (1 + std::abs(printed))) << "state " << k;
  }
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  ASSERT_TRUE(c326.expression.has_value());
  EXPECT_NE(c326.expression->find("sin(q1-q2)"), std::string::npos) << *c326.expression;
}

TEST(ConditionsTest, Example3_3_2FailsExactlyAtTheTwoPoles) {
  Derived d = testing::derive("models/puck_one_force_circle.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  EXPECT_EQ(c315.expression.value_or(""), "2*x1/M");
  EXPECT_FALSE(c326.applies);
  const AlongPathResult a = check_along_path(d.model, *d.evaluator);
  EXPECT_FALSE(a.transversal_ok);
  EXPECT_FALSE(a.tangential_ok);
  EXPECT_TRUE(a.ik_failures.empty());
  ASSERT_EQ(a.failures.size(), 2u);
  EXPECT_NEAR(a.failures[0].theta, M_PI / 2, 1e-12);
  EXPECT_NEAR(a.failures[1].theta, 3 * M_PI / 2, 1e-12);
  EXPECT_NEAR(a.failures[0].y[0], 0.0, 1e-12);
  EXPECT_NEAR(a.failures[0].y[1], 1.0, 1e-12);
  EXPECT_NEAR(a.failures[1].y[1], -1.0, 1e-12);
  EXPECT_EQ(a.failures[0].condition, "3.15");
  EXPECT_EQ(a.failures[0].sample, 64);
  EXPECT_EQ(a.failures[1].sample, 192);
  EXPECT_LT(a.min_margin_3_15, 1e-12);
}

TEST(ConditionsTest, FailuresBetweenSamplesAreLocatedByBisection) {
  // 7 samples of the unit circle miss both poles of Example 3.3.2.
  std::string text = testing::read_file(testing::source_path("models/puck_one_force_circle.toml"));
  text.replace(text.find("samples = 256"), 13, "samples = 7");
  const Model model = load_model_from_string(text, "seven.toml");
  const Mechanics mech = derive_mechanics(model);
  const ControlQuantities control = derive_control(model);
  const Evaluator ev(model, mech, control);
  const AlongPathResult a = check_along_path(model, ev);
  ASSERT_EQ(a.failures.size(), 2u);
  EXPECT_NEAR(a.failures[0].theta, M_PI / 2, 1e-9);
  EXPECT_NEAR(a.failures[1].theta, 3 * M_PI / 2, 1e-9);
  EXPECT_EQ(a.failures[0].sample, -1);  // located between samples
  EXPECT_LT(a.min_margin_3_15, 1e-8);
}

// m = p = 2: the first input pushes radially, the second tangentially with gain x1. On the
// unit circle det(dh g) = x1/M^2 changes sign at the poles, which 7 samples miss, while
// (3.15) holds everywhere through the radial input. This exercises the (3.26) branch of the
// bisection, which once dereferenced an empty optional.
constexpr const char* kSecondForceThroughX1 = R"toml(name = "second_force_through_x1"
[parameters]
M = 2.0
[coordinates]
q = ["x1", "x2"]
dq = ["v1", "v2"]
[lagrangian]
kinetic = "1/2*M*(v1^2 + v2^2)"
[inputs]
u = ["tau1", "tau2"]
forces = ["x1*tau1 - x1*x2*tau2", "x2*tau1 + x1^2*tau2"]
[output]
y = ["x1", "x2"]
[path]
constraint = ["y1^2 + y2^2 - 1"]
curve = ["cos(theta)", "sin(theta)"]
interval = [0, "2*Pi"]
closed = true
[check]
seed = [1.0, 0.0]
samples = 7
)toml";

TEST(ConditionsTest, TangentialFailuresBetweenSamplesAreLocatedByBisection) {
  const Model model = load_model_from_string(kSecondForceThroughX1, "second_force.toml");
  const Mechanics mech = derive_mechanics(model);
  const ControlQuantities control = derive_control(model);
  const Evaluator ev(model, mech, control);
  const AlongPathResult a = check_along_path(model, ev);
  EXPECT_TRUE(a.transversal_ok);
  EXPECT_FALSE(a.tangential_ok);
  EXPECT_TRUE(a.ik_failures.empty());
  ASSERT_EQ(a.failures.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(a.failures[k].condition, "3.26");
    EXPECT_EQ(a.failures[k].sample, -1);  // located between samples
    EXPECT_NEAR(a.failures[k].y[0], 0.0, 1e-9);
    EXPECT_NEAR(std::abs(a.failures[k].y[1]), 1.0, 1e-9);
  }
  EXPECT_NEAR(a.failures[0].theta, M_PI / 2, 1e-9);
  EXPECT_NEAR(a.failures[1].theta, 3 * M_PI / 2, 1e-9);
  ASSERT_TRUE(a.min_margin_3_26.has_value());
  EXPECT_LT(*a.min_margin_3_26, 1e-8);
  // In the (radial, tangent) frame [dh g | kappa] = [[1/M, 0, 0], [0, x1/M, 1]]: its
  // singular values are 1/M and sqrt(1 + x1^2/M^2), so the (3.15) margin is 1/M everywhere.
  EXPECT_NEAR(a.min_margin_3_15, 0.5, 1e-9);
}

TEST(ConditionsTest, AnIrregularPointBetweenSamplesEndsTheTangentialBisection) {
  // s = y2^3 - y1^3 vanishes on the diagonal, but its gradient also vanishes at the origin,
  // where det(dh g) = x1/M^2 changes sign. The bisection of (3.26) between the samples -1/3
  // and 1/3 closes in on the origin, where the path is not a regular level set and
  // point_margins has no (3.26) margin to give.
  std::string text = kSecondForceThroughX1;
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace(R"x(forces = ["x1*tau1 - x1*x2*tau2", "x2*tau1 + x1^2*tau2"])x",
          R"x(forces = ["tau1", "x1*tau2"])x");
  replace(R"x(constraint = ["y1^2 + y2^2 - 1"])x", R"x(constraint = ["y2^3 - y1^3"])x");
  replace(R"x(curve = ["cos(theta)", "sin(theta)"])x", R"x(curve = ["theta", "theta"])x");
  replace(R"x(interval = [0, "2*Pi"])x", "interval = [-1, 1]");
  replace("closed = true", "closed = false");
  replace("seed = [1.0, 0.0]", "seed = [-1.0, -1.0]");
  replace("samples = 7", "samples = 4");
  const Model model = load_model_from_string(text, "irregular.toml");
  const Mechanics mech = derive_mechanics(model);
  const ControlQuantities control = derive_control(model);
  const Evaluator ev(model, mech, control);
  const AlongPathResult a = check_along_path(model, ev);
  EXPECT_FALSE(a.transversal_ok);
  ASSERT_EQ(a.failures.size(), 1u);
  EXPECT_EQ(a.failures[0].condition, "path_regularity");
  EXPECT_EQ(a.failures[0].sample, -1);
  EXPECT_NEAR(a.failures[0].theta, 0.0, 1e-6);
  EXPECT_NEAR(a.failures[0].y.norm(), 0.0, 1e-6);
}

TEST(ConditionsTest, ASquaredConstraintIsNotARegularLevelSet) {
  // s = (y1^2 + y2^2 - 1)^2 has the unit circle as its zero set, but grad s = 0 there: lambda
  // carries no transversal information, and each sample must say so, although grad s is
  // only rounded to zero (about 1e-16), not zero.
  std::string text = testing::read_file(testing::source_path("models/puck_circle.toml"));
  const std::string circle = R"x(constraint = ["y1^2 + y2^2 - 1"])x";
  text.replace(text.find(circle), circle.size(), R"x(constraint = ["(y1^2 + y2^2 - 1)^2"])x");
  const Model model = load_model_from_string(text, "squared.toml");
  const Mechanics mech = derive_mechanics(model);
  const ControlQuantities control = derive_control(model);
  const Evaluator ev(model, mech, control);
  const AlongPathResult a = check_along_path(model, ev);
  EXPECT_FALSE(a.transversal_ok);
  ASSERT_EQ(static_cast<int>(a.failures.size()), a.samples);
  for (const PathFailure& f : a.failures) EXPECT_EQ(f.condition, "path_regularity");
}

TEST(ConditionsTest, Example3_3_3HoldsAlongTheWholeLine) {
  Derived d = testing::derive("models/puck_one_force_line.toml");
  const AlongPathResult a = check_along_path(d.model, *d.evaluator);
  EXPECT_TRUE(a.transversal_ok);
  EXPECT_TRUE(a.failures.empty());
  EXPECT_EQ(a.samples, 101);
  // [dh g_v | kappa] = [[1/M, 1], [0, 1]]/normalized: smallest singular value of
  // [[1, 1/sqrt2], [0, 1/sqrt2]] is 0.5411961...
  EXPECT_NEAR(a.min_margin_3_15, 0.54119610014619701, 1e-12);
}

TEST(ConditionsTest, Example3_3_5HasRankOneAndNoTangentialLinearization) {
  Derived d = testing::derive("models/puck_rotation_line.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  EXPECT_TRUE(c326.identically_zero);
  EXPECT_FALSE(c315.expression.has_value());
  const AlongPathResult a = check_along_path(d.model, *d.evaluator);
  EXPECT_TRUE(a.transversal_ok);
  EXPECT_FALSE(a.tangential_ok);
  ASSERT_TRUE(a.min_margin_3_26.has_value());
  EXPECT_EQ(*a.min_margin_3_26, 0.0);
  EXPECT_EQ(a.failures.size(), 101u);
  const Evaluation e =
      d.evaluator->evaluate(Eigen::Vector3d(0.3, 0.3, 1.0), Eigen::Vector3d(0.1, 0.2, 0.3));
  Eigen::FullPivLU<Eigen::MatrixXd> lu(e.dh * e.g.bottomRows(3));
  EXPECT_EQ(lu.rank(), 1);
}

TEST(ConditionsTest, ThesisSystemsHoldAlongTheirPaths) {
  for (const char* file : {"models/five_bar.toml", "models/flexible_five_bar.toml",
                           "models/puck_circle.toml", "models/three_link_arm.toml"}) {
    SCOPED_TRACE(file);
    Derived d = testing::derive(file);
    const AlongPathResult a = check_along_path(d.model, *d.evaluator);
    EXPECT_TRUE(a.transversal_ok);
    EXPECT_TRUE(a.tangential_ok);
    EXPECT_TRUE(a.ik_failures.empty());
    EXPECT_LT(a.max_constraint_residual, 1e-12);
    EXPECT_GT(a.min_margin_3_15, 0.1);
  }
}

}  // namespace
}  // namespace pfgen
