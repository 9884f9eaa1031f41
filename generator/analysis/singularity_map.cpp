#include "pfgen/analysis/singularity_map.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "pfgen/analysis/check.hpp"
#include "pfgen/analysis/inverse_kinematics.hpp"

namespace pfgen {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// "y2" for +-e2, otherwise the direction's components: labels that say what the axis is.
std::string axis_label(const Eigen::VectorXd& axis, const char* fallback) {
  for (long i = 0; i < axis.size(); ++i) {
    if (std::fabs(std::fabs(axis[i]) - 1.0) < 1e-12)
      return fmt::format("{}y{}", axis[i] < 0 ? "-" : "", i + 1);
  }
  std::string s = fmt::format("{} = (", fallback);
  for (long i = 0; i < axis.size(); ++i) s += fmt::format("{}{:.3g}", i ? ", " : "", axis[i]);
  return s + ")·y";
}

}  // namespace

namespace {

constexpr int kCurvePoints = 128;

// The map's plane: [report].map_origin / map_axes orthonormalized (Gram-Schmidt, so that
// plane coordinates are distances), else for p = 2 the output plane, else the path's two
// principal directions.
void choose_plane(SingularityMap& map, const Model& model, const Eigen::MatrixXd& points) {
  const long p = points.rows();
  map.origin = points.rowwise().mean();
  const bool user_plane = !model.map_origin.empty();
  if (user_plane) {
    map.origin = Eigen::Map<const Eigen::VectorXd>(model.map_origin.data(), p);
    map.axis_u = Eigen::Map<const Eigen::VectorXd>(model.map_axes[0].data(), p).normalized();
    const Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(model.map_axes[1].data(), p);
    map.axis_v = (v - v.dot(map.axis_u) * map.axis_u).normalized();
  } else if (p == 2) {
    map.origin.setZero();  // plane coordinates are the outputs themselves
    map.axis_u = Eigen::Vector2d(1, 0);
    map.axis_v = Eigen::Vector2d(0, 1);
  } else {
    const Eigen::MatrixXd centred = points.colwise() - map.origin;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinU);
    map.axis_u = svd.matrixU().col(0);
    map.axis_v = svd.matrixU().col(1);
  }
  map.u_label = axis_label(map.axis_u, "u");
  map.v_label = axis_label(map.axis_v, "v");
  if (user_plane) {
    std::string o;
    for (long i = 0; i < p; ++i) o += fmt::format("{}{:g}", i ? ", " : "", map.origin[i]);
    map.plane_text = fmt::format("the plane through ({}) along {} and {} ([report])", o,
                                 map.u_label, map.v_label);
  } else {
    map.plane_text =
        p == 2 ? "the output plane" : "the plane of the path (its principal directions)";
  }
}

Eigen::Vector2d plane_coordinates(const SingularityMap& map, const Eigen::VectorXd& y) {
  const Eigen::VectorXd d = y - map.origin;
  return Eigen::Vector2d(d.dot(map.axis_u), d.dot(map.axis_v));
}

// The window: for p = 2 and for a plane the model names, the reachable workspace's shadow on
// the plane (outputs of configurations spread around the seed, projected), at least twice
// the path's extent; for the path's own plane when p > 2, sixteen times the path's extent
// (the shadow of a spatial workspace on a plane away from its base is mostly not reachable
// in that plane). A degenerate extent (a line) borrows the other. Returns the half width.
double choose_window(SingularityMap& map, const Model& model, const Evaluator& ev,
                     const Eigen::MatrixXd& points) {
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (long k = 0; k < points.cols(); ++k) {
    const Eigen::Vector2d uv = plane_coordinates(map, points.col(k));
    map.path.push_back(uv);
    u0 = std::min(u0, uv[0]), u1 = std::max(u1, uv[0]);
    v0 = std::min(v0, uv[1]), v1 = std::max(v1, uv[1]);
  }
  const bool shadow = points.rows() == 2 || !model.map_origin.empty();
  double half = (shadow ? 1.0 : 8.0) * std::max({u1 - u0, v1 - v0, 1e-9});
  double cu = (u0 + u1) / 2, cv = (v0 + v1) / 2;
  if (shadow) {
    std::mt19937 rng(20261214u);
    std::uniform_real_distribution<double> spread(-M_PI, M_PI);
    double w0 = u0, w1 = u1, z0 = v0, z1 = v1;
    for (int k = 0; k < 2000; ++k) {
      Eigen::VectorXd q(static_cast<long>(model.dof()));
      for (std::size_t i = 0; i < model.dof(); ++i) {
        const bool held = std::find(model.hold.begin(), model.hold.end(), static_cast<int>(i)) !=
                          model.hold.end();
        q[static_cast<long>(i)] = model.seed[i] + (held ? 0.0 : spread(rng));
      }
      Eigen::VectorXd y;
      Eigen::MatrixXd dh;
      ev.kinematics(q, y, dh);
      if (!y.allFinite()) continue;
      const Eigen::Vector2d uv = plane_coordinates(map, y);
      if (std::hypot(uv[0] - cu, uv[1] - cv) > 100 * (half + 1)) continue;
      w0 = std::min(w0, uv[0]), w1 = std::max(w1, uv[0]), z0 = std::min(z0, uv[1]),
      z1 = std::max(z1, uv[1]);
    }
    cu = (w0 + w1) / 2, cv = (z0 + z1) / 2;
    half = std::max(half, 0.55 * std::max(w1 - w0, z1 - z0));
  }
  map.window_text = shadow ? "the window holds the reachable workspace's shadow on the plane and "
                             "at least twice the path's extent"
                           : "the window is sixteen times the path's extent";
  map.u_min = cu - half, map.u_max = cu + half, map.v_min = cv - half, map.v_max = cv + half;
  return half;
}

// The sweep over the grid: each point solved by inverse kinematics, warm-started from a
// solved neighbour (the same branch as the path's), and its margins.
class GridSweep {
 public:
  GridSweep(SingularityMap& map, const Model& model, const Evaluator& ev)
      : map_(map),
        model_(model),
        ev_(ev),
        grid_(static_cast<std::size_t>(map.grid)),
        ik_([&ev](const Eigen::VectorXd& q, Eigen::VectorXd& y,
                  Eigen::MatrixXd& dh) { ev.kinematics(q, y, dh); },
            free_coordinates(model.dof(), model.hold)),
        solutions_(grid_ * grid_),
        det_sign_(grid_ * grid_, 0) {}

  void run(const Eigen::VectorXd& start_target, double half) {
    Eigen::VectorXd seed(static_cast<long>(model_.dof()));
    for (std::size_t i = 0; i < model_.dof(); ++i) seed[static_cast<long>(i)] = model_.seed[i];
    // Start on the path, then sweep the grid row by row.
    const IkResult start = ik_.solve(seed, start_target);
    const Eigen::VectorXd first = start.converged ? start.q : seed;
    const std::size_t n = grid_ * grid_;
    map_.reachable.assign(n, false);
    map_.ratio_3_26.assign(n, kNaN);
    map_.ratio_3_15.assign(n, kNaN);
    const double tolerance = 1e-9 * std::max(1.0, map_.origin.norm() + half);
    for (std::size_t k = 0; k < n; ++k) solve_point(k, first, tolerance);
    mark_crossings();
  }

 private:
  Eigen::VectorXd target_of(std::size_t k) const {
    const auto i = static_cast<double>(k % grid_), j = static_cast<double>(k / grid_);
    const double steps = static_cast<double>(grid_ - 1);
    const double u = map_.u_min + (map_.u_max - map_.u_min) * i / steps;
    const double v = map_.v_min + (map_.v_max - map_.v_min) * j / steps;
    return map_.origin + u * map_.axis_u + v * map_.axis_v;
  }

  void solve_point(std::size_t k, const Eigen::VectorXd& first, double tolerance) {
    const Eigen::VectorXd target = target_of(k);
    std::vector<Eigen::VectorXd> starts;
    if (k % grid_ > 0 && map_.reachable[k - 1]) starts.push_back(solutions_[k - 1]);
    if (k >= grid_ && map_.reachable[k - grid_]) starts.push_back(solutions_[k - grid_]);
    starts.push_back(first);
    for (const auto& s : starts) {
      const IkResult r = ik_.solve(s, target);
      if (r.converged && r.residual <= tolerance) {
        map_.reachable[k] = true;
        solutions_[k] = r.q;
        break;
      }
    }
    if (!map_.reachable[k]) return;
    ++map_.reachable_count;
    const Eigen::VectorXd tangent = map_.axis_u;  // only its sign matters to kappa
    const PointMargins pm =
        point_margins(model_, ev_, solutions_[k], tangent, map_.u_max - map_.u_min);
    if (!pm.mass_positive_definite) return;
    if (pm.margin_3_26) {
      map_.ratio_3_26[k] = *pm.margin_3_26 / std::max(pm.scale_3_26, 1e-300);
      det_sign_[k] = (pm.det_3_26 > 0) - (pm.det_3_26 < 0);
    }
    map_.ratio_3_15[k] = pm.regular_path ? pm.margin_3_15 / std::max(pm.scale_3_15, 1e-300) : 0.0;
    if (map_.ratio_3_15[k] < kMapFailureRatio) ++map_.failing_3_15;
  }

  // (3.26) fails where det(dh*g_v) changes sign between two neighbouring grid points on one
  // branch of the inverse kinematics, even when no grid point lands on its zero set: the
  // ratio passes zero linearly, in a band far thinner than a grid step ((5.21) for the
  // flexible five-bar). One branch: solving the neighbour's target from this point's
  // solution lands on the neighbour's solution (a branch switch of the sweep is not a
  // failure).
  void mark_crossings() {
    const std::size_t n = grid_ * grid_;
    map_.crossing_3_26.assign(n, false);
    for (std::size_t k = 0; k < n; ++k) {
      if (det_sign_[k] == 0) continue;
      const bool has_right = k % grid_ + 1 < grid_;
      for (const std::size_t nb : {has_right ? k + 1 : n, k + grid_}) {
        if (nb >= n || det_sign_[nb] != -det_sign_[k]) continue;
        const IkResult r = ik_.solve(solutions_[k], target_of(nb));
        if (r.converged && (r.q - solutions_[nb]).norm() <= 1e-6 * (1.0 + solutions_[nb].norm())) {
          map_.crossing_3_26[k] = map_.crossing_3_26[nb] = true;
        }
      }
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (map_.crossing_3_26[k] || map_.ratio_3_26[k] < kMapFailureRatio) ++map_.failing_3_26;
    }
  }

  SingularityMap& map_;
  const Model& model_;
  const Evaluator& ev_;
  const std::size_t grid_;
  const InverseKinematics ik_;
  std::vector<Eigen::VectorXd> solutions_;
  std::vector<int> det_sign_;  // sign of det(dh*g_v) when it is square (m = p)
};

}  // namespace

SingularityMap compute_singularity_map(const Model& model, const Evaluator& ev, int grid) {
  SingularityMap map;
  map.grid = grid;
  map.applies_3_26 = model.inputs() >= model.outputs();
  const double a = value_at_parameters(model, model.interval_begin->value, ev.parameters());
  const double b = value_at_parameters(model, model.interval_end->value, ev.parameters());
  Eigen::MatrixXd points(static_cast<long>(model.outputs()), kCurvePoints);
  for (int k = 0; k < kCurvePoints; ++k)
    points.col(k) = ev.curve(a + (b - a) * k / (kCurvePoints - 1));
  choose_plane(map, model, points);
  const double half = choose_window(map, model, ev, points);
  if (const WaypointSpline* spline = ev.spline()) {
    for (const auto& w : spline->waypoints())
      map.waypoints.push_back(plane_coordinates(
          map, Eigen::Map<const Eigen::VectorXd>(w.data(), static_cast<long>(w.size()))));
  }
  GridSweep(map, model, ev).run(points.col(0), half);
  return map;
}

SingularityMap set_singularity_map(const Model& model, const AlongPathResult& along) {
  SingularityMap map;
  map.grid = along.samples;
  map.applies_3_26 = model.inputs() >= model.outputs();
  map.u_min = along.grid_axis_begin.at(0);
  map.u_max = along.grid_axis_end.at(0);
  map.v_min = along.grid_axis_begin.at(1);
  map.v_max = along.grid_axis_end.at(1);
  map.u_label = model.set_parameters[0].name;
  map.v_label = model.set_parameters[1].name;
  map.plane_text = fmt::format("the set's parameters ({}, {})", map.u_label, map.v_label);
  map.window_text = "their box, [path].interval; [check].samples points per parameter";
  for (const AlongPathResult::GridMargins& g : along.grid) {
    const bool reached = g.reached;
    map.reachable.push_back(reached);
    map.ratio_3_15.push_back(g.ratio_3_15);
    map.ratio_3_26.push_back(map.applies_3_26 ? g.ratio_3_26 : kNaN);
    map.crossing_3_26.push_back(false);
    map.reachable_count += reached;
    map.failing_3_15 += reached && g.ratio_3_15 < kMapFailureRatio;
    map.failing_3_26 += reached && map.applies_3_26 && g.ratio_3_26 < kMapFailureRatio;
  }
  for (const PathFailure& f : along.failures) {
    if (f.sample >= 0 || f.parameters.size() < 2) continue;  // at a grid point: in the map
    const Eigen::Vector2d at(f.parameters[0], f.parameters[1]);
    if (f.condition == "3.26") map.located_3_26.push_back(at);
    if (f.condition == "3.15") map.located_3_15.push_back(at);
  }
  return map;
}

std::string map_data(const SingularityMap& map) {
  std::string s =
      "# u v ratio_3_26 ratio_3_15 crossing_3_26 (NaN: unreachable or not applicable; "
      "crossing: det(dh*g_v) changes sign next to this point)\n";
  for (int j = 0; j < map.grid; ++j) {
    for (int i = 0; i < map.grid; ++i) {
      const std::size_t k = static_cast<std::size_t>(j * map.grid + i);
      const double u = map.u_min + (map.u_max - map.u_min) * i / (map.grid - 1);
      const double v = map.v_min + (map.v_max - map.v_min) * j / (map.grid - 1);
      s += fmt::format("{:.9g} {:.9g} {:.6g} {:.6g} {:d}\n", u, v, map.ratio_3_26[k],
                       map.ratio_3_15[k], map.crossing_3_26[k] ? 1 : 0);
    }
    s += "\n";
  }
  return s;
}

std::string map_path_data(const SingularityMap& map) {
  if (map.path.empty()) {  // a set's map: the located zeros, (3.26)'s then (3.15)'s block
    std::string s = "# zeros of det(dh*g_v) (3.26) located between grid points: u v\n";
    for (const auto& p : map.located_3_26) s += fmt::format("{:.9g} {:.9g}\n", p[0], p[1]);
    s += "\n\n# zeros of det([dh*g_v | K]) (3.15) located between grid points: u v\n";
    for (const auto& p : map.located_3_15) s += fmt::format("{:.9g} {:.9g}\n", p[0], p[1]);
    return s;
  }
  std::string s = "# u v\n";
  for (const auto& p : map.path) s += fmt::format("{:.9g} {:.9g}\n", p[0], p[1]);
  // A waypoint path's points: gnuplot's second data block (index 1).
  if (!map.waypoints.empty()) s += "\n\n# waypoints: u v\n";
  for (const auto& p : map.waypoints) s += fmt::format("{:.9g} {:.9g}\n", p[0], p[1]);
  return s;
}

std::string map_script(const SingularityMap& map, const std::string& title,
                       const std::string& png) {
  // Over the map: the path (and a waypoint path's points), or on a set's map each
  // condition's zeros that check located between its grid points, on its own panel.
  std::string overlay, overlay_3_15;
  if (!map.path.empty()) {
    overlay = ", 'path.dat' index 0 using 1:2 with lines lw 2 lc rgb 'blue' title 'path'";
    if (!map.waypoints.empty()) {
      overlay +=
          ", 'path.dat' index 1 using 1:2 with points pt 6 ps 1.2 lc rgb 'blue' title "
          "'waypoints'";
    }
    overlay_3_15 = overlay;
  }
  const auto zeros = [](int index) {
    return fmt::format(
        ", 'path.dat' index {} using 1:2 with points pt 6 ps 1 lc rgb 'blue' title 'zero located "
        "by check'",
        index);
  };
  if (map.path.empty() && !map.located_3_26.empty()) overlay = zeros(0);
  if (map.path.empty() && !map.located_3_15.empty()) overlay_3_15 = zeros(1);
  // log10 of the ratio; below log10(kMapFailureRatio) = -3 the condition fails (dark).
  return fmt::format(
      "set terminal pngcairo size 1400,640 noenhanced\n"
      "set output '{0}'\n"
      "set multiplot layout 1,2 title '{1}: where the conditions fail (dark: ratio < {2:g}; "
      "blank: unreachable)'\n"
      "set view map\nset size ratio -1\nset xrange [{3:.9g}:{4:.9g}]\nset yrange "
      "[{5:.9g}:{6:.9g}]\n"
      "set cbrange [-4:0]\nset cblabel 'log10 sigma_min/sigma_max'\n"
      "set palette defined (-4 'black', -3 'dark-red', -2 'orange', 0 'lemonchiffon')\n"
      "set xlabel '{8}'\nset ylabel '{9}'\n"
      "set title '(3.26): dh*g_v{7}'\n"
      "plot 'map.dat' using 1:2:(log10($3)) with image notitle{13}{10}\n"
      "set title '(3.15): [dh*g_v | {11}]'\n"
      "plot 'map.dat' using 1:2:(log10($4)) with image notitle{12}\n"
      "unset multiplot\n",
      png, title, kMapFailureRatio, map.u_min, map.u_max, map.v_min, map.v_max,
      map.applies_3_26 ? "" : " (not applicable: m < p)", map.u_label, map.v_label, overlay,
      map.path.empty() ? "K" : "kappa", overlay_3_15,
      // A path's map marks the neighbours of a sign change; a set's circles the located zeros.
      map.path.empty() ? ""
                       : ", 'map.dat' using 1:($5 > 0 ? $2 : NaN) with points pt 7 ps 0.6 lc rgb "
                         "'black' title 'det changes sign'");
}

}  // namespace pfgen
