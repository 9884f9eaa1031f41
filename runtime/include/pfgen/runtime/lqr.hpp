// Continuous algebraic Riccati equation A'P + PA - PBR^-1B'P + Q = 0 and the LQR gain,
// for choosing the gains of the transversal and tangential laws as in section 4.3.3.
// Solved with the matrix sign function of the Hamiltonian (Newton iteration with
// determinant scaling), which needs no initial stabilizing gain.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace pfgen::runtime {

inline Eigen::MatrixXd solve_care(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                  const Eigen::MatrixXd& q, const Eigen::MatrixXd& r) {
  const long n = a.rows();
  Eigen::MatrixXd h(2 * n, 2 * n);
  h << a, -b * r.ldlt().solve(b.transpose()), -q, -a.transpose();
  Eigen::MatrixXd w = h;
  for (int it = 0; it < 100; ++it) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(w);
    const double det = std::abs(lu.determinant());
    const double c = std::pow(det, -1.0 / static_cast<double>(2 * n));
    const Eigen::MatrixXd next = 0.5 * (c * w + lu.inverse() / c);
    const double change = (next - w).norm();
    w = next;
    if (change <= 1e-13 * w.norm()) break;
  }
  // The stable subspace is spanned by [I; P]: (W + I)[I; P] = 0.
  Eigen::MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << w.topRightCorner(n, n), w.bottomRightCorner(n, n) + Eigen::MatrixXd::Identity(n, n);
  rhs << -(w.topLeftCorner(n, n) + Eigen::MatrixXd::Identity(n, n)), -w.bottomLeftCorner(n, n);
  const Eigen::MatrixXd p = lhs.colPivHouseholderQr().solve(rhs);
  if (!p.allFinite()) throw std::runtime_error("solve_care: no stabilizing solution");
  return 0.5 * (p + p.transpose());
}

// K = R^-1 B' P, so that v = -K x minimizes the integral of x'Qx + v'Rv.
inline Eigen::MatrixXd lqr_gain(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                const Eigen::MatrixXd& q, const Eigen::MatrixXd& r) {
  return r.ldlt().solve(b.transpose() * solve_care(a, b, q, r));
}

// Gains (kp, kd, ki) of v = -kp e - kd e' - ki z, z' = e, for the double integrator
// e'' = v, from weights on (e, e', z) and on v: the transversal law (4.16).
struct PidFromLqr {
  double kp, kd, ki;
};
inline PidFromLqr pid_lqr(double q_position, double q_velocity, double q_integral, double r) {
  Eigen::Matrix3d a;
  a << 0, 1, 0, 0, 0, 0, 1, 0, 0;  // state (e, e', z)
  Eigen::Vector3d b(0, 1, 0);
  const Eigen::MatrixXd k =
      lqr_gain(a, b, Eigen::Vector3d(q_position, q_velocity, q_integral).asDiagonal(),
               Eigen::MatrixXd::Constant(1, 1, r));
  return PidFromLqr{k(0, 0), k(0, 1), k(0, 2)};
}

// Gains (kp, kd) of v = -kp e - kd e' for e'' = v (the tangential law (4.17)).
inline PidFromLqr pd_lqr(double q_position, double q_velocity, double r) {
  Eigen::Matrix2d a;
  a << 0, 1, 0, 0;
  Eigen::Vector2d b(0, 1);
  const Eigen::MatrixXd k = lqr_gain(a, b, Eigen::Vector2d(q_position, q_velocity).asDiagonal(),
                                     Eigen::MatrixXd::Constant(1, 1, r));
  return PidFromLqr{k(0, 0), k(0, 1), 0.0};
}

}  // namespace pfgen::runtime
