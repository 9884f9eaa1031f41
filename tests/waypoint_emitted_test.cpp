// The emitted API of a waypoint path (docs/paths.md, docs/generated-api.md) on the committed
// generated/five_bar_waypoints: PathState warm starts equal the global search, failures are
// Status values with zeroed outputs, and the state is left alone when they happen.
#include <gtest/gtest.h>

#include <cmath>

#include "five_bar_waypoints.hpp"
#include "pfgen/path/waypoint_spline.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

namespace fb = five_bar_waypoints;

// A state whose output is sigma(theta) + offset * n (n the left normal), moving along.
void state_near(const fb::Params& p, double theta, double offset, double* x) {
  double y[2], t[2];
  ASSERT_TRUE(fb::path_point(p, theta, y));
  ASSERT_TRUE(fb::path_tangent(p, theta, t));
  const double norm = std::hypot(t[0], t[1]);
  const double target[2] = {y[0] - offset * t[1] / norm, y[1] + offset * t[0] / norm};
  double q[2] = {1.5708, 3.1416};
  for (int it = 0; it < 60; ++it) {
    double h[2], j[4];
    fb::output(p, q, h);
    fb::output_jacobian(p, q, j);
    const double det = j[0] * j[3] - j[1] * j[2];
    const double e0 = h[0] - target[0], e1 = h[1] - target[1];
    q[0] -= (j[3] * e0 - j[1] * e1) / det;
    q[1] -= (-j[2] * e0 + j[0] * e1) / det;
  }
  x[0] = q[0];
  x[1] = q[1];
  x[2] = 0.3 * std::cos(theta * 40);
  x[3] = -0.2 * std::sin(theta * 30);
}

TEST(WaypointEmittedTest, TheConstantsDescribeTheSpline) {
  EXPECT_TRUE(fb::kWaypointPath);
  EXPECT_EQ(fb::kPathSegments, 36);
  EXPECT_TRUE(fb::kPathClosed);
  EXPECT_TRUE(fb::kHasCurve);
  EXPECT_EQ(fb::kTangential, 2);
  double interval[2];
  ASSERT_TRUE(fb::path_interval(fb::Params{}, interval));
  EXPECT_EQ(interval[0], 0.0);
  // The spline fitted by pfgen now has the same length as the committed tables.
  const Model m = testing::derive("models/five_bar_waypoints.toml").model;
  EXPECT_NEAR(interval[1], WaypointSpline(m.waypoints->points, true).length(), 1e-15);
}

TEST(WaypointEmittedTest, WarmStartedFunctionsEqualTheGlobalSearchAlongATrajectory) {
  const fb::Params p;
  double x[4];
  state_near(p, 0.01, 0.002, x);
  double y[2];
  ASSERT_EQ(fb::output(p, x, y), fb::Status::ok);
  fb::PathState s{};
  ASSERT_EQ(fb::init_path_state(p, y, s), fb::Status::ok);
  EXPECT_NEAR(s.theta, 0.01, 2e-3);
  int steps = 0;
  double length[2];
  fb::path_interval(p, length);
  // Twice around in steps of 2 mm, wobbling across the path.
  for (double theta = 0.01; theta < 2 * length[1]; theta += 0.002, ++steps) {
    state_near(p, std::fmod(theta, length[1]), 0.003 * std::sin(theta * 50), x);
    const double v[2] = {0.3, -0.2};
    double u_warm[2], u_global[2], xi_warm[2], xi_global[2], eta_warm[2], eta_global[2];
    ASSERT_EQ(fb::feedback(p, s, x, v, u_warm), fb::Status::ok) << theta;
    ASSERT_EQ(fb::feedback(p, x, v, u_global), fb::Status::ok);
    ASSERT_EQ(fb::transversal_coordinates(p, s, x, xi_warm), fb::Status::ok);
    ASSERT_EQ(fb::transversal_coordinates(p, x, xi_global), fb::Status::ok);
    ASSERT_EQ(fb::tangential_coordinates(p, s, x, eta_warm), fb::Status::ok);
    ASSERT_EQ(fb::tangential_coordinates(p, x, eta_global), fb::Status::ok);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(u_warm[i], u_global[i], 1e-9 * (1 + std::abs(u_global[i])));
      EXPECT_NEAR(xi_warm[i], xi_global[i], 1e-12);
    }
    const double gap = std::abs(eta_warm[0] - eta_global[0]);
    EXPECT_LT(std::min(gap, length[1] - gap), 1e-12);
    EXPECT_NEAR(eta_warm[1], eta_global[1], 1e-12);
    // The state follows the output: its segment holds theta.
    EXPECT_GE(s.segment, 0);
    EXPECT_LT(s.segment, fb::kPathSegments);
  }
  EXPECT_GT(steps, 250);
}

TEST(WaypointEmittedTest, FailuresAreStatusesWithZeroOutputsAndAnUnchangedState) {
  const fb::Params p;
  double x[4];
  state_near(p, 0.02, 0.0, x);
  double y[2];
  fb::output(p, x, y);
  fb::PathState s{};
  ASSERT_EQ(fb::init_path_state(p, y, s), fb::Status::ok);
  const fb::PathState before = s;
  double xi[2] = {1, 1}, u[2] = {1, 1};
  const double v[2] = {0, 0};
  // NaN in the state.
  double bad[4] = {x[0], NAN, x[2], x[3]};
  EXPECT_EQ(fb::transversal_coordinates(p, s, bad, xi), fb::Status::non_finite_input);
  EXPECT_EQ(xi[0], 0.0);
  EXPECT_EQ(xi[1], 0.0);
  // A warm start that is not finite.
  fb::PathState nan_state{NAN, 0};
  EXPECT_EQ(fb::feedback(p, nan_state, x, v, u), fb::Status::non_finite_input);
  EXPECT_EQ(u[0], 0.0);
  // A jump across the clover, half a lap from the warm start: Newton's method from there
  // finds a local closest point on the first leaf, 6.7 cm away, which is outside the tube of
  // unique projection and so refused (it is not the closest point).
  double length[2];
  fb::path_interval(p, length);
  double far[4];
  state_near(p, 0.02 + length[1] / 2, 0.0, far);
  EXPECT_EQ(fb::transversal_coordinates(p, s, far, xi), fb::Status::outside_path_tube);
  EXPECT_EQ(xi[0], 0.0);
  EXPECT_EQ(s.theta, before.theta);
  EXPECT_EQ(s.segment, before.segment);
  // The output at twice the radius of curvature inside the tip of a leaf (theta = 0, the
  // waypoint (0.05, 0)): past the centre of curvature, no smooth projection.
  double inside[4];
  state_near(p, 0.0, 0.0, inside);
  fb::PathState tip{0.0, 0};
  const Model m = testing::derive("models/five_bar_waypoints.toml").model;
  const WaypointSpline spline(m.waypoints->points, true);
  const double radius = 1 / std::abs(spline.curvature(0.0));
  ASSERT_LT(radius, 0.03);
  state_near(p, 0.0, 2 * radius, inside);
  EXPECT_EQ(fb::feedback(p, tip, inside, v, u), fb::Status::outside_path_tube);
  EXPECT_EQ(u[0], 0.0);
  EXPECT_EQ(u[1], 0.0);
  // init_path_state on a NaN output zeroes the state.
  const double nan_y[2] = {NAN, 0.0};
  fb::PathState fresh{1.0, 3};
  EXPECT_EQ(fb::init_path_state(p, nan_y, fresh), fb::Status::non_finite_input);
  EXPECT_EQ(fresh.theta, 0.0);
  EXPECT_EQ(fresh.segment, 0);
}

}  // namespace
}  // namespace pfgen
