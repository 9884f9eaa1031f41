// The runtime's numerics: integrators against closed-form solutions (measured order of
// convergence), the Riccati solver against closed-form LQR gains, the control laws.
#include <gtest/gtest.h>

#include <cmath>

#include "pfgen/runtime/control_laws.hpp"
#include "pfgen/runtime/integrators.hpp"
#include "pfgen/runtime/lqr.hpp"

namespace pfgen::runtime {
namespace {

// x' = A x with A = [[0, 1], [-w^2, -c]] plus a nonlinear, time-dependent scalar
// y' = -y^2 + cos t ... kept simple: y' = y cos t, y(t) = exp(sin t).
void rhs(double t, const double* x, double* dx) {
  dx[0] = x[1];
  dx[1] = -4.0 * x[0];
  dx[2] = x[2] * std::cos(t);
}

double error_at(Integrator which, double h) {
  std::array<double, 3> x{1.0, 0.0, 1.0};
  const double t_end = 2.0;
  const int steps = static_cast<int>(std::lround(t_end / h));
  for (int k = 0; k < steps; ++k) integrator_step<3>(which, rhs, k * h, h, x);
  const double e0 = x[0] - std::cos(2.0 * t_end), e2 = x[2] - std::exp(std::sin(t_end));
  return std::sqrt(e0 * e0 + e2 * e2);
}

TEST(IntegratorTest, Rk4ConvergesWithOrder4) {
  const double e1 = error_at(Integrator::kRk4, 0.02), e2 = error_at(Integrator::kRk4, 0.01);
  const double order = std::log2(e1 / e2);
  EXPECT_NEAR(order, 4.0, 0.15) << e1 << " " << e2;
  EXPECT_LT(e2, 1e-7);
}

TEST(IntegratorTest, DormandPrinceConvergesWithOrder5) {
  const double e1 = error_at(Integrator::kDormandPrince, 0.04),
               e2 = error_at(Integrator::kDormandPrince, 0.02);
  const double order = std::log2(e1 / e2);
  EXPECT_NEAR(order, 5.0, 0.25) << e1 << " " << e2;
  EXPECT_LT(e2, 1e-8);
}

// A is Hurwitz (every eigenvalue in the open left half-plane) iff the Lyapunov equation
// A'P + PA = -I has a positive definite solution. Solved as (I (x) A' + A' (x) I) vec(P) =
// -vec(I) with the LU and Cholesky that lqr.hpp already compiles: Eigen's EigenSolver would be
// this test's largest compile cost.
bool hurwitz(const Eigen::MatrixXd& a) {
  const long n = a.rows();
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n * n, n * n);
  for (long i = 0; i < n; ++i) {
    for (long j = 0; j < n; ++j) {
      if (i == j) k.block(i * n, j * n, n, n) += a.transpose();
      k.block(i * n, j * n, n, n).diagonal().array() += a(j, i);
    }
  }
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd vec_p =
      k.partialPivLu().solve(-Eigen::Map<const Eigen::VectorXd>(identity.data(), n * n));
  const Eigen::MatrixXd p = Eigen::Map<const Eigen::MatrixXd>(vec_p.data(), n, n);
  const Eigen::MatrixXd residual = a.transpose() * p + p * a + identity;
  return residual.norm() < 1e-9 * (1.0 + p.norm()) &&
         Eigen::LLT<Eigen::MatrixXd>(0.5 * (p + p.transpose())).info() == Eigen::Success;
}

TEST(LqrTest, LyapunovStabilityTestAgreesWithKnownSpectra) {
  Eigen::MatrixXd a(2, 2);
  a << 0, 1, -2, -3;  // eigenvalues -1, -2
  EXPECT_TRUE(hurwitz(a));
  a << 0, 1, 2, -1;  // eigenvalues 1, -2
  EXPECT_FALSE(hurwitz(a));
  a << 0.1, 5, -5, 0.1;  // 0.1 +- 5i
  EXPECT_FALSE(hurwitz(a));
  a << -0.1, 5, -5, -0.1;  // -0.1 +- 5i
  EXPECT_TRUE(hurwitz(a));
}

TEST(LqrTest, DoubleIntegratorMatchesTheClosedForm) {
  // e'' = v, cost q1 e^2 + q2 e'^2 + r v^2: K = [sqrt(q1/r), sqrt(q2/r + 2 sqrt(q1/r))].
  for (auto [q1, q2, r] :
       {std::tuple{1.0, 1.0, 1.0}, std::tuple{100.0, 2.0, 0.5}, std::tuple{1e4, 10.0, 1.0}}) {
    const PidFromLqr k = pd_lqr(q1, q2, r);
    EXPECT_NEAR(k.kp, std::sqrt(q1 / r), 1e-9 * std::sqrt(q1 / r));
    EXPECT_NEAR(k.kd, std::sqrt(q2 / r + 2 * std::sqrt(q1 / r)), 1e-9 * k.kd);
  }
}

TEST(LqrTest, RiccatiResidualVanishesForACoupledSystem) {
  Eigen::MatrixXd a(3, 3), b(3, 2), q = Eigen::Vector3d(2, 1, 3).asDiagonal(), r(2, 2);
  a << 0, 1, 0, -2, 0.5, 1, 1, 0, -1;
  b << 0, 1, 1, 0, 0.5, 2;
  r << 1, 0.2, 0.2, 2;
  const Eigen::MatrixXd p = solve_care(a, b, q, r);
  const Eigen::MatrixXd residual =
      a.transpose() * p + p * a - p * b * r.inverse() * b.transpose() * p + q;
  EXPECT_LT(residual.norm(), 1e-9 * p.norm());
  const Eigen::MatrixXd closed = a - b * lqr_gain(a, b, q, r);
  EXPECT_TRUE(hurwitz(closed));
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(p).info(), Eigen::Success);  // P positive definite
}

TEST(LqrTest, PidWeightsGiveAStableTripleChain) {
  const PidFromLqr g = pid_lqr(1e6, 1e2, 1e8, 1.0);
  Eigen::MatrixXd closed(3, 3);
  closed << 0, 1, 0, -g.kp, -g.kd, -g.ki, 1, 0, 0;
  // Every eigenvalue's real part below -1: closed + I is Hurwitz.
  EXPECT_TRUE(hurwitz(closed + Eigen::MatrixXd::Identity(3, 3)));
  EXPECT_FALSE(hurwitz(closed + 1e3 * Eigen::MatrixXd::Identity(3, 3)));
}

TEST(ControlLawTest, PiecewiseReferenceAndWrappedPositionError) {
  const PiecewiseConstant ref({{0.0, 1.0}, {3.0, -1.0}});
  EXPECT_EQ(ref(0.0), 1.0);
  EXPECT_EQ(ref(2.999), 1.0);
  EXPECT_EQ(ref(3.0), -1.0);
  TangentialLaw law;
  law.mode = TangentialMode::kPosition;
  law.k_position = 2.0;
  law.k_speed = 3.0;
  law.reference = PiecewiseConstant({{0.0, 3.0}});
  law.period = 2 * M_PI;
  const double eta[2] = {-3.0, 0.5};  // 6 rad behind the reference = 0.283 ahead, wrapped
  EXPECT_NEAR(law.position_error(eta[0], 0.0), -6.0 + 2 * M_PI, 1e-12);
  EXPECT_NEAR(law.output(eta, 0.0), -2.0 * (-6.0 + 2 * M_PI) - 3.0 * 0.5, 1e-12);
  law.mode = TangentialMode::kSpeed;
  law.reference = PiecewiseConstant({{0.0, 1.5}});
  EXPECT_NEAR(law.output(eta, 1.0), -3.0 * (0.5 - 1.5), 1e-12);
  EXPECT_NEAR(law.error(eta, 1.0), 1.0, 1e-12);
}

TEST(ControlLawTest, PidWithAntiWindup) {
  PidGains g{10.0, 2.0, 1.0, 0.5};
  // Within rounding: the clang sanitize build rounds this differently from g++ -O3.
  EXPECT_NEAR(pid_output(g, 0.1, -0.2, 0.3), -10.0 * 0.1 + 2.0 * 0.2 - 0.3, 1e-15);
  EXPECT_EQ(integral_rate(g, 0.1, 0.2), 0.1);
  EXPECT_EQ(integral_rate(g, 0.1, 0.5), 0.0);    // at the clamp, growing: stop
  EXPECT_EQ(integral_rate(g, -0.1, 0.5), -0.1);  // at the clamp, shrinking: fine
}

}  // namespace
}  // namespace pfgen::runtime
