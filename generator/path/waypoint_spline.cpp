#include "pfgen/path/waypoint_spline.hpp"

#include <fmt/format.h>

#include <Eigen/Sparse>
#include <algorithm>
#include <limits>

namespace pfgen {

namespace {

using Point = Eigen::Vector2d;

Point at(const std::vector<std::vector<double>>& points, std::size_t i) {
  return Point(points[i][0], points[i][1]);
}

double cross(const Point& a, const Point& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Whether the closed segments [a, b] and [c, d] share a point (touching counts).
bool segments_meet(const Point& a, const Point& b, const Point& c, const Point& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  auto on = [](const Point& p, const Point& q, const Point& r, double side) {
    return side == 0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

// Half the smallest distance between samples at least `separation` apart along the curve
// (sample spacing `step`; periodic when closed). O(samples^2), samples capped by the caller.
double half_gap(const std::vector<Eigen::Vector2d>& at, double step, double separation,
                bool closed) {
  const std::size_t n = at.size();
  // Pairs this far apart along the curve: none when that is the whole curve (a straight
  // path has an infinite radius of curvature).
  if (!(separation / step < static_cast<double>(n))) return std::numeric_limits<double>::infinity();
  const auto apart = static_cast<std::size_t>(std::ceil(separation / step));
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + apart; j < n; ++j) {
      if (closed && n - (j - i) < apart) continue;
      best = std::min(best, (at[i] - at[j]).squaredNorm());
    }
  }
  return std::sqrt(best) / 2;
}

}  // namespace

std::optional<WaypointProblem> waypoint_problem(const std::vector<std::vector<double>>& points,
                                                bool closed) {
  const std::size_t n = points.size();
  if (n < kMinWaypoints)
    return WaypointProblem{
        0, fmt::format("a path needs at least {} waypoints, not {}", kMinWaypoints, n)};
  if (n > kMaxWaypoints)
    return WaypointProblem{kMaxWaypoints, fmt::format("{} waypoints are more than the {} pfgen "
                                                      "emits (thin the path out)",
                                                      n, kMaxWaypoints)};
  for (std::size_t i = 0; i < n; ++i) {
    if (points[i].size() != 2)
      return WaypointProblem{
          i, points[i].size() == 3
                 ? std::string("waypoints in three dimensions are not supported yet (p must be 2)")
                 : fmt::format("waypoint {} has {} numbers, not 2", i + 1, points[i].size())};
    for (double v : points[i]) {
      if (!std::isfinite(v))
        return WaypointProblem{i, fmt::format("waypoint {} is not finite", i + 1)};
    }
  }
  const std::size_t pairs = closed ? n : n - 1;
  for (std::size_t i = 0; i < pairs; ++i) {
    const std::size_t j = (i + 1) % n;
    if (at(points, i) == at(points, j))
      return WaypointProblem{
          j, j == 0 ? fmt::format("the last waypoint repeats the first: a closed path joins them "
                                  "itself (leave out point {})",
                                  n)
                    : fmt::format("waypoint {} repeats waypoint {}", j + 1, i + 1)};
  }
  if (closed) {
    for (std::size_t i = 0; i < n; ++i) {
      // Not the segment itself or its two neighbours, which share an end with it.
      for (std::size_t j = i + 2; j < n; ++j) {
        if (i == 0 && j == n - 1) continue;
        if (segments_meet(at(points, i), at(points, (i + 1) % n), at(points, j),
                          at(points, (j + 1) % n)))
          return WaypointProblem{
              j, fmt::format("the closed path crosses itself: the segment from waypoint {} meets "
                             "the one from waypoint {}",
                             i + 1, j + 1)};
      }
    }
  }
  return std::nullopt;
}

// Second derivatives m_k at the knots from the C2 conditions
//   h_{k-1} m_{k-1} + 2 (h_{k-1} + h_k) m_k + h_k m_{k+1}
//     = 6 ((w_{k+1} - w_k) / h_k - (w_k - w_{k-1}) / h_{k-1}),
// cyclic when closed, with m = 0 at both ends when open (natural); then on segment k
// sigma = w_k + b t + m_k / 2 t^2 + (m_{k+1} - m_k) / (6 h_k) t^3,
// b = (w_{k+1} - w_k) / h_k - h_k (2 m_k + m_{k+1}) / 6.
WaypointSpline::WaypointSpline(const std::vector<std::vector<double>>& points, bool closed)
    : dimension_(static_cast<int>(points.at(0).size())), closed_(closed), waypoints_(points) {
  const int p = dimension_;
  const int n = static_cast<int>(points.size());
  const int segments = closed ? n : n - 1;
  const int knots = segments + 1;
  auto w = [&](int k) {
    return Eigen::Map<const Eigen::VectorXd>(points[static_cast<std::size_t>(k % n)].data(), p);
  };
  knots_.assign(static_cast<std::size_t>(knots), 0.0);
  std::vector<double> h(static_cast<std::size_t>(segments));
  for (int k = 0; k < segments; ++k) {
    h[static_cast<std::size_t>(k)] = (w(k + 1) - w(k)).norm();
    knots_[static_cast<std::size_t>(k + 1)] = knots_[static_cast<std::size_t>(k)] + h[k];
  }
  // Unknowns: m_0 .. m_{n-1} when closed (m_n = m_0), m_1 .. m_{n-2} when open.
  const int unknowns = closed ? n : n - 2;
  const int first = closed ? 0 : 1;
  Eigen::SparseMatrix<double> a(unknowns, unknowns);
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs(unknowns, p);
  for (int row = 0; row < unknowns; ++row) {
    const int k = row + first;
    const int before = (k - 1 + segments) % segments;
    const double hb = h[static_cast<std::size_t>(before)],
                 ha = h[static_cast<std::size_t>(k % segments)];
    entries.emplace_back(row, row, 2 * (hb + ha));
    const int prev = closed ? (row - 1 + unknowns) % unknowns : row - 1;
    const int next = closed ? (row + 1) % unknowns : row + 1;
    if (prev >= 0 && prev != row) entries.emplace_back(row, prev, hb);
    if (next < unknowns && next != row) entries.emplace_back(row, next, ha);
    rhs.row(row) = (6 * ((w(k + 1) - w(k)) / ha - (w(k) - w(k - 1 + n)) / hb)).transpose();
  }
  a.setFromTriplets(entries.begin(), entries.end());  // sums the duplicates of n = 2 wraps
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(a);
  const Eigen::MatrixXd solved = lu.solve(rhs);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(knots, p);
  for (int row = 0; row < unknowns; ++row) m.row(row + first) = solved.row(row);
  if (closed) m.row(segments) = m.row(0);
  coefficients_.assign(static_cast<std::size_t>(segments * p * 4), 0.0);
  for (int k = 0; k < segments; ++k) {
    const double hk = h[static_cast<std::size_t>(k)];
    for (int d = 0; d < p; ++d) {
      const double w0 = w(k)[d], w1 = w(k + 1)[d], m0 = m(k, d), m1 = m(k + 1, d);
      double* c = &coefficients_[static_cast<std::size_t>((k * p + d) * 4)];
      c[0] = w0;
      c[1] = (w1 - w0) / hk - hk * (2 * m0 + m1) / 6;
      c[2] = m0 / 2;
      c[3] = (m1 - m0) / (6 * hk);
    }
  }
  // The tube of unique projection, from 4000 samples (2 per segment for more segments)
  // evenly spaced in theta; the table's radius is infinite while they are taken.
  tube_radius_ = std::numeric_limits<double>::infinity();
  const double radius = min_radius();
  const int samples = std::max(2 * segments, 4000);
  std::vector<Eigen::Vector2d> at;
  const double step = length() / samples;
  for (int i = 0; i < samples + (closed ? 0 : 1); ++i) at.push_back(point(step * i));
  // Finite, for the emitted constant: a straight open path's tube is unbounded, and ten
  // times its length is as good as that.
  tube_radius_ = std::min({radius, half_gap(at, step, M_PI * radius, closed), 10 * length()});
}

spline::SplineTable WaypointSpline::table() const {
  return spline::SplineTable{segments(),    dimension_,           closed_,
                             knots_.data(), coefficients_.data(), tube_radius_};
}

Eigen::VectorXd WaypointSpline::derivative(double theta, int order) const {
  const spline::SplineTable s = table();
  const double reduced = spline::spline_reduce(s, theta);
  double d[8];
  spline::spline_derivatives(s, spline::spline_segment(s, reduced), reduced, d);
  return Eigen::Vector2d(d[2 * order], d[2 * order + 1]);
}

double WaypointSpline::curvature(double theta) const {
  const Eigen::VectorXd t = derivative(theta, 1), a = derivative(theta, 2);
  return (t.x() * a.y() - t.y() * a.x()) / std::pow(t.squaredNorm(), 1.5);
}

double WaypointSpline::min_radius(double* where) const {
  constexpr int kSamples = 32;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < segments(); ++k) {
    for (int i = 0; i <= kSamples; ++i) {
      const double theta = knots_[k] + (knots_[k + 1] - knots_[k]) * i / kSamples;
      const double r = 1 / std::abs(curvature(theta));
      if (r < best) {
        best = r;
        if (where) *where = theta;
      }
    }
  }
  return best;
}

PathResult WaypointSpline::project(const Eigen::VectorXd& y, PathLocal& local, double tube) const {
  const spline::SplineTable s = table();
  double theta = 0;
  const PathResult r = spline::spline_closest(s, y.data(), theta, 1e-13);
  if (r != PathResult::ok) return r;
  return spline::spline_local(s, y.data(), theta, tube, local);
}

const char* path_result_text(PathResult r) {
  switch (r) {
    case PathResult::ok:
      return "ok";
    case PathResult::non_finite:
      return "the output is not finite";
    case PathResult::not_converged:
      return "the projection onto the path did not converge";
    case PathResult::outside_tube:
      return "the output is as far from the path as its radius of curvature (no unique "
             "projection)";
    case PathResult::beyond_end:
      return "the output is beyond an end of the open path";
  }
  return "unknown";
}

}  // namespace pfgen
