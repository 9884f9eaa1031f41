// A path given by waypoints (docs/paths.md): the C2 cubic spline through them in the
// cumulative chord-length parameter, periodic when closed and with natural ends when open
// (scipy.interpolate.CubicSpline with bc_type "periodic" or "natural"), and the projection
// of an output onto it. The projection is the text the emitted controllers carry
// (templates/spline_path.inc), compiled here with Scalar = double.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace pfgen::spline {
using Scalar = double;
#include "spline_path.inc"
}  // namespace pfgen::spline

namespace pfgen {

using spline::PathLocal;
using spline::PathResult;

// Waypoints no spline is fitted through: the index of the offending point (the first of a
// pair) and what is wrong with it.
struct WaypointProblem {
  std::size_t index = 0;
  std::string message;
};

// The checks of the contract: at least kMinWaypoints points, all of one size (2 or 3) and
// finite, no two consecutive ones equal (also the last and the first of a closed path), at
// most kMaxWaypoints, and a closed polygon that does not cross itself (in three dimensions:
// no two of its segments meet).
inline constexpr std::size_t kMinWaypoints = 4;
inline constexpr std::size_t kMaxWaypoints = 10000;
std::optional<WaypointProblem> waypoint_problem(const std::vector<std::vector<double>>& points,
                                                bool closed);

class WaypointSpline {
 public:
  // The points must pass waypoint_problem.
  WaypointSpline(const std::vector<std::vector<double>>& points, bool closed);

  // p = 3: the first segment where the interpolated normal u of spline_frame comes within
  // 30 degrees of the tangent, which only a path turning sharply between two waypoints
  // does; the frame is refused there (insert waypoints). nullopt for p = 2 or a good frame.
  std::optional<int> frame_problem() const;
  // p = 3: the frame table (SplineTable::frame), empty for p = 2.
  const std::vector<double>& frame() const { return frame_; }

  int dimension() const { return dimension_; }
  bool closed() const { return closed_; }
  int segments() const { return static_cast<int>(knots_.size()) - 1; }
  double length() const { return knots_.back(); }
  const std::vector<double>& knots() const { return knots_; }
  // Per segment and component, the four coefficients of the local cubic (SplineTable).
  const std::vector<double>& coefficients() const { return coefficients_; }
  const std::vector<std::vector<double>>& waypoints() const { return waypoints_; }
  spline::SplineTable table() const;

  // sigma and its derivatives (order 0..3) at theta, reduced into the parameter range.
  Eigen::VectorXd derivative(double theta, int order) const;
  Eigen::VectorXd point(double theta) const { return derivative(theta, 0); }
  // The curvature at theta: signed for p = 2 (positive turning left), |t x a| / |t|^3 for
  // p = 3.
  double curvature(double theta) const;
  // The smallest radius of curvature over the curve (dense samples of every segment), and
  // the parameter where it is reached.
  double min_radius(double* at = nullptr) const;

  // The radius of the tube of unique projection (SplineTable::tube_radius): the smallest
  // radius of curvature, and half the smallest distance between samples of the curve that
  // are at least pi times that radius apart along it (closer ones are one arc). Computed on
  // first use (a pass over 4000 samples), then kept.
  double tube_radius() const;

  // The closest point over the whole curve (spline_closest) and the derivatives there;
  // `tube` as for spline_local.
  PathResult project(const Eigen::VectorXd& y, PathLocal& local, double tube = 1e-3) const;
  // The distance from y to its closest point of the curve (found as by project, also
  // outside the tube); nullopt for a y that is not finite.
  std::optional<double> distance(const Eigen::VectorXd& y) const;

 private:
  int dimension_ = 0;
  bool closed_ = false;
  std::vector<std::vector<double>> waypoints_;
  std::vector<double> knots_;
  std::vector<double> coefficients_;
  std::vector<double> frame_;
  mutable std::optional<double> tube_radius_;

  void fit_frame();
  // The table with an unbounded tube (for evaluating the curve itself).
  spline::SplineTable curve_table() const;
};

// What a PathResult means, for messages.
const char* path_result_text(PathResult r);

}  // namespace pfgen
