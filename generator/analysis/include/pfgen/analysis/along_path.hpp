// The conditions (3.15) and (3.26) checked numerically along the path: inverse kinematics
// with continuation from [check].seed, margins at each sample, sign changes of square
// determinants located by bisection, failures.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

struct PathFailure {
  double theta = 0.0;          // the (first) parameter
  Eigen::VectorXd parameters;  // all c of them (docs/sets.md); theta alone on a path
  Eigen::VectorXd y, q;
  // "3.15", "3.26", "path_regularity", "mass_matrix" (M singular or not positive definite),
  // "dissipation" (R < 0 for some velocity), "joint_limit"
  std::string condition;
  // for mass_matrix and dissipation: the smallest eigenvalue of M or of D's symmetric part;
  // for joint_limit: how far (rad or m) the joint is beyond its limit
  double margin = 0.0;
  std::string joint;  // for joint_limit: the URDF joint
  int sample = -1;    // index of the failing sample; -1 for a zero located between samples
};

struct AlongPathResult {
  std::size_t set_dimension = 1;  // c; a set is checked on a grid of samples^c points
  int samples = 0;                // along the path, or per parameter of a set
  int reached = 0;                // samples where the inverse kinematics reached the path
  bool transversal_ok = true;
  bool tangential_ok = true;
  // Every configuration of the inverse kinematics inside the URDF's position limits (true
  // for a model without [robot]).
  bool joint_limits_ok = true;
  // R >= 0 (dissipation_matrix positive semidefinite) at every configuration reached.
  bool dissipation_ok = true;
  double min_margin_3_15 = 0.0;
  std::optional<double> min_margin_3_26;
  std::vector<PathFailure> failures;
  std::vector<double> ik_failures;  // curve parameters where the path was not reached
  std::vector<Eigen::VectorXd> ik_failure_points;  // a set's: all its parameters
  double max_constraint_residual = 0.0;            // max |s(sigma(theta))| over the samples
  // The first sample the inverse kinematics reached from the seed: where the check (and
  // the emitted self-test, which starts there) begins, and so the branch it takes.
  std::optional<double> start_theta;
  Eigen::VectorXd start_parameters;  // all of them, for a set
  Eigen::VectorXd start_q;
  // A set's grid (c > 1; the first parameter fastest), for the report's map over the
  // parameters' box: each point's parameters, whether it was reached, and sigma_min /
  // sigma_max of [dh g_v | K] (3.15) and of dh g_v (3.26): 0 at a degenerate point (the set
  // not regular there, M not positive definite), NaN where it was not reached or the
  // condition does not apply.
  struct GridMargins {
    Eigen::VectorXd parameters;
    bool reached = false;
    double ratio_3_15 = 0.0, ratio_3_26 = 0.0;
  };
  std::vector<GridMargins> grid;
  std::vector<double> grid_axis_begin, grid_axis_end;  // first and last value per parameter
};

AlongPathResult check_along_path(const Model& model, const Evaluator& evaluator);

// The configuration at which check_along_path starts: inverse kinematics from [check].seed
// to the first of its samples it reaches, nullopt when it reaches none (or the model has no
// seed or curve). The emitted self-test starts its states on the path from it.
struct PathStart {
  double theta = 0.0;
  Eigen::VectorXd q;
  Eigen::VectorXd parameters;  // all c of them on a set (docs/sets.md); theta on a path
};
std::optional<PathStart> find_path_start(const Model& model, const Evaluator& evaluator);

// Margins of (3.15) and (3.26) at configuration q (see docs/cli.md).
struct PointMargins {
  bool regular_path = true;
  bool mass_positive_definite = true;
  double min_mass_eigenvalue = 0.0;
  double margin_3_15 = 0.0, scale_3_15 = 0.0;
  std::optional<double> margin_3_26;
  double scale_3_26 = 0.0;
  double det_3_15 = 0.0;  // signed determinant when [dh*g_v | kappa] is square
  double det_3_26 = 0.0;  // signed determinant when dh*g_v is square
};
// tangents: p x c, the curve's derivatives in its parameters (the path's tangent for c = 1),
// which orient the basis K of ker(ds/dy) in (3.15) so that its determinant is continuous.
// length_scale: the size of the region looked at (the path's extent), against which the
// gradient of s is judged regular (grad s small beside its change over that length is zero).
PointMargins point_margins(const Model& model, const Evaluator& evaluator, const Eigen::VectorXd& q,
                           const Eigen::MatrixXd& tangents, double length_scale);

}  // namespace pfgen
