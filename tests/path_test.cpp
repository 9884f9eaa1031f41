// The waypoint spline and the projection onto it (generator/path, templates/spline_path.inc):
// against exact reference values, brute force and finite differences.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/control/control.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/mechanics/model_validation.hpp"
#include "pfgen/path/waypoint_spline.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using Points = std::vector<std::vector<double>>;

struct ReferenceCase {
  bool closed = false;
  Points waypoints;
  std::vector<std::vector<double>> samples;  // theta, x, y, dx, dy, ddx, ddy
};

std::vector<ReferenceCase> reference_cases() {
  std::ifstream in(testing::source_path("tests/data/spline_reference.txt"));
  std::vector<ReferenceCase> cases;
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    std::vector<double> numbers;
    for (double v; words >> v;) numbers.push_back(v);
    if (kind == "case") {
      cases.emplace_back();
      cases.back().closed = line.find("closed") != std::string::npos;
    } else if (kind == "w") {
      cases.back().waypoints.push_back(numbers);
    } else if (kind == "v") {
      cases.back().samples.push_back(numbers);
    }
  }
  return cases;
}

TEST(WaypointSplineTest, MatchesTheExactSplineAtAndBetweenItsKnots) {
  const std::vector<ReferenceCase> cases = reference_cases();
  ASSERT_EQ(cases.size(), 2u);
  for (const ReferenceCase& c : cases) {
    ASSERT_FALSE(waypoint_problem(c.waypoints, c.closed));
    const WaypointSpline s(c.waypoints, c.closed);
    EXPECT_EQ(s.segments(), static_cast<int>(c.waypoints.size()) - (c.closed ? 0 : 1));
    ASSERT_GE(c.samples.size(), 20u);
    for (const auto& v : c.samples) {
      for (int order = 0; order < 3; ++order) {
        const Eigen::VectorXd d = s.derivative(v[0], order);
        for (int i = 0; i < 2; ++i)
          EXPECT_NEAR(d[i], v[1 + 2 * order + i], 1e-12 * (1 + std::abs(v[1 + 2 * order + i])))
              << (c.closed ? "closed" : "open") << " theta " << v[0] << " order " << order;
      }
    }
  }
  // The closed spline is periodic: the seam is as smooth as any knot.
  const WaypointSpline closed(cases[1].waypoints, true);
  for (int order = 0; order < 3; ++order) {
    const Eigen::VectorXd a = closed.derivative(0.0, order);
    const Eigen::VectorXd b = closed.derivative(closed.length() - 1e-9, order);
    EXPECT_LT((a - b).norm(), 1e-6) << order;
  }
}

// A closed, non-convex outline (a rounded "C"-like blob) for the projection tests.
Points blob(int n) {
  Points p;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * k / n;
    const double r = 1.0 + 0.25 * std::cos(3 * t);
    p.push_back({0.2 + r * std::cos(t), -0.1 + r * std::sin(t)});
  }
  return p;
}

// The distance to the curve by sampling it densely and refining the best sample by golden
// sections: slow and independent of the projection's Newton iteration.
double brute_force_distance(const WaypointSpline& s, const Eigen::Vector2d& y) {
  const int samples = 200000;
  double best = INFINITY, at = 0;
  for (int i = 0; i <= samples; ++i) {
    const double theta = s.length() * i / samples;
    const double d = (s.point(theta) - y).norm();
    if (d < best) best = d, at = theta;
  }
  double a = at - s.length() / samples, b = at + s.length() / samples;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 100; ++i) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if ((s.point(c) - y).norm() < (s.point(d) - y).norm()) {
      b = d;
    } else {
      a = c;
    }
  }
  return (s.point((a + b) / 2) - y).norm();
}

TEST(WaypointSplineTest, SignedDistanceEqualsBruteForce) {
  const WaypointSpline s(blob(24), true);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> theta(0, s.length()), offset(-0.15, 0.15);
  for (int trial = 0; trial < 40; ++trial) {
    const double t = theta(rng);
    const Eigen::Vector2d tangent = s.derivative(t, 1).normalized();
    const Eigen::Vector2d normal(-tangent.y(), tangent.x());
    const double o = offset(rng);
    const Eigen::Vector2d y = s.point(t) + o * normal;
    PathLocal local{};
    ASSERT_EQ(s.project(y, local), PathResult::ok);
    EXPECT_NEAR(std::abs(local.lambda[0]), brute_force_distance(s, y), 1e-10);
    // The normal is the tangent turned left: the offset's sign is lambda's.
    EXPECT_NEAR(local.lambda[0], o, 1e-9);
    EXPECT_NEAR(local.theta, t, 1e-7);
  }
}

TEST(WaypointSplineTest, DerivativesMatchFiniteDifferences) {
  const WaypointSpline s(blob(24), true);
  const spline::SplineTable table = s.table();
  auto local_at = [&](const Eigen::Vector2d& y, double warm) {
    PathLocal l{};
    double theta = warm, d[12];
    int segment = 0;
    EXPECT_EQ(spline::spline_newton<2>(table, y.data(), theta, segment, 50, 1e-15, d),
              PathResult::ok);
    EXPECT_EQ(spline::spline_local<2>(table, y.data(), theta, segment, d, 1e-3, l), PathResult::ok);
    return l;
  };
  const double h = 1e-6;
  for (const double t : {0.3, 1.7, 4.1, 6.0}) {
    const Eigen::Vector2d tangent = s.derivative(t, 1).normalized();
    const Eigen::Vector2d y = s.point(t) + 0.07 * Eigen::Vector2d(-tangent.y(), tangent.x());
    const PathLocal l = local_at(y, t);
    for (int i = 0; i < 2; ++i) {
      Eigen::Vector2d e = Eigen::Vector2d::Zero();
      e[i] = h;
      const PathLocal plus = local_at(y + e, t), minus = local_at(y - e, t);
      EXPECT_NEAR(l.grad_lambda[i], (plus.lambda[0] - minus.lambda[0]) / (2 * h), 1e-8);
      EXPECT_NEAR(l.grad_theta[i], (plus.theta - minus.theta) / (2 * h), 1e-7);
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(l.hess_lambda[i * 2 + j],
                    (plus.grad_lambda[j] - minus.grad_lambda[j]) / (2 * h), 1e-6);
        EXPECT_NEAR(l.hess_theta[i * 2 + j], (plus.grad_theta[j] - minus.grad_theta[j]) / (2 * h),
                    1e-6);
      }
    }
    // The Hessians are symmetric, as second derivatives must be.
    EXPECT_NEAR(l.hess_lambda[1], l.hess_lambda[2], 1e-12);
    EXPECT_NEAR(l.hess_theta[1], l.hess_theta[2], 1e-12);
  }
}

TEST(WaypointSplineTest, WarmStartEqualsGlobalSearchAlongATrajectory) {
  const WaypointSpline s(blob(40), true);
  const spline::SplineTable table = s.table();
  PathLocal start{};
  const Eigen::Vector2d y0 = s.point(0.5) + Eigen::Vector2d(0.01, 0.02);
  ASSERT_EQ(s.project(y0, start), PathResult::ok);
  double theta = start.theta;
  int segment = 0, checked = 0;
  // Twice around, wobbling across the path; a step of 5 mm per control period.
  for (int k = 1; k < 2 * 1600; ++k) {
    const double t = std::fmod(0.5 + 0.005 * k, s.length());
    const Eigen::Vector2d tangent = s.derivative(t, 1).normalized();
    const Eigen::Vector2d y =
        s.point(t) + 0.05 * std::sin(0.01 * k) * Eigen::Vector2d(-tangent.y(), tangent.x());
    double d[12];
    ASSERT_EQ(spline::spline_newton<2>(table, y.data(), theta, segment, 8, 1e-13, d),
              PathResult::ok)
        << k;
    PathLocal global{};
    ASSERT_EQ(s.project(y, global), PathResult::ok);
    const double gap = std::abs(theta - global.theta);
    EXPECT_LT(std::min(gap, s.length() - gap), 1e-10) << k;
    ++checked;
  }
  EXPECT_EQ(checked, 3199);
}

TEST(WaypointSplineTest, AStepAcrossAKnotIsEvaluatedBeforeItIsAccepted) {
  // Halley's error bound is that of one segment's polynomial, and the third derivative of
  // sigma jumps at a knot. From a warm start on one side of every knot to an output whose
  // closest point is just past it, the warm-started projection equals the global search.
  const WaypointSpline s(blob(24), true);
  const spline::SplineTable table = s.table();
  for (int k = 1; k < s.segments(); ++k) {
    const double knot = s.knots()[static_cast<std::size_t>(k)];
    for (const double past : {1e-7, 1e-5, 1e-3}) {
      const Eigen::Vector2d t = s.derivative(knot + past, 1).normalized();
      const Eigen::Vector2d y = s.point(knot + past) + 0.02 * Eigen::Vector2d(-t.y(), t.x());
      double theta = knot - 2 * past, d[12];
      int segment = k - 1;
      ASSERT_EQ(spline::spline_newton<2>(table, y.data(), theta, segment, 16, 1e-13, d),
                PathResult::ok);
      PathLocal warm{}, global{};
      ASSERT_EQ(spline::spline_local<2>(table, y.data(), theta, segment, d, 1e-3, warm),
                PathResult::ok);
      ASSERT_EQ(s.project(y, global), PathResult::ok);
      EXPECT_NEAR(warm.theta, global.theta, 1e-12) << k << " " << past;
      EXPECT_NEAR(warm.lambda[0], global.lambda[0], 1e-14) << k << " " << past;
      EXPECT_NEAR(warm.grad_theta[0], global.grad_theta[0], 1e-10) << k << " " << past;
    }
  }
}

TEST(WaypointSplineTest, TheProjectionRefusesWhereItIsNotSmooth) {
  const WaypointSpline s(blob(24), true);
  PathLocal local{};
  // The centre of curvature of a point of largest curvature, and beyond it.
  double at = 0;
  const double radius = s.min_radius(&at);
  EXPECT_GT(radius, 0.05);
  const Eigen::Vector2d t = s.derivative(at, 1).normalized();
  const Eigen::Vector2d n(-t.y(), t.x());
  const double side = s.curvature(at) > 0 ? 1 : -1;
  double theta = at;
  const spline::SplineTable table = s.table();
  const Eigen::Vector2d centre = s.point(at) + side * radius * n;
  double d[12];
  int segment = 0;
  spline::spline_newton<2>(table, centre.data(), theta, segment, 50, 1e-13, d);
  EXPECT_EQ(spline::spline_local<2>(table, centre.data(), theta, 1e-3, local),
            PathResult::outside_tube);
  const Eigen::Vector2d nan(NAN, 0.0);
  EXPECT_EQ(s.project(nan, local), PathResult::non_finite);
  // An open path: beyond its first end, the closest point is the end itself.
  Points open = blob(24);
  open.resize(12);
  const WaypointSpline o(open, false);
  const Eigen::VectorXd end = o.point(0), tangent = o.derivative(0, 1).normalized();
  const Eigen::Vector2d beyond = end - 0.1 * tangent;
  EXPECT_EQ(o.project(beyond, local), PathResult::beyond_end);
}

TEST(WaypointSplineTest, AStraightPathHasAFiniteTubeAndExactDistances) {
  // Collinear points: no curvature anywhere, so the tube is bounded only by the length.
  const WaypointSpline s({{0, 0}, {0.1, 0.05}, {0.3, 0.15}, {0.4, 0.2}}, false);
  EXPECT_DOUBLE_EQ(s.tube_radius(), 10 * s.length());
  PathLocal local{};
  ASSERT_EQ(s.project(Eigen::Vector2d(0.2, 0.3), local), PathResult::ok);
  // The distance of (0.2, 0.3) to the line y = x / 2, on its left.
  EXPECT_NEAR(local.lambda[0], (0.3 - 0.1) / std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(local.hess_lambda[0], 0.0, 1e-12);
}

TEST(WaypointSplineTest, ACircleIsInterpolatedToFourthOrder) {
  // The largest distance of the spline from the circle it samples, for n = 16, 32, 64: the
  // error of a cubic spline falls as h^4, 16 times for each halving.
  std::vector<double> errors;
  for (const int n : {16, 32, 64}) {
    Points p;
    for (int k = 0; k < n; ++k)
      p.push_back({0.3 * std::cos(2 * M_PI * k / n), 0.3 * std::sin(2 * M_PI * k / n)});
    const WaypointSpline s(p, true);
    double worst = 0;
    for (int i = 0; i < 4000; ++i)
      worst = std::max(worst, std::abs(s.point(s.length() * i / 4000).norm() - 0.3));
    errors.push_back(worst);
  }
  EXPECT_LT(errors[0], 2e-5);
  EXPECT_GT(errors[0] / errors[1], 13.0);
  EXPECT_GT(errors[1] / errors[2], 13.0);
}

TEST(WaypointSplineTest, BadWaypointsAreNamed) {
  auto problem = [](const Points& p, bool closed) {
    const auto r = waypoint_problem(p, closed);
    return r ? std::to_string(r->index) + ": " + r->message : std::string("none");
  };
  const Points square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_EQ(problem(square, true), "none");
  EXPECT_EQ(problem({{0, 0}, {1, 0}, {1, 1}}, false),
            "0: a path needs at least 4 waypoints, not 3");
  EXPECT_EQ(problem({{0, 0}, {1, 0}, {1, NAN}, {0, 1}}, false), "2: waypoint 3 is not finite");
  EXPECT_EQ(problem({{0, 0}, {1, 0}, {1, 0}, {0, 1}}, false), "2: waypoint 3 repeats waypoint 2");
  EXPECT_EQ(problem({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}}, true),
            "0: the last waypoint repeats the first: a closed path joins them itself (leave out "
            "point 5)");
  EXPECT_EQ(problem({{0, 0}, {1, 0}, {1}, {0, 1}}, false), "2: waypoint 3 has 1 numbers, not 2");
  EXPECT_EQ(problem({{0, 0, 0}, {1, 0, 0}, {1, 1}, {0, 1, 0}}, false),
            "2: waypoint 3 has 2 numbers, not 3");
  // A bow tie crosses itself; as an open path it is allowed.
  const Points bow = {{0, 0}, {1, 1}, {1, 0}, {0, 1}};
  EXPECT_EQ(problem(bow, true),
            "2: the closed path crosses itself: the segment from waypoint 1 meets the one from "
            "waypoint 3");
  EXPECT_EQ(problem(bow, false), "none");
  Points many(kMaxWaypoints + 1, {0, 0});
  EXPECT_EQ(problem(many, false),
            "10000: 10001 waypoints are more than the 10000 pfgen emits (thin the path out)");
}

// ---- paths in space (p = 3) ----------------------------------------------------------------

// A seam over a saddle (open) and a wavy loop (closed), in metres.
Points saddle_seam() {
  Points p;
  for (int k = 0; k < 28; ++k) {
    const double phi = k * M_PI / 18;
    p.push_back(
        {0.5 + 0.1 * std::cos(phi), 0.1 + 0.1 * std::sin(phi), 0.3 + 0.02 * std::sin(2 * phi)});
  }
  return p;
}

Points wavy_loop() {
  Points p;
  for (int k = 0; k < 30; ++k) {
    const double phi = 2 * M_PI * k / 30;
    p.push_back({0.2 * std::cos(phi) + 0.03 * std::cos(3 * phi), 0.15 * std::sin(phi),
                 0.05 * std::sin(3 * phi) + 0.02 * std::cos(phi)});
  }
  return p;
}

// The frame (spline_frame) at theta: n1, n2 and their derivatives, f[(order * 2 + i) * 3].
std::array<double, 18> frame_at(const WaypointSpline& s, double theta) {
  const spline::SplineTable table = s.table();
  const double t = spline::spline_reduce(table, theta);
  const int k = spline::spline_segment(table, t);
  double d[12];
  std::array<double, 18> f{};
  spline::spline_derivatives<3>(table, k, t, d);
  EXPECT_TRUE(spline::spline_frame(table, k, t, d, f.data()));
  return f;
}

Eigen::Vector3d column(const std::array<double, 18>& f, int order, int i) {
  return Eigen::Vector3d(f[(order * 2 + i) * 3], f[(order * 2 + i) * 3 + 1],
                         f[(order * 2 + i) * 3 + 2]);
}

TEST(SpacePathTest, TheFrameIsOrthonormalSmoothAndHardlyTurnsAboutTheTangent) {
  for (const bool closed : {false, true}) {
    SCOPED_TRACE(closed ? "closed" : "open");
    const WaypointSpline s(closed ? wavy_loop() : saddle_seam(), closed);
    ASSERT_FALSE(s.frame_problem());
    const double h = 1e-6;
    double worst_twist = 0;
    for (int i = 0; i <= 400; ++i) {
      // Off the knots, where the second derivative jumps (as sigma''' does).
      const double theta = s.length() * (0.0005 + 0.999 * (i + 0.37) / 401);
      const auto f = frame_at(s, theta), plus = frame_at(s, theta + h),
                 minus = frame_at(s, theta - h);
      const Eigen::Vector3d t = s.derivative(theta, 1);
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector3d n = column(f, 0, k);
        EXPECT_NEAR(n.norm(), 1.0, 1e-12);
        EXPECT_NEAR(n.dot(t), 0.0, 1e-12);
        // The first and second derivatives against central differences.
        EXPECT_LT((column(f, 1, k) - (column(plus, 0, k) - column(minus, 0, k)) / (2 * h)).norm(),
                  1e-7)
            << theta;
        EXPECT_LT((column(f, 2, k) - (column(plus, 1, k) - column(minus, 1, k)) / (2 * h)).norm(),
                  1e-5);
      }
      EXPECT_NEAR(column(f, 0, 0).dot(column(f, 0, 1)), 0.0, 1e-12);
      // n2 = t x n1 / |t|: a right-handed frame (t, n1, n2).
      EXPECT_NEAR(t.normalized().cross(column(f, 0, 0)).dot(column(f, 0, 1)), 1.0, 1e-12);
      // Rotation about the tangent per unit length, n2 . n1'.
      worst_twist = std::max(worst_twist, std::abs(column(f, 0, 1).dot(column(f, 1, 0))));
    }
    // Open: only the interpolation between the rotation-minimizing knots turns it. Closed:
    // also the holonomy spread over the loop.
    EXPECT_LT(worst_twist, closed ? 0.2 : 0.03);
    // At the knots, from either side, the frame and its derivative are the same (C1); a
    // closed path's frame closes.
    for (int k = 1; k <= s.segments() - (closed ? 0 : 1); ++k) {
      const double at = s.knots()[static_cast<std::size_t>(k)];
      const auto left = frame_at(s, at - 1e-12), right = frame_at(s, at + 1e-12);
      for (int order = 0; order < 2; ++order) {
        for (int i = 0; i < 2; ++i)
          EXPECT_LT((column(left, order, i) - column(right, order, i)).norm(), 1e-8) << k;
      }
    }
  }
}

TEST(SpacePathTest, ProjectionAndDerivativesMatchOffsetsAndFiniteDifferences) {
  for (const bool closed : {false, true}) {
    SCOPED_TRACE(closed ? "closed" : "open");
    const WaypointSpline s(closed ? wavy_loop() : saddle_seam(), closed);
    auto local_at = [&](const Eigen::Vector3d& y) {
      PathLocal l{};
      EXPECT_EQ(s.project(y, l), PathResult::ok);
      return l;
    };
    const double h = 1e-6;
    for (const double fraction : {0.11, 0.37, 0.52, 0.83}) {
      const double theta = fraction * s.length();
      const auto f = frame_at(s, theta);
      const double o1 = 0.012, o2 = -0.007;
      const Eigen::Vector3d y = s.point(theta) + o1 * column(f, 0, 0) + o2 * column(f, 0, 1);
      const PathLocal l = local_at(y);
      // The offsets along the normals are lambda; theta* is where they were taken.
      EXPECT_NEAR(l.lambda[0], o1, 1e-12);
      EXPECT_NEAR(l.lambda[1], o2, 1e-12);
      EXPECT_NEAR(l.theta, theta, 1e-11);
      for (int i = 0; i < 3; ++i) {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        e[i] = h;
        const PathLocal plus = local_at(y + e), minus = local_at(y - e);
        EXPECT_NEAR(l.grad_theta[i], (plus.theta - minus.theta) / (2 * h), 1e-7);
        for (int j = 0; j < 3; ++j)
          EXPECT_NEAR(l.hess_theta[i * 3 + j], (plus.grad_theta[j] - minus.grad_theta[j]) / (2 * h),
                      1e-5);
        for (int k = 0; k < 2; ++k) {
          EXPECT_NEAR(l.grad_lambda[k * 3 + i], (plus.lambda[k] - minus.lambda[k]) / (2 * h), 1e-8);
          for (int j = 0; j < 3; ++j)
            EXPECT_NEAR(l.hess_lambda[k * 9 + i * 3 + j],
                        (plus.grad_lambda[k * 3 + j] - minus.grad_lambda[k * 3 + j]) / (2 * h),
                        1e-5);
        }
      }
      for (int k = 0; k < 2; ++k) {
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < i; ++j)
            EXPECT_NEAR(l.hess_lambda[k * 9 + i * 3 + j], l.hess_lambda[k * 9 + j * 3 + i], 1e-9);
        }
      }
      // The distance against dense sampling.
      double best = INFINITY;
      for (int i = 0; i <= 100000; ++i)
        best = std::min(best, (s.point(s.length() * i / 100000) - y).norm());
      EXPECT_NEAR(std::hypot(l.lambda[0], l.lambda[1]), best, 1e-8);
      EXPECT_LE(std::hypot(l.lambda[0], l.lambda[1]), best + 1e-15);
    }
  }
}

TEST(SpacePathTest, APlanarPathInSpaceProjectsAsInThePlane) {
  // The blob at height 0.3: its frame's first normal is the plane's normal z exactly (the
  // world axis least aligned with the tangent, and rotation-minimizing for a plane curve),
  // so lambda = (height above the plane, minus the planar signed distance).
  const Points flat = blob(24);
  Points raised;
  for (const auto& w : flat) raised.push_back({w[0], w[1], 0.3});
  const WaypointSpline plane(flat, true), space(raised, true);
  EXPECT_NEAR(space.tube_radius(), plane.tube_radius(), 1e-12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> where(-0.3, 0.3), up(-0.05, 0.05);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Vector2d y2(where(rng), where(rng));
    const Eigen::Vector3d y3(y2.x(), y2.y(), 0.3 + up(rng));
    PathLocal l2{}, l3{};
    const PathResult r2 = plane.project(y2, l2);
    ASSERT_EQ(space.project(y3, l3), r2) << trial;
    if (r2 != PathResult::ok) continue;
    EXPECT_NEAR(l3.theta, l2.theta, 1e-10);
    EXPECT_NEAR(l3.lambda[0], y3.z() - 0.3, 1e-12);
    EXPECT_NEAR(l3.lambda[1], -l2.lambda[0], 1e-10);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(l3.grad_lambda[3 + i], -l2.grad_lambda[i], 1e-10);
      for (int j = 0; j < 2; ++j)
        EXPECT_NEAR(l3.hess_lambda[9 + i * 3 + j], -l2.hess_lambda[i * 2 + j], 1e-8);
    }
    EXPECT_NEAR(l3.grad_lambda[2], 1.0, 1e-12);
  }
}

TEST(SpacePathTest, BadSpacePathsAreNamed) {
  auto problem = [](const Points& p, bool closed) {
    const auto r = waypoint_problem(p, closed);
    return r ? std::to_string(r->index) + ": " + r->message : std::string("none");
  };
  // A closed polygon in space whose segments 1 and 3 cross at (0.5, 0.5, 0).
  EXPECT_EQ(problem({{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0.5, 1}}, true),
            "2: the closed path crosses itself: the segment from waypoint 1 meets the one from "
            "waypoint 3");
  // Lifted out of the plane, they pass each other: allowed.
  EXPECT_EQ(problem({{0, 0, 0}, {1, 1, 0}, {1, 0, 0.1}, {0, 1, 0.1}, {0, 0.5, 1}}, true), "none");
  EXPECT_EQ(problem({{0, 0, 0, 0}, {1, 0, 0, 0}, {1, 1, 0, 0}, {0, 1, 0, 0}}, false),
            "0: waypoints are points in the plane or in space (2 or 3 outputs), not 4");
  // A U-turn within one segment, in the plane of the frame's first normal, and one out of
  // it: the normal interpolated between the knots stays well away from the tangent (the
  // loader's frame_problem refusal is a guard, not a limit met in practice).
  for (const Points& hairpin : {Points{{0, 0, 0}, {1, 0, 0}, {1, 0, 0.01}, {0, 0, 0.01}},
                                Points{{0, 0, 0}, {1, 0, 0}, {1.02, 0.01, 0}, {0, 0.02, 0.5}}}) {
    EXPECT_FALSE(waypoint_problem(hairpin, false));
    EXPECT_FALSE(WaypointSpline(hairpin, false).frame_problem());
  }
}

// ---- a model on a waypoint path against the same path given analytically ---------------

// The five-bar (models/five_bar.toml) with its circle given by an expression, lambda the
// signed distance r - |y| (positive inside, the left of the counter-clockwise circle), or
// by `n` waypoints on it.
struct FiveBar {
  Model model;
  Mechanics mechanics;
  ControlQuantities control;
  std::unique_ptr<Evaluator> evaluator;
};

std::unique_ptr<FiveBar> five_bar_on_circle(int n) {
  std::string text = testing::read_file(testing::source_path("models/five_bar.toml"));
  const std::string path = "constraint = [\"y1^2 + y2^2 - r^2\"]";
  const std::size_t at = text.find(path);
  const std::size_t end = text.find("closed = true", at);
  std::string replacement;
  if (n == 0) {
    replacement =
        "constraint = [\"r - sqrt(y1^2 + y2^2)\"]\nprojection = \"r*atan2(y2, y1)\"\n"
        "curve = [\"r*cos(theta/r)\", \"r*sin(theta/r)\"]\ninterval = [0, \"2*Pi*r\"]\n";
  } else {
    replacement = "waypoints = [";
    for (int k = 0; k < n; ++k) {
      replacement += fmt::format("[{:.17g}, {:.17g}], ", 0.05 * std::cos(2 * M_PI * k / n),
                                 0.05 * std::sin(2 * M_PI * k / n));
    }
    replacement += "]\n";
  }
  text.replace(at, end - at, replacement);
  auto d = std::make_unique<FiveBar>();
  d->model = load_valid_model_from_string(text, "five_bar_circle.toml");
  d->mechanics = derive_mechanics(d->model);
  d->control = derive_control(d->model);
  d->evaluator = std::make_unique<Evaluator>(d->model, d->mechanics, d->control);
  return d;
}

// q with h(q) = y, by Gauss-Newton from the circle model's seed side.
Eigen::VectorXd configuration_at(const Evaluator& ev, const Eigen::Vector2d& target) {
  Eigen::VectorXd q(2);
  q << 1.5708, 3.1416;
  for (int it = 0; it < 50; ++it) {
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    ev.kinematics(q, y, dh);
    q -= dh.colPivHouseholderQr().solve(y - target);
  }
  return q;
}

TEST(WaypointModelTest, ASplineThroughTheCircleConvergesToTheAnalyticModel) {
  const auto exact = five_bar_on_circle(0);
  // States near the circle, off it by up to 3 mm, moving.
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> states;
  for (int k = 0; k < 12; ++k) {
    const double angle = 0.37 + 2 * M_PI * k / 12, radius = 0.05 + 0.003 * std::sin(3.0 * k);
    Eigen::VectorXd dq(2);
    dq << 0.4 * std::cos(k), -0.3 * std::sin(2.0 * k);
    states.emplace_back(
        configuration_at(*exact->evaluator,
                         radius * Eigen::Vector2d(std::cos(angle), std::sin(angle))),
        dq);
  }
  // Largest differences of lambda, L_f lambda, L_f^2 lambda, the decoupling matrix, and of
  // pi scaled to the circle's length (chord length runs short of arc length by O(h^2)).
  std::vector<std::array<double, 5>> errors;
  for (const int n : {16, 32, 64}) {
    const auto w = five_bar_on_circle(n);
    const double scale = 2 * M_PI * 0.05 / w->evaluator->spline()->length();
    std::array<double, 5> e{};
    for (const auto& [q, dq] : states) {
      const Evaluation a = exact->evaluator->evaluate(q, dq);
      const Evaluation b = w->evaluator->evaluate(q, dq);
      ASSERT_EQ(b.path, PathResult::ok);
      e[0] = std::max(e[0], std::abs(a.lambda[0] - b.lambda[0]));
      e[1] = std::max(e[1], std::abs(a.Lf_lambda[0] - b.Lf_lambda[0]));
      e[2] = std::max(e[2], std::abs(a.Lf2_lambda[0] - b.Lf2_lambda[0]));
      Eigen::MatrixXd da(2, 2), db(2, 2);
      da << a.LgLf_lambda, a.LgLf_pi;
      db << b.LgLf_lambda, b.LgLf_pi * scale;
      e[3] = std::max(e[3], (da - db).cwiseAbs().maxCoeff());
      const double gap = std::remainder(a.pi[0] - b.pi[0] * scale, 2 * M_PI * 0.05);
      e[4] = std::max(e[4], std::abs(gap));
    }
    errors.push_back(e);
    std::printf(
        "n = %2d: |d lambda| %.3e  |d Lf lambda| %.3e  |d Lf2 lambda| %.3e  |d D| %.3e  "
        "|d pi| %.3e\n",
        n, e[0], e[1], e[2], e[3], e[4]);
  }
  // The interpolation error of a cubic spline falls as h^4 for its points and h^3 for its
  // tangent (and h^2 for its curvature). Measured (n = 16, 32, 64): lambda 2.9e-6, 1.9e-7,
  // 1.2e-8 m (h^4: x15.3, x16.3); pi 1.9e-6, 1.9e-7, 2.0e-8 m (x9.9, x9.3, about h^3.3: the
  // chord length is not the arc length inside a segment); L_f lambda and D, which need the
  // tangent, x5.3 to x6.6 and x6.2, x4.3; L_f^2 lambda, which needs the curvature, x7.2, x9.9.
  EXPECT_LT(errors[0][0], 4e-6);
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(errors[i][0] / errors[i + 1][0], 13.0) << i;
    EXPECT_GT(errors[i][4] / errors[i + 1][4], 8.0) << i;
    EXPECT_GT(errors[i][1] / errors[i + 1][1], 4.0) << i;
    EXPECT_GT(errors[i][3] / errors[i + 1][3], 3.5) << i;
    EXPECT_GT(errors[i][2] / errors[i + 1][2], 4.0) << i;
  }
  EXPECT_LT(errors[2][0], 2e-8);
  EXPECT_LT(errors[2][3], 1e-3);
}

}  // namespace
}  // namespace pfgen
