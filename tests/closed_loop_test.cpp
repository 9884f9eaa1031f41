// The closed loop end to end, on the thesis' scenarios (models/scenarios/): path
// invariance (P2), convergence (P1), the obstruction of experiment 3, the joint lock of
// simulation 3, the observer (4.18); no allocation while stepping; pfsim's outputs.
#include "pfgen/runtime/closed_loop.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "five_bar.hpp"
#include "flexible_five_bar.hpp"
#if !PFGEN_SANITIZE
#include "ur5_seam.hpp"  // the robots' code is in the Release suite only
#endif
#include "model_scenarios.hpp"
#include "pfgen/runtime/model_adapter.hpp"
#include "test_support.hpp"

#ifndef PFGEN_SANITIZE  // AddressSanitizer owns malloc; the allocation test runs without it
#include "allocation_guard.hpp"
#endif

// At global scope (the adapter adds a using-directive to the model's namespace).
PFGEN_RUNTIME_MODEL(five_bar);
PFGEN_RUNTIME_MODEL(flexible_five_bar);
#if !PFGEN_SANITIZE
PFGEN_RUNTIME_MODEL(ur5_seam);
#endif

namespace pfgen {
namespace {

using runtime::Sample;
using runtime::Scenario;
using runtime::Simulation;

template <class M>
Scenario scenario(const std::string& name) {
  return testing::model_scenario<M>(name);
}

template <class M>
std::vector<Sample> simulate(const Scenario& s, runtime::Summary* summary = nullptr) {
  Simulation<M> sim(s, typename M::Params{});
  std::vector<Sample> samples;
  const runtime::Summary result = sim.run(&samples);
  if (summary) *summary = result;
  EXPECT_TRUE(result.finite);
  return samples;
}

double max_lambda(const std::vector<Sample>& samples, double from, double to) {
  double m = 0.0;
  for (const auto& s : samples) {
    if (s.t < from || s.t > to) continue;
    for (std::size_t i = 0; i < s.xi.size(); i += 2) m = std::max(m, std::abs(s.xi[i]));
  }
  return m;
}

TEST(PathInvarianceTest, StartedOnTheManifoldTheOutputStaysOnThePath) {
  // Every scenario without a disturbance, started on Gamma* (lambda = Lf lambda = 0): the
  // speed reversal and the tangential motion must not move the output off the path.
  for (const char* name : {"position", "velocity"}) {
    SCOPED_TRACE(std::string("five_bar ") + name);
    Scenario s = scenario<five_bar_model>(name);
    s.start_offset.clear();
    EXPECT_LT(max_lambda(simulate<five_bar_model>(s), 0.0, s.duration), 1e-9);
  }
  for (const char* name : {"position", "velocity"}) {
    SCOPED_TRACE(std::string("flexible_five_bar ") + name);
    const Scenario s = scenario<flexible_five_bar_model>(name);
    EXPECT_LT(max_lambda(simulate<flexible_five_bar_model>(s), 0.0, s.duration), 1e-9);
  }
}

TEST(ConvergenceTest, StartedOffThePathTheOutputConverges) {
  for (const char* name : {"position", "velocity"}) {
    SCOPED_TRACE(name);
    const Scenario s = scenario<five_bar_model>(name);
    ASSERT_FALSE(s.start_offset.empty());
    runtime::Summary summary;
    const auto samples = simulate<five_bar_model>(s, &summary);
    EXPECT_GT(max_lambda(samples, 0.0, 0.0), 1e-4);  // it did start off the path
    EXPECT_LT(summary.max_abs_lambda, 1e-8);         // after the settle time
    ASSERT_TRUE(summary.final_tangential_error.has_value());
    EXPECT_LT(*summary.final_tangential_error, 1e-4);
  }
}

TEST(ObstructionTest, EndPointStaysOnThePathWhileBlockedAndResumes) {
  const Scenario s = scenario<five_bar_model>("obstruction");
  const auto samples = simulate<five_bar_model>(s);
  const double r = five_bar::Params{}.r, speed = s.tangential[0].reference(0.0);
  double max_distance = 0.0, max_speed_error_after = 0.0, min_speed_blocked = INFINITY;
  for (const auto& x : samples) {
    const double distance = std::abs(std::hypot(x.y[0], x.y[1]) - r);
    if (x.t >= s.disturbance.start && x.t < s.disturbance.end) {
      max_distance = std::max(max_distance, distance);
      if (x.t > s.disturbance.start + 0.5)
        min_speed_blocked = std::min(min_speed_blocked, std::abs(x.eta[1]));
    }
    if (x.t >= s.disturbance.end + 2.0)
      max_speed_error_after = std::max(max_speed_error_after, std::abs(x.eta[1] - speed));
  }
  EXPECT_LT(max_distance, 1e-3);
  EXPECT_LT(min_speed_blocked, 1e-3 * speed);  // it really was blocked
  EXPECT_LT(max_speed_error_after, 1e-3);
}

TEST(LockTest, FlexibleTipReturnsToThePathAfterTheLock) {
  const Scenario s = scenario<flexible_five_bar_model>("lock");
  runtime::Summary summary;
  const auto samples = simulate<flexible_five_bar_model>(s, &summary);
  EXPECT_TRUE(summary.finite);
  ASSERT_TRUE(summary.max_abs_lambda_disturbed.has_value());
  EXPECT_GT(*summary.max_abs_lambda_disturbed, 1e-7);  // the lock did disturb it
  EXPECT_LT(max_lambda(samples, s.disturbance.end + 1.0, s.duration), 1e-6);
  // q1 and q2 did not move while locked.
  const Sample* first = nullptr;
  for (const auto& x : samples) {
    if (x.t < s.disturbance.start + 0.01 || x.t >= s.disturbance.end) continue;
    if (!first) first = &x;
    EXPECT_EQ(x.q[0], first->q[0]);
    EXPECT_EQ(x.q[1], first->q[1]);
  }
}

TEST(ObserverTest, EstimateConvergesFromAWrongInitialVelocity) {
  const Scenario s = scenario<five_bar_model>("observer");
  ASSERT_TRUE(s.observer.enabled);
  const auto samples = simulate<five_bar_model>(s);
  EXPECT_GT(samples.front().observer_error, 1e-3);  // 10 % of the initial velocity
  for (const auto& x : samples) {
    if (x.t >= 1.0) {
      EXPECT_LT(x.observer_error, 1e-6) << x.t;
    }
  }
}

#ifndef PFGEN_SANITIZE
TEST(AllocationFreeTest, SteppingTheClosedLoopDoesNotAllocate) {
  const Scenario s = scenario<five_bar_model>("velocity");
  Simulation<five_bar_model> sim(s, five_bar::Params{});
  runtime::Summary summary;
  int allocations = -1;
  const auto initial = sim.initial_state();  // inverse kinematics: dynamic sizes
  {
    testing::AllocationGuard guard;
    summary = sim.run_from(initial, nullptr);
    allocations = guard.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(summary.steps, 3000);
}
#endif

#if !PFGEN_SANITIZE
TEST(SpacePathTest, TheUr5FollowsItsWeldSeamFromWaypointsToItsEnd) {
  // p = 3 on a spline through 28 points (models/ur5_seam.toml): both transversal
  // components (along the frame's normals) converge from a start 4 mm off the seam, and the
  // tool stops before the open seam's end instead of running off it.
  const Scenario s = scenario<ur5_seam_model>("seam");
  runtime::Summary summary;
  const auto samples = simulate<ur5_seam_model>(s, &summary);
  ASSERT_TRUE(summary.ok()) << (summary.failure ? summary.failure->reason : "");
  EXPECT_EQ(summary.fallback_steps, 0);
  EXPECT_GT(max_lambda(samples, 0.0, 0.0), 1e-3);  // it did start off the seam
  EXPECT_LT(summary.max_abs_lambda, 1e-6);         // both components, after the settle time
  // Within the URDF's joint speed limits (3.15 rad/s) and effort limits, as on the bench.
  EXPECT_LT(summary.max_abs_dq, 3.15);
  EXPECT_EQ(summary.saturated_steps, 0);
  double interval[2];
  ASSERT_TRUE(ur5_seam::path_interval(ur5_seam::Params{}, interval));
  double furthest = 0;
  for (const auto& sample : samples) furthest = std::max(furthest, sample.eta[0]);
  EXPECT_GT(furthest, 0.8 * interval[1]);            // it went most of the way
  EXPECT_LT(furthest, interval[1]);                  // and stopped before the end
  EXPECT_LT(std::abs(samples.back().eta[1]), 1e-3);  // at rest
}
#endif

TEST(FallbackTest, TransversalFeedbackTakesOverWithoutTheProjection) {
  // At the circle's centre the projection is undefined: the controller must fall back to
  // the transversal feedback (section 3.3.4) and stay finite.
  Scenario s = scenario<five_bar_model>("velocity");
  Simulation<five_bar_model> sim(s, five_bar::Params{});
  const double x[4] = {M_PI / 2, M_PI, 0.0, 0.0};
  const double z[1] = {0.0};
  double u[2];
  bool fallback = false;
  sim.control(0.0, x, z, u, &fallback);
  EXPECT_TRUE(fallback);
  EXPECT_TRUE(std::isfinite(u[0]) && std::isfinite(u[1]));
  // And u is transversal_feedback's for the transversal law's v (the kernel input 0).
  double xi[2], expected[2];
  ASSERT_EQ(five_bar::transversal_coordinates(five_bar::Params{}, x, xi), five_bar::Status::ok);
  const double v[2] = {pid_output(s.transversal[0], xi[0], xi[1], z[0]), 0.0};
  ASSERT_EQ(five_bar::transversal_feedback(five_bar::Params{}, x, v, expected),
            five_bar::Status::ok);
  EXPECT_EQ(u[0], expected[0]);
  EXPECT_EQ(u[1], expected[1]);
  EXPECT_NE(expected[0] * expected[0] + expected[1] * expected[1], 0.0);  // the law acts
}

int run(const std::string& command) {
  const int st = std::system(command.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(PfsimTest, JsonSummaryAndPlots) {
  const std::string dir = ::testing::TempDir() + "/pfsim_velocity";
  std::filesystem::remove_all(dir);
  ASSERT_EQ(
      run(std::string(PFSIM_BINARY) + " models/five_bar.toml --scenario velocity --json --out " +
          dir + " > " + dir + ".json"),
      0);
  const std::string json = testing::read_file(dir + ".json");
  for (const char* key :
       {"\"ok\": true", "\"failure\": null", "\"steps\": 3000", "\"finite\": true",
        "\"max_abs_lambda\": ", "\"max_abs_lambda_disturbed\": null",
        "\"final_tangential_error\": ", "\"max_abs_u\": ", "\"wall_seconds\": "}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << "\n" << json;
  }
  for (const char* file :
       {"series.csv", "path.csv", "trajectory.png", "xi.png", "eta.png", "u.png"}) {
    EXPECT_GT(std::filesystem::file_size(dir + "/" + file), 100u) << file;
  }
  const std::string csv = testing::read_file(dir + "/series.csv");
  EXPECT_EQ(
      csv.substr(0, csv.find('\n')),
      "t,q1,q2,dq1,dq2,u1,u2,xi1,xi2,eta1,eta2,y1,y2,reference,observer_error,status,distance");
}

TEST(PfsimTest, VersionAndQuiet) {
  const std::string out = ::testing::TempDir() + "/pfsim_version.txt";
  EXPECT_EQ(run(std::string(PFSIM_BINARY) + " --version > " + out), 0);
  EXPECT_EQ(testing::read_file(out).rfind("pfsim ", 0), 0u);
  // Without gnuplot on PATH the plots fail: a warning, which --quiet drops; the CSV stays.
  const std::string dir = ::testing::TempDir() + "/pfsim_quiet";
  const std::string err = ::testing::TempDir() + "/pfsim_quiet.err";
  const std::string command = "PATH=/nonexistent " + std::string(PFSIM_BINARY) +
                              " models/five_bar.toml --scenario velocity --out " + dir +
                              " > /dev/null 2> " + err;
  EXPECT_EQ(run(command), 0);
  EXPECT_NE(testing::read_file(err).find("pfsim: warning: gnuplot failed"), std::string::npos);
  EXPECT_EQ(run(command + " -q"), 0);
  EXPECT_EQ(testing::read_file(err), "");
  EXPECT_TRUE(std::filesystem::exists(dir + "/series.csv"));
}

TEST(PfsimTest, BadScenariosAndModelsExitWith2) {
  EXPECT_EQ(run(std::string(PFSIM_BINARY) + " models/five_bar.toml --scenario nosuch 2>/dev/null"),
            2);
  EXPECT_EQ(run(std::string(PFSIM_BINARY) + " models/nosuch.toml --scenario velocity 2>/dev/null"),
            2);
  const std::string bad = ::testing::TempDir() + "/bad_scenarios.toml";
  std::ofstream(bad) << "[velocity]\nduration = 1.0\nintegrator = \"euler\"\nwhatever = 3\n";
  const std::string err = ::testing::TempDir() + "/bad_scenarios.err";
  EXPECT_EQ(run(std::string(PFSIM_BINARY) +
                " models/five_bar.toml --scenario velocity --scenarios " + bad + " 2> " + err),
            2);
  const std::string text = testing::read_file(err);
  EXPECT_NE(text.find(bad + ":4:1: error: unknown key \"whatever\" in [velocity]"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(bad + ":3:14: error: [velocity].integrator must be \"rk4\" or \"dopri5\""),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace pfgen
