// Inverse kinematics h(q) = y* by damped Gauss–Newton (Levenberg–Marquardt steps), with
// some coordinates held fixed, and continuation along a curve.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <vector>

namespace pfgen {

struct IkResult {
  bool converged = false;
  Eigen::VectorXd q;
  double residual = 0.0;  // |h(q) - target|
};

// The coordinates 0..dof-1 not in `held` (the ones inverse kinematics may move).
std::vector<int> free_coordinates(std::size_t dof, const std::vector<int>& held);

// kinematics(q, y, dh) evaluates the forward kinematics and its Jacobian.
using KinematicsFn =
    std::function<void(const Eigen::VectorXd&, Eigen::VectorXd&, Eigen::MatrixXd&)>;

class InverseKinematics {
 public:
  InverseKinematics(KinematicsFn kinematics, std::vector<int> free_coordinates)
      : kinematics_(std::move(kinematics)), free_(std::move(free_coordinates)) {}

  // Solves from `start`; the held coordinates keep their values of `start`.
  IkResult solve(const Eigen::VectorXd& start, const Eigen::VectorXd& target) const;

  // Moves a solution at curve(from) to one at curve(to), subdividing the step when a
  // direct solve fails (continuation keeps the solution on one branch).
  IkResult follow(const Eigen::VectorXd& start, double from, double to,
                  const std::function<Eigen::VectorXd(double)>& curve) const;

 private:
  KinematicsFn kinematics_;
  std::vector<int> free_;
};

}  // namespace pfgen
