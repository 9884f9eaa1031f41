// The emitted code of every model in models/ (generated/, compiled into this test):
// against the generator's own evaluation, against finite differences of itself, the
// closed loop it linearizes, and its behaviour on singular and non-finite inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "emitted_models.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Derived;
using testing::Emitted;
using testing::matrices_near;
using testing::RandomStates;

constexpr int kStates = 12;

Eigen::MatrixXd as_matrix(const std::vector<double>& v, long rows, long cols) {
  return Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(v.data(), rows, cols);
}

class GeneratedCodeTest : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    e_ = testing::emitted_models<double>()[static_cast<std::size_t>(GetParam())];
    d_ = testing::derive(e_.file);
    params_ = d_.model.parameter_values();
  }
  Eigen::VectorXd random_state(RandomStates& rng) {
    Eigen::VectorXd x(e_.states);
    x << rng.configuration(d_.model), rng.vector(e_.dof, -1, 1);
    return x;
  }
  // xi (and eta) as one vector (positions and velocities interleaved per output).
  Eigen::VectorXd coordinates(const Eigen::VectorXd& x) {
    std::vector<double> xi(static_cast<std::size_t>(e_.transversal)), eta(2);
    e_.transversal_coordinates(params_.data(), x.data(), xi.data());
    if (e_.tangential) e_.tangential_coordinates(params_.data(), x.data(), eta.data());
    Eigen::VectorXd c(e_.transversal + e_.tangential);
    for (int i = 0; i < e_.transversal; ++i) c[i] = xi[static_cast<std::size_t>(i)];
    for (int i = 0; i < e_.tangential; ++i)
      c[e_.transversal + i] = eta[static_cast<std::size_t>(i)];
    return c;
  }
  Eigen::VectorXd xdot(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    Eigen::VectorXd out(e_.states);
    EXPECT_EQ(e_.dynamics(params_.data(), x.data(), u.data(), out.data()), 0);
    return out;
  }
  // Second time derivative of every virtual output along dynamics(x, u): the difference
  // of its velocity entry along xdot (central differences).
  Eigen::VectorXd accelerations(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    // Truncation h^2 |d3/dt3| (the flexible modes reach 250 rad/s), rounding eps/h.
    const double h = 1e-7;
    const Eigen::VectorXd v = xdot(x, u);
    const Eigen::VectorXd c = (coordinates(x + h * v) - coordinates(x - h * v)) / (2 * h);
    Eigen::VectorXd a(c.size() / 2);
    for (long i = 0; i < a.size(); ++i) a[i] = c[2 * i + 1];
    return a;
  }
  Emitted<double> e_;
  Derived d_;
  std::vector<double> params_;
};

TEST_P(GeneratedCodeTest, MatchesTheGeneratorsEvaluation) {
  RandomStates rng(4242);
  SCOPED_TRACE(e_.file + ", seed 4242");
  const int n = e_.dof, m = e_.inputs, p = e_.outputs;
  EXPECT_EQ(static_cast<std::size_t>(e_.parameters), d_.model.parameters.size());
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd x = random_state(rng), u = rng.vector(m, -1, 1);
    const Eigen::VectorXd q = x.head(n), dq = x.tail(n);
    const Evaluation ev = d_.evaluator->evaluate(q, dq);
    std::vector<double> M(n * n), C(n * n), G(n), D(n), B(n * m), y(p), J(p * n);
    e_.mass_matrix(params_.data(), q.data(), M.data());
    e_.coriolis_matrix(params_.data(), q.data(), dq.data(), C.data());
    e_.gravity_vector(params_.data(), q.data(), G.data());
    e_.dissipation_vector(params_.data(), q.data(), dq.data(), D.data());
    e_.input_matrix(params_.data(), q.data(), B.data());
    e_.output(params_.data(), q.data(), y.data());
    e_.output_jacobian(params_.data(), q.data(), J.data());
    const double rel = 1e-12;
    EXPECT_TRUE(matrices_near(as_matrix(M, n, n), ev.M, rel, 1e-300)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(C, n, n), ev.C, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(G, n, 1), ev.G, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(D, n, 1), ev.dissipation, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(B, n, m), ev.B, rel, 1e-300)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(y, p, 1), ev.y, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(J, p, n), ev.dh, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(xdot(x, u), ev.f + ev.g * u, rel, 1e-13)) << k;
    const Eigen::VectorXd c = coordinates(x);
    EXPECT_TRUE(matrices_near(c.head(e_.transversal), ev.xi, rel, 1e-14)) << k;
    if (e_.tangential) {
      EXPECT_TRUE(matrices_near(c.tail(2), Eigen::VectorXd(ev.eta), rel, 1e-14)) << k;
    }
    const int rows = e_.decoupling_rows;
    std::vector<double> dm(rows * m), b(rows);
    ASSERT_EQ(e_.decoupling_matrix(params_.data(), x.data(), dm.data()), 0);
    ASSERT_EQ(e_.drift_terms(params_.data(), x.data(), b.data()), 0);
    Eigen::MatrixXd d_expected(rows, m);
    Eigen::VectorXd b_expected(rows);
    d_expected.topRows(p - 1) = ev.LgLf_lambda;
    b_expected.head(p - 1) = ev.Lf2_lambda;
    if (rows == p) {
      d_expected.row(p - 1) = ev.LgLf_pi;
      b_expected[p - 1] = ev.Lf2_pi;
    }
    EXPECT_TRUE(matrices_near(as_matrix(dm, rows, m), d_expected, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(b, rows, 1), b_expected, rel, 1e-13)) << k;
  }
}

TEST_P(GeneratedCodeTest, DecouplingAndDriftMatchDifferencesAlongDynamics) {
  RandomStates rng(77);
  SCOPED_TRACE(e_.file + ", seed 77");
  const int m = e_.inputs, rows = e_.decoupling_rows;
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd x = random_state(rng);
    std::vector<double> dm(rows * m), b(rows);
    ASSERT_EQ(e_.decoupling_matrix(params_.data(), x.data(), dm.data()), 0);
    ASSERT_EQ(e_.drift_terms(params_.data(), x.data(), b.data()), 0);
    const Eigen::VectorXd drift = accelerations(x, Eigen::VectorXd::Zero(m));
    EXPECT_TRUE(matrices_near(drift.head(rows), as_matrix(b, rows, 1), 1e-6, 1e-7)) << k;
    for (int j = 0; j < m; ++j) {
      const Eigen::VectorXd column = accelerations(x, Eigen::VectorXd::Unit(m, j)) - drift;
      EXPECT_TRUE(matrices_near(column.head(rows), as_matrix(dm, rows, m).col(j), 1e-6, 1e-7)) << k;
    }
  }
}

TEST_P(GeneratedCodeTest, FeedbackLinearizesAndKernelInputsDoNotDisturbIt) {
  RandomStates rng(8);
  SCOPED_TRACE(e_.file + ", seed 8");
  const int m = e_.inputs;
  for (auto [function, rows] : {std::pair{&e_.feedback, e_.feedback_rows},
                                std::pair{&e_.transversal_feedback, e_.outputs - 1}}) {
    if (rows > m) continue;  // m < p - 1: not feasible at all
    for (int k = 0; k < kStates / 2; ++k) {
      const Eigen::VectorXd x = random_state(rng), v = rng.vector(m, -2, 2);
      Eigen::VectorXd u(m);
      ASSERT_EQ((*function)(params_.data(), x.data(), v.data(), u.data()), 0) << k;
      const Eigen::VectorXd a = accelerations(x, u);
      EXPECT_TRUE(matrices_near(a.head(rows), v.head(rows), 1e-6, 1e-6)) << k;
      if (rows < m) {
        Eigen::VectorXd v2 = v;
        v2.tail(m - rows) += rng.vector(m - rows, -3, 3);
        Eigen::VectorXd u2(m);
        ASSERT_EQ((*function)(params_.data(), x.data(), v2.data(), u2.data()), 0);
        EXPECT_GT((u2 - u).norm(), 1e-6);  // the kernel inputs do move the system
        EXPECT_TRUE(matrices_near(accelerations(x, u2).head(rows), v.head(rows), 1e-6, 1e-6)) << k;
      }
    }
  }
}

TEST_P(GeneratedCodeTest, NonFiniteInputsGiveAStatusAndZeros) {
  const int m = e_.inputs, n = e_.states;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < e_.dof; ++i) x[i] = d_.model.seed[static_cast<std::size_t>(i)];
  for (double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
    Eigen::VectorXd xb = x;
    xb[n - 1] = bad;
    Eigen::VectorXd u = Eigen::VectorXd::Constant(m, 7.0), v = Eigen::VectorXd::Ones(m);
    EXPECT_EQ(e_.feedback(params_.data(), xb.data(), v.data(), u.data()), 1);
    EXPECT_TRUE(u.isZero(0.0));
    Eigen::VectorXd xdot = Eigen::VectorXd::Constant(n, 7.0);
    EXPECT_EQ(e_.dynamics(params_.data(), xb.data(), v.data(), xdot.data()), 1);
    EXPECT_TRUE(xdot.isZero(0.0));
    v[0] = bad;
    u.setConstant(7.0);
    EXPECT_EQ(e_.feedback(params_.data(), x.data(), v.data(), u.data()), 1);
    EXPECT_TRUE(u.isZero(0.0));
    std::vector<double> dm(e_.decoupling_rows * m, 7.0);
    EXPECT_EQ(e_.decoupling_matrix(params_.data(), xb.data(), dm.data()), 1);
    EXPECT_EQ(*std::max_element(dm.begin(), dm.end()), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Models, GeneratedCodeTest, ::testing::Range(0, 8),
    [](const ::testing::TestParamInfo<int>& param_info) {
      std::string f =
          testing::emitted_models<double>()[static_cast<std::size_t>(param_info.param)].file;
      return f.substr(7, f.size() - 12);
    });

TEST(GeneratedCodeSafetyTest, StretchedFiveBarIsRankDeficientAndSafe) {
  // q1 - q2 = 0: the parallelogram collapses, det(dh g_v) = 0 (4.12).
  const Emitted<double> e = testing::emitted_models<double>()[0];
  ASSERT_EQ(e.file, "models/five_bar.toml");
  Derived d = testing::derive(e.file);
  const std::vector<double> params = d.model.parameter_values();
  const double x[4] = {0.7, 0.7, 0.1, -0.2};
  const double v[2] = {1.0, 2.0};
  double u[2] = {5.0, 5.0};
  EXPECT_EQ(e.feedback(params.data(), x, v, u), 3);  // rank_deficient
  EXPECT_EQ(u[0], 0.0);
  EXPECT_EQ(u[1], 0.0);
  // The transversal rows alone still have rank 1 there (the end-point is not at the
  // circle's centre), so the fallback works.
  EXPECT_EQ(e.transversal_feedback(params.data(), x, v, u), 0);
  EXPECT_TRUE(std::isfinite(u[0]) && std::isfinite(u[1]));
}

TEST(GeneratedCodeSafetyTest, ProjectionCentreIsSafe) {
  // At q = (pi/2, pi) the five-bar's end-point is at the circle's centre: grad(lambda) = 0
  // and atan2 is singular there. Whatever the status, nothing may be NaN.
  const Emitted<double> e = testing::emitted_models<double>()[0];
  Derived d = testing::derive(e.file);
  const std::vector<double> params = d.model.parameter_values();
  const double x[4] = {M_PI / 2, M_PI, 0.0, 0.0};
  const double v[2] = {1.0, 2.0};
  double u[2] = {5.0, 5.0};
  const int status = e.feedback(params.data(), x, v, u);
  EXPECT_NE(status, 0);
  EXPECT_TRUE(std::isfinite(u[0]) && std::isfinite(u[1]));
  EXPECT_EQ(u[0], 0.0);
}

TEST(GeneratedCodeSafetyTest, ParamsCarryTheModelDefaults) {
  for (const auto& e : testing::emitted_models<double>()) {
    SCOPED_TRACE(e.file);
    Derived d = testing::derive(e.file);
    ASSERT_EQ(e.parameter_names.size(), d.model.parameters.size());
    for (std::size_t i = 0; i < e.parameter_names.size(); ++i) {
      EXPECT_EQ(e.parameter_names[i], d.model.parameters[i].name);
      EXPECT_EQ(e.parameter_defaults[i], d.model.parameters[i].value);
    }
  }
}

}  // namespace
}  // namespace pfgen
