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
    EXPECT_NEAR(std::abs(local.lambda), brute_force_distance(s, y), 1e-10);
    // The normal is the tangent turned left: the offset's sign is lambda's.
    EXPECT_NEAR(local.lambda, o, 1e-9);
    EXPECT_NEAR(local.theta, t, 1e-7);
  }
}

TEST(WaypointSplineTest, DerivativesMatchFiniteDifferences) {
  const WaypointSpline s(blob(24), true);
  const spline::SplineTable table = s.table();
  auto local_at = [&](const Eigen::Vector2d& y, double warm) {
    PathLocal l{};
    double theta = warm, d[8];
    int segment = 0;
    EXPECT_EQ(spline::spline_newton(table, y.data(), theta, segment, 50, 1e-15, d), PathResult::ok);
    EXPECT_EQ(spline::spline_local(table, y.data(), theta, d, 1e-3, l), PathResult::ok);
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
      EXPECT_NEAR(l.grad_lambda[i], (plus.lambda - minus.lambda) / (2 * h), 1e-8);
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
    double d[8];
    ASSERT_EQ(spline::spline_newton(table, y.data(), theta, segment, 8, 1e-13, d), PathResult::ok)
        << k;
    PathLocal global{};
    ASSERT_EQ(s.project(y, global), PathResult::ok);
    const double gap = std::abs(theta - global.theta);
    EXPECT_LT(std::min(gap, s.length() - gap), 1e-10) << k;
    ++checked;
  }
  EXPECT_EQ(checked, 3199);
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
  double d[8];
  int segment = 0;
  spline::spline_newton(table, centre.data(), theta, segment, 50, 1e-13, d);
  EXPECT_EQ(spline::spline_local(table, centre.data(), theta, 1e-3, local),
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
  EXPECT_NEAR(local.lambda, (0.3 - 0.1) / std::sqrt(1.25), 1e-12);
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
  EXPECT_EQ(problem({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, false),
            "0: waypoints in three dimensions are not supported yet (p must be 2)");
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
      const double gap = std::remainder(a.pi - b.pi * scale, 2 * M_PI * 0.05);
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
