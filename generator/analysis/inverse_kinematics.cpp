#include "pfgen/analysis/inverse_kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace pfgen {

std::vector<int> free_coordinates(std::size_t dof, const std::vector<int>& held) {
  std::vector<int> free;
  for (int i = 0; i < static_cast<int>(dof); ++i) {
    if (std::find(held.begin(), held.end(), i) == held.end()) free.push_back(i);
  }
  return free;
}

namespace {
constexpr int kMaxIterations = 200;
constexpr double kTolerance = 1e-12;  // relative to 1 + |target|
constexpr int kMaxSubdivisionDepth = 8;
constexpr double kMaxStep = 0.5;  // the longest step in the coordinates (rad or m)
}  // namespace

IkResult InverseKinematics::solve(const Eigen::VectorXd& start,
                                  const Eigen::VectorXd& target) const {
  const long k = static_cast<long>(free_.size());
  const double tol = kTolerance * (1.0 + target.norm());
  IkResult result;
  result.q = start;
  Eigen::VectorXd y;
  Eigen::MatrixXd dh;
  kinematics_(result.q, y, dh);
  Eigen::VectorXd r = y - target;
  double cost = r.squaredNorm();
  double mu = 1e-6;
  for (int it = 0; it < kMaxIterations && std::isfinite(cost); ++it) {
    if (std::sqrt(cost) <= tol) break;
    Eigen::MatrixXd j(dh.rows(), k);
    for (long c = 0; c < k; ++c) j.col(c) = dh.col(free_[static_cast<std::size_t>(c)]);
    const Eigen::MatrixXd jtj = j.transpose() * j;
    const Eigen::VectorXd jtr = j.transpose() * r;
    const double scale = std::max(jtj.diagonal().maxCoeff(), 1e-300);
    bool improved = false;
    for (int tries = 0; tries < 30 && !improved; ++tries) {
      const Eigen::MatrixXd damped = jtj + (mu * scale) * Eigen::MatrixXd::Identity(k, k);
      Eigen::VectorXd step = -damped.ldlt().solve(jtr);
      // A trust region: near a singular pose the lightly damped step along the lost
      // direction is huge, and the solution lands turns away on some other branch.
      if (step.norm() > kMaxStep) step *= kMaxStep / step.norm();
      Eigen::VectorXd q = result.q;
      for (long c = 0; c < k; ++c) q[free_[static_cast<std::size_t>(c)]] += step[c];
      Eigen::VectorXd y2;
      Eigen::MatrixXd dh2;
      kinematics_(q, y2, dh2);
      const Eigen::VectorXd r2 = y2 - target;
      const double cost2 = r2.squaredNorm();
      if (std::isfinite(cost2) && cost2 < cost) {
        result.q = q;
        y = y2;
        dh = dh2;
        r = r2;
        cost = cost2;
        mu = std::max(mu / 10.0, 1e-15);
        improved = true;
      } else {
        mu *= 10.0;
      }
    }
    if (!improved) break;
  }
  result.residual = std::sqrt(cost);
  // A point counts as reached at a looser tolerance than the iteration aims for.
  result.converged = std::isfinite(cost) && result.residual <= 1e3 * tol;
  return result;
}

IkResult InverseKinematics::follow(const Eigen::VectorXd& start, double from, double to,
                                   const std::function<Eigen::VectorXd(double)>& curve) const {
  IkResult direct = solve(start, curve(to));
  if (direct.converged) return direct;
  for (int depth = 1; depth <= kMaxSubdivisionDepth; ++depth) {
    const int steps = 1 << depth;
    Eigen::VectorXd q = start;
    IkResult r;
    bool ok = true;
    for (int s = 1; s <= steps && ok; ++s) {
      r = solve(q, curve(from + (to - from) * s / steps));
      ok = r.converged;
      q = r.q;
    }
    if (ok) return r;
  }
  return direct;
}

}  // namespace pfgen
