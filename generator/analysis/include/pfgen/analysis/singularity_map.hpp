// The singularity map (like Figures 5.7/5.8): over a plane of the output space around the
// path, where conditions (3.26) and (3.15) hold and where they fail, with the reachable
// workspace and the path. The plane is [report].map_origin/map_axes when the model names one;
// otherwise for p = 2 the output plane, for p > 2 the plane of the path (the two principal
// directions of points of the curve).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "pfgen/analysis/along_path.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

struct SingularityMap {
  int grid = 0;                    // grid x grid points
  Eigen::VectorXd origin;          // output-space point of plane coordinates (0, 0)
  Eigen::VectorXd axis_u, axis_v;  // unit directions of the plane
  double u_min = 0, u_max = 0, v_min = 0, v_max = 0;
  std::string plane_text;        // which plane, for the report: "the output plane", ...
  std::string window_text;       // how the window was chosen
  std::string u_label, v_label;  // axis labels: "y1" for a coordinate direction, else "u"/"v"
  // Per grid point (row-major, v outer): reachable, and sigma_min / sigma_max of dh*g_v
  // (3.26) and of [dh*g_v | kappa] (3.15) at dq = 0; NaN where unreachable.
  std::vector<bool> reachable;
  std::vector<double> ratio_3_26, ratio_3_15;
  // Points next to a sign change of det(dh*g_v) (m = p) on one inverse-kinematics branch.
  std::vector<bool> crossing_3_26;
  std::vector<Eigen::Vector2d> path;       // the curve in plane coordinates
  std::vector<Eigen::Vector2d> waypoints;  // a waypoint path's points, likewise
  // A set's map (over its parameters): the zeros of det(dh*g_v) (3.26) and of
  // det([dh*g_v | K]) (3.15) that check located between grid points.
  std::vector<Eigen::Vector2d> located_3_26, located_3_15;
  int reachable_count = 0, failing_3_26 = 0, failing_3_15 = 0;
  bool applies_3_26 = false;  // m >= p
};

// A ratio below this counts as failing (the condition's matrix is numerically singular).
inline constexpr double kMapFailureRatio = 1e-3;

// Needs a curve and a seed (inverse kinematics starts there). `grid` points per side.
SingularityMap compute_singularity_map(const Model& model, const Evaluator& evaluator, int grid);

// A set of dimension 2 (docs/sets.md): the map over its parameters' box, from check's grid
// (samples x samples points, each configuration found by the check's continuation), with
// the zeros that check located between grid points.
SingularityMap set_singularity_map(const Model& model, const AlongPathResult& along);

// gnuplot data (u v ratio_3_26 ratio_3_15 crossing_3_26 per line, blank lines between rows), the
// path (u v), and a script that draws both maps side by side into `png`.
std::string map_data(const SingularityMap& map);
std::string map_path_data(const SingularityMap& map);
std::string map_script(const SingularityMap& map, const std::string& title, const std::string& png);

}  // namespace pfgen
