#include "pfgen/path/waypoint_spline.hpp"

#include <fmt/format.h>

#include <Eigen/Sparse>
#include <algorithm>
#include <limits>

namespace pfgen {

namespace {

using Point = Eigen::Vector3d;

// Waypoint i as a point in space (z = 0 for p = 2).
Point at(const std::vector<std::vector<double>>& points, std::size_t i) {
  const std::vector<double>& w = points[i];
  return Point(w[0], w[1], w.size() > 2 ? w[2] : 0.0);
}

double cross2(const Point& a, const Point& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Whether the closed segments [a, b] and [c, d] of the plane share a point (touching counts).
bool segments_meet_2d(const Point& a, const Point& b, const Point& c, const Point& d) {
  const double d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a);
  const double d3 = cross2(d - c, a - c), d4 = cross2(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  auto on = [](const Point& p, const Point& q, const Point& r, double side) {
    return side == 0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

// The distance between the segments [a, b] and [c, d] in space: the closest parameters of
// the two lines, clamped to the segments one after the other.
double segment_distance(const Point& a, const Point& b, const Point& c, const Point& d) {
  const Point u = b - a, v = d - c, w = a - c;
  const double uu = u.dot(u), vv = v.dot(v), uv = u.dot(v), uw = u.dot(w), vw = v.dot(w);
  const double det = uu * vv - uv * uv;
  double s = det > 1e-12 * uu * vv ? std::clamp((uv * vw - vv * uw) / det, 0.0, 1.0) : 0.0;
  double t = std::clamp((uv * s + vw) / vv, 0.0, 1.0);
  s = std::clamp((uv * t - uw) / uu, 0.0, 1.0);
  return (w + s * u - t * v).norm();
}

// Half the smallest distance between samples at least `separation` apart along the curve
// (sample spacing `step`; periodic when closed). The samples sorted along one coordinate,
// pairs are only compared while that coordinate differs by less than the best distance.
double half_gap(const std::vector<Point>& at, double step, double separation, bool closed) {
  const std::size_t n = at.size();
  // Pairs this far apart along the curve: none when that is the whole curve (a straight
  // path has an infinite radius of curvature).
  if (!(separation / step < static_cast<double>(n))) return std::numeric_limits<double>::infinity();
  const auto apart = static_cast<std::size_t>(std::ceil(separation / step));
  // Along the coordinate the samples spread most (a path in the plane x = const would make
  // x useless).
  Point lo = at[0], hi = at[0];
  for (const Point& p : at) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Eigen::Index axis = 0;
  (hi - lo).maxCoeff(&axis);
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t i, std::size_t j) { return at[i][axis] < at[j][axis]; });
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < n; ++a) {
    const Point& pa = at[order[a]];
    for (std::size_t b = a + 1; b < n; ++b) {
      const Point& pb = at[order[b]];
      const double dx = pb[axis] - pa[axis];
      if (dx * dx >= best) break;
      const std::size_t i = std::min(order[a], order[b]), j = std::max(order[a], order[b]);
      if (j - i < apart || (closed && n - (j - i) < apart)) continue;
      best = std::min(best, (pa - pb).squaredNorm());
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
  const std::size_t p = points[0].size();
  if (p != 2 && p != 3)
    return WaypointProblem{0, fmt::format("waypoints are points in the plane or in space (2 or 3 "
                                          "outputs), not {}",
                                          p)};
  for (std::size_t i = 0; i < n; ++i) {
    if (points[i].size() != p)
      return WaypointProblem{
          i, fmt::format("waypoint {} has {} numbers, not {}", i + 1, points[i].size(), p)};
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
    // In space two segments meet when they are closer than a rounding error of the path's
    // size (an exact crossing; a near one gives a thin tube, which check reports).
    double size = 0;
    for (std::size_t i = 0; i < n; ++i) size += (at(points, (i + 1) % n) - at(points, i)).norm();
    auto meet = [&](std::size_t i, std::size_t j) {
      const Point a = at(points, i), b = at(points, (i + 1) % n), c = at(points, j),
                  d = at(points, (j + 1) % n);
      return p == 2 ? segments_meet_2d(a, b, c, d) : segment_distance(a, b, c, d) <= 1e-12 * size;
    };
    for (std::size_t i = 0; i < n; ++i) {
      // Not the segment itself or its two neighbours, which share an end with it.
      for (std::size_t j = i + 2; j < n; ++j) {
        if (i == 0 && j == n - 1) continue;
        if (meet(i, j))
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
  if (dimension_ == 3) fit_frame();
}

// The tube of unique projection, from 4000 samples (2 per segment for more segments) evenly
// spaced in theta.
double WaypointSpline::tube_radius() const {
  if (tube_radius_) return *tube_radius_;
  const double radius = min_radius();
  const int samples = std::max(2 * segments(), 4000);
  std::vector<Point> at;
  const double step = length() / samples;
  for (int i = 0; i < samples + (closed_ ? 0 : 1); ++i) {
    const Eigen::VectorXd y = point(step * i);
    at.emplace_back(y[0], y[1], dimension_ > 2 ? y[2] : 0.0);
  }
  // Finite, for the emitted constant: a straight open path's tube is unbounded, and ten
  // times its length is as good as that.
  tube_radius_ = std::min({radius, half_gap(at, step, M_PI * radius, closed_), 10 * length()});
  return *tube_radius_;
}

// A rotation-minimizing frame at the knots by the double reflection method (Wang, Juttler,
// Zheng and Liu, 2008) on 64 steps per segment, starting from the world axis least aligned
// with the first tangent (z, then x, then y on ties) made orthogonal to it. A closed path's
// frame comes back turned by some angle phi about the tangent (its holonomy); turning the
// frame by -phi theta / length spreads that evenly so that it closes. Stored per knot: u and
// du/dtheta = -(u.a / t.t) t + psi' t / |t| x u, psi' = -phi / length.
void WaypointSpline::fit_frame() {
  const spline::SplineTable s = curve_table();
  auto frame_at = [&](double theta, Point& x, Point& t, Point& a) {
    const double reduced = spline::spline_reduce(s, theta);
    double d[12];
    spline::spline_derivatives<3>(s, spline::spline_segment(s, reduced), reduced, d);
    x = Point(d[0], d[1], d[2]);
    t = Point(d[3], d[4], d[5]);
    a = Point(d[6], d[7], d[8]);
  };
  Point x, t, a;
  frame_at(0, x, t, a);
  Point tangent = t.normalized();
  Point r = Point::UnitZ();
  for (const Point& e : {Point(Point::UnitX()), Point(Point::UnitY())}) {
    if (std::abs(tangent.dot(e)) < std::abs(tangent.dot(r)) - 1e-12) r = e;
  }
  r = (r - tangent * tangent.dot(r)).normalized();
  constexpr int kSteps = 64;
  std::vector<Point> normals(static_cast<std::size_t>(segments() + 1));
  normals[0] = r;
  for (int k = 0; k < segments(); ++k) {
    const double h = knots_[k + 1] - knots_[k];
    for (int i = 1; i <= kSteps; ++i) {
      Point x1, t1, a1;
      frame_at(knots_[k] + h * i / kSteps, x1, t1, a1);
      if (k == segments() - 1 && i == kSteps) frame_at(length(), x1, t1, a1);
      t1.normalize();
      const Point v1 = x1 - x;
      const double c1 = v1.dot(v1);
      const Point rl = r - (2 / c1) * v1.dot(r) * v1,
                  tl = tangent - (2 / c1) * v1.dot(tangent) * v1;
      const Point v2 = t1 - tl;
      const double c2 = v2.dot(v2);
      r = c2 > 0 ? Point(rl - (2 / c2) * v2.dot(rl) * v2) : rl;
      r = (r - t1 * t1.dot(r)).normalized();
      x = x1;
      tangent = t1;
    }
    normals[static_cast<std::size_t>(k + 1)] = r;
  }
  double phi = 0;
  if (closed_) {
    const Point r0 = normals[0];
    phi = std::atan2(tangent.cross(r0).dot(r), r0.dot(r));
  }
  const double rate = -phi / length();
  frame_.assign(static_cast<std::size_t>(segments() + 1) * 6, 0.0);
  for (int k = 0; k <= segments(); ++k) {
    const bool wrap = closed_ && k == segments();
    const double theta = wrap ? 0.0 : knots_[k];
    frame_at(theta, x, t, a);
    const Point tn = t.normalized(), r0 = normals[wrap ? 0 : static_cast<std::size_t>(k)];
    const double psi = rate * theta;
    const Point u = std::cos(psi) * r0 + std::sin(psi) * tn.cross(r0);
    const Point du = -(u.dot(a) / t.squaredNorm()) * t + rate * tn.cross(u);
    for (int c = 0; c < 3; ++c) {
      frame_[static_cast<std::size_t>(k * 6 + c)] = u[c];
      frame_[static_cast<std::size_t>(k * 6 + 3 + c)] = du[c];
    }
  }
}

std::optional<int> WaypointSpline::frame_problem() const {
  if (dimension_ != 3) return std::nullopt;
  const spline::SplineTable s = curve_table();
  constexpr int kSamples = 32;
  for (int k = 0; k < segments(); ++k) {
    for (int i = 0; i <= kSamples; ++i) {
      const double theta = knots_[k] + (knots_[k + 1] - knots_[k]) * i / kSamples;
      double d[12], f[18];
      spline::spline_derivatives<3>(s, k, theta, d);
      if (!spline::spline_frame(s, k, theta, d, f)) return k;
    }
  }
  return std::nullopt;
}

spline::SplineTable WaypointSpline::curve_table() const {
  return spline::SplineTable{segments(),
                             dimension_,
                             closed_,
                             knots_.data(),
                             coefficients_.data(),
                             frame_.empty() ? nullptr : frame_.data(),
                             std::numeric_limits<double>::infinity()};
}

spline::SplineTable WaypointSpline::table() const {
  spline::SplineTable s = curve_table();
  s.tube_radius = tube_radius();
  return s;
}

Eigen::VectorXd WaypointSpline::derivative(double theta, int order) const {
  const spline::SplineTable s = curve_table();
  const double reduced = spline::spline_reduce(s, theta);
  double d[12];
  const int k = spline::spline_segment(s, reduced);
  if (dimension_ == 2) {
    spline::spline_derivatives<2>(s, k, reduced, d);
  } else {
    spline::spline_derivatives<3>(s, k, reduced, d);
  }
  return Eigen::Map<const Eigen::VectorXd>(d + 3 * order, dimension_);
}

double WaypointSpline::curvature(double theta) const {
  const Eigen::VectorXd t = derivative(theta, 1), a = derivative(theta, 2);
  if (dimension_ == 2) return (t.x() * a.y() - t.y() * a.x()) / std::pow(t.squaredNorm(), 1.5);
  return Eigen::Vector3d(t).cross(Eigen::Vector3d(a)).norm() / std::pow(t.squaredNorm(), 1.5);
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
  if (dimension_ == 2) {
    const PathResult r = spline::spline_closest<2>(s, y.data(), theta, 1e-13);
    return r != PathResult::ok ? r : spline::spline_local<2>(s, y.data(), theta, tube, local);
  }
  const PathResult r = spline::spline_closest<3>(s, y.data(), theta, 1e-13);
  return r != PathResult::ok ? r : spline::spline_local<3>(s, y.data(), theta, tube, local);
}

std::optional<double> WaypointSpline::distance(const Eigen::VectorXd& y) const {
  const spline::SplineTable s = curve_table();
  double theta = 0;
  const PathResult r = dimension_ == 2 ? spline::spline_closest<2>(s, y.data(), theta, 1e-13)
                                       : spline::spline_closest<3>(s, y.data(), theta, 1e-13);
  if (r == PathResult::non_finite) return std::nullopt;
  return (y - point(theta)).norm();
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
