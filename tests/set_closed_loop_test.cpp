// Issue 19, sets of dimension c > 1 in closed loop (docs/sets.md): the emitted feedback of
// the spatial arm on its sphere and of the UR5 on its table plane, run by the runtime with
// the scenarios of models/scenarios/: lambda stays at zero, each component of pi goes where
// its own law takes it, a velocity field (spiral) and a raster move the output over the set.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "model_scenarios.hpp"
#include "pfgen/runtime/closed_loop.hpp"
#include "pfgen/runtime/model_adapter.hpp"
#include "spatial_arm_sphere.hpp"
#if !PFGEN_SANITIZE
#include "ur5_table.hpp"
#endif

// At global scope (the adapter adds a using-directive to the model's namespace).
PFGEN_RUNTIME_MODEL(spatial_arm_sphere);
#if !PFGEN_SANITIZE
PFGEN_RUNTIME_MODEL(ur5_table);
#endif

namespace pfgen {
namespace {

using runtime::Sample;
using runtime::Scenario;

template <class M>
Scenario scenario(const std::string& name) {
  return testing::model_scenario<M>(name);
}

template <class M>
std::vector<Sample> simulate(const Scenario& s, runtime::Summary& summary) {
  runtime::Simulation<M> sim(s, typename M::Params{});
  std::vector<Sample> samples;
  summary = sim.run(&samples);
  EXPECT_TRUE(summary.ok()) << (summary.failure ? summary.failure->reason : "");
  return samples;
}

TEST(SetClosedLoopTest, TheEmittedCodeHasTheDimensionsOfASet) {
  // p = 3, c = 2: lambda has one component, pi two; the feedback linearizes all three.
  EXPECT_EQ(spatial_arm_sphere::kSetDimension, 2);
  EXPECT_EQ(spatial_arm_sphere::kTransversal, 2);
  EXPECT_EQ(spatial_arm_sphere::kTangential, 4);
  EXPECT_EQ(spatial_arm_sphere::kFeedbackRows, 3);
  EXPECT_TRUE(spatial_arm_sphere::kSetClosed[0]);
  EXPECT_FALSE(spatial_arm_sphere::kSetClosed[1]);
  // sigma(u, v) and its Jacobian: a point of the equator and the tangents along it.
  const spatial_arm_sphere::Params p{};
  const double theta[2] = {0.0, 0.5 * M_PI * p.R};
  double y[3], dy[6], interval[4];
  ASSERT_TRUE(spatial_arm_sphere::path_point(p, theta, y));
  ASSERT_TRUE(spatial_arm_sphere::path_tangent(p, theta, dy));
  ASSERT_TRUE(spatial_arm_sphere::path_interval(p, interval));
  EXPECT_NEAR(y[0], p.R, 1e-15);
  EXPECT_NEAR(y[2], 0.0, 1e-15);
  EXPECT_NEAR(dy[1 * 2 + 0], 1.0, 1e-15);   // d y2 / du = cos(u/R) sin(v/R)
  EXPECT_NEAR(dy[2 * 2 + 1], -1.0, 1e-15);  // d y3 / dv = -sin(v/R)
  EXPECT_NEAR(interval[1], 2 * M_PI * p.R, 1e-15);
  EXPECT_NEAR(interval[2], 0.3 * p.R, 1e-15);
  // A theta that is not finite: false and zeros, never NaN.
  const double bad[2] = {NAN, 0.0};
  EXPECT_FALSE(spatial_arm_sphere::path_point(p, bad, y));
  EXPECT_EQ(y[0], 0.0);
}

TEST(SetClosedLoopTest, EachComponentOfPiGoesToItsOwnPosition) {
  runtime::Summary summary;
  const Scenario s = scenario<spatial_arm_sphere_model>("position");
  const std::vector<Sample> samples = simulate<spatial_arm_sphere_model>(s, summary);
  const double radius = spatial_arm_sphere::Params{}.R;
  double off_sphere = 0.0;
  for (const Sample& x : samples)
    off_sphere =
        std::max(off_sphere, std::abs(Eigen::Vector3d(x.y[0], x.y[1], x.y[2]).norm() - radius));
  // Started on the sphere, the tip stays on it while it moves 0.9 and 0.3 m of arc.
  EXPECT_LT(off_sphere, 1e-12);
  EXPECT_LT(summary.max_abs_lambda, 1e-12);
  const Sample& last = samples.back();
  EXPECT_NEAR(last.eta[0], 1.2, 1e-5);  // pi1, its reference
  EXPECT_NEAR(last.eta[2], 0.9, 1e-5);  // pi2
  EXPECT_LT(*summary.final_tangential_error, 1e-5);
  // Each component is its own double integrator under v = -kp e - kd e' with kp = 16,
  // kd = 8 (a double pole at -4): after 1 s, e(1) = e0 (1 + 4) e^-4 of the start's error.
  for (const Sample& x : samples) {
    if (std::abs(x.t - 1.0) > 1e-9) continue;
    EXPECT_NEAR(x.eta[0] - 1.2, -0.9 * 5 * std::exp(-4.0), 1e-6);
    EXPECT_NEAR(x.eta[2] - 0.9, 0.3 * 5 * std::exp(-4.0), 1e-6);
  }
}

TEST(SetClosedLoopTest, ASpiralFieldMovesTheTipAlongASpiralOnTheSphere) {
  runtime::Summary summary;
  const Scenario s = scenario<spatial_arm_sphere_model>("spiral");
  const std::vector<Sample> samples = simulate<spatial_arm_sphere_model>(s, summary);
  // Started about 5 mm outside the sphere, lambda decays; then the tip stays on it.
  EXPECT_GT(std::abs(samples.front().xi[0]), 5e-3);
  EXPECT_LT(summary.max_abs_lambda, 1e-6);
  // The field: pitch 0.04 around (0.9, 1.0) at 0.1 m/s. After a second, the speed is the
  // field's and the radius grows by one pitch per turn: r = r0 + pitch phi / (2 pi).
  const double pitch = 0.04, speed = 0.1;
  double phi = 0.0, previous = NAN, r_first = NAN, phi_first = 0.0, r_last = 0.0;
  for (const Sample& x : samples) {
    const double dx = x.eta[0] - 0.9, dy = x.eta[2] - 1.0;
    const double angle = std::atan2(dy, dx);
    if (!std::isnan(previous)) phi += std::remainder(angle - previous, 2 * M_PI);
    previous = angle;
    if (x.t < 1.0) continue;
    EXPECT_NEAR(std::hypot(x.eta[1], x.eta[3]), speed, 2e-3) << x.t;
    if (std::isnan(r_first)) {
      r_first = std::hypot(dx, dy);
      phi_first = phi;
    }
    r_last = std::hypot(dx, dy);
  }
  EXPECT_GT(phi - phi_first, 2 * M_PI);  // more than a turn after the first second
  EXPECT_NEAR(r_last - r_first, pitch * (phi - phi_first) / (2 * M_PI), 2e-4);
}

// The radius of the Archimedean spiral r = a phi (a = pitch / 2 pi) after an arc length s
// from its centre: s(phi) = a/2 (phi sqrt(1 + phi^2) + asinh(phi)), solved by bisection.
double spiral_radius(double pitch, double s) {
  const double a = pitch / (2 * M_PI);
  double lo = 0.0, hi = 1e4;
  for (int it = 0; it < 200; ++it) {
    const double phi = 0.5 * (lo + hi);
    (a / 2 * (phi * std::sqrt(1 + phi * phi) + std::asinh(phi)) < s ? lo : hi) = phi;
  }
  return a * 0.5 * (lo + hi);
}

// pi - centre, the azimuth wrapped to its nearest copy (the sphere's u is closed).
double radius_from(const Sample& x, double u0, double v0, double period) {
  double du = x.eta[0] - u0;
  du -= period * std::round(du / period);
  return std::hypot(du, x.eta[2] - v0);
}

TEST(SetClosedLoopTest, ASpiralAcrossTheSeamOfAClosedParameterStaysASpiral) {
  // Centred at u = 1.8 m of arc, next to the azimuth's seam at pi R = 1.885 m where pi1 jumps
  // by the period 2 pi R: the field measures from the centre's nearest copy, so the tip goes
  // on along the spiral across the seam (twice in 14 s).
  Scenario s = scenario<spatial_arm_sphere_model>("spiral");
  s.duration = 14.0;
  s.start_offset.clear();
  s.start_theta = 1.80;
  s.start_parameters = {1.80, 1.21};
  s.ik_seed = {3.0, -0.8, -1.7};
  s.field.centre[0] = 1.80;
  s.field.centre[1] = 1.2;
  runtime::Summary summary;
  const std::vector<Sample> samples = simulate<spatial_arm_sphere_model>(s, summary);
  const double period = 2 * M_PI * spatial_arm_sphere::Params{}.R;
  int crossings = 0;
  double previous = samples.front().eta[0], widest = 0.0;
  for (const Sample& x : samples) {
    crossings += std::abs(x.eta[0] - previous) > 1.0;
    previous = x.eta[0];
    widest = std::max(widest, radius_from(x, 1.80, 1.2, period));
  }
  EXPECT_EQ(crossings, 2);
  // 14 s at 0.1 m/s (less the speed law's lag of 1/kd s at the start) along the spiral from
  // 1 cm off its centre: r = 0.1333 m, the widest it has been.
  const double final_radius = radius_from(samples.back(), 1.80, 1.2, period);
  EXPECT_NEAR(final_radius, spiral_radius(0.04, 0.1 * (14.0 - 1.0 / 30.0)), 2e-3);
  EXPECT_DOUBLE_EQ(final_radius, widest);
  EXPECT_LT(summary.max_abs_lambda, 1e-12);
  EXPECT_LT(*summary.final_tangential_error, 1e-9);
}

TEST(SetClosedLoopTest, AnObstructionHasNoTangentToPushAlongOnASet) {
  // The scenario loader refuses it at its position; a Scenario built in code is refused by
  // the simulation itself rather than run without its force.
  Scenario s = scenario<spatial_arm_sphere_model>("position");
  s.disturbance.kind = runtime::Disturbance::Kind::kObstruction;
  s.disturbance.start = 1.0;
  s.disturbance.end = 2.0;
  EXPECT_THROW((runtime::Simulation<spatial_arm_sphere_model>(s, spatial_arm_sphere::Params{})),
               std::invalid_argument);
}

TEST(SetClosedLoopTest, AStartOnTheSetTakesEveryParameterAndItsRate) {
  // theta = (u, v) and their rates: the tip starts at sigma(u, v) moving at d sigma/d theta
  // times the rates.
  Scenario s = scenario<spatial_arm_sphere_model>("position");
  s.start_parameters = {0.3, 1.2};
  s.start_rates = {0.05, -0.02};
  runtime::Simulation<spatial_arm_sphere_model> sim(s, spatial_arm_sphere::Params{});
  const auto state = sim.initial_state();
  const spatial_arm_sphere::Params p{};
  double y[3], target[3], dy[6], jacobian[9];
  spatial_arm_sphere::output(p, state.data(), y);
  spatial_arm_sphere::path_point(p, s.start_parameters.data(), target);
  spatial_arm_sphere::path_tangent(p, s.start_parameters.data(), dy);
  spatial_arm_sphere::output_jacobian(p, state.data(), jacobian);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(y[i], target[i], 1e-12);
    double velocity = 0.0;
    for (int j = 0; j < 3; ++j)
      velocity += jacobian[i * 3 + j] * state[static_cast<std::size_t>(3 + j)];
    EXPECT_NEAR(velocity, dy[i * 2] * 0.05 - dy[i * 2 + 1] * 0.02, 1e-12) << i;
  }
}

#if !PFGEN_SANITIZE
TEST(SetClosedLoopTest, TheUr5RastersItsTablePlane) {
  runtime::Summary summary;
  const Scenario s = scenario<ur5_table_model>("raster");
  const std::vector<Sample> samples = simulate<ur5_table_model>(s, summary);
  // From 3 mm above the table onto it, then held there by lambda = z - 0.2.
  EXPECT_NEAR(samples.front().xi[0], 0.003, 1e-12);
  EXPECT_LT(summary.max_abs_lambda, 1e-7);
  // Five lines of 15 cm from (0.45, -0.05), 3 cm apart: the raster ends at (0.60, 0.07).
  const Sample& last = samples.back();
  EXPECT_NEAR(last.eta[0], 0.60, 5e-5);
  EXPECT_NEAR(last.eta[2], 0.07, 5e-5);
  // Half-way along each line, pi2 is at the line's height: -0.05 + 0.03 k.
  for (int line = 0; line < 5; ++line) {
    const double middle = line * (3.0 + 0.6) + 1.5;
    for (const Sample& x : samples) {
      if (std::abs(x.t - middle) > 1e-9) continue;
      EXPECT_NEAR(x.eta[2], -0.05 + 0.03 * line, 5e-5) << line;
      EXPECT_NEAR(x.eta[1], line % 2 == 0 ? 0.05 : -0.05, 1e-6) << line;
      if (x.t >= s.settle) {
        EXPECT_NEAR(x.y[2], 0.2, 1e-8);  // on the table once settled
      }
    }
  }
}

TEST(SetClosedLoopTest, TheUr5SpiralsOutFromTheCentreItStartsAt) {
  // Started at the field's centre, where its direction turns on a scale of the distance to
  // it: the fed-forward rate is limited to the spiral's sharpest turn, so the inputs stay
  // those of holding the arm (gravity) and the tool spirals out on the table.
  runtime::Summary summary;
  const Scenario s = scenario<ur5_table_model>("spiral");
  const std::vector<Sample> samples = simulate<ur5_table_model>(s, summary);
  EXPECT_LT(summary.max_abs_u, 40.0);
  EXPECT_LT(summary.max_abs_lambda, 1e-10);
  const Sample& last = samples.back();
  EXPECT_NEAR(std::hypot(last.eta[0] - 0.52, last.eta[2] - 0.07),
              spiral_radius(0.02, 0.05 * (s.duration - 1.0 / std::sqrt(1e3))), 1e-3);
}
#endif

}  // namespace
}  // namespace pfgen
