// pfsim (docs/pfsim.md): scenario values that are input errors, runs that fail, bounded and
// atomic output, transversal-only runs, and model files that are not built in (plugins).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "five_bar.hpp"
#include "pfgen/runtime/closed_loop.hpp"
#include "pfgen/runtime/model_adapter.hpp"
#include "runner.hpp"
#include "scenario_loader.hpp"
#include "test_support.hpp"
#include "three_link_arm.hpp"

// At global scope (the adapter adds a using-directive to the model's namespace).
PFGEN_RUNTIME_MODEL(five_bar);
PFGEN_RUNTIME_MODEL(three_link_arm);

namespace pfgen {
namespace {

namespace fs = std::filesystem;

int run(const std::string& command) {
  const int st = std::system(command.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

const std::string kPfsim = PFSIM_BINARY;

// A fresh folder for one test.
fs::path fresh(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("pfsim_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

double json_number(const std::string& json, const std::string& key) {
  std::smatch m;
  const std::regex re("\"" + key + "\": ([-+0-9.eE]+)");
  if (!std::regex_search(json, m, re)) return NAN;
  return std::stod(m[1]);
}

// ---- scenario values that are input errors ---------------------------------------------

const pfsim::ModelShape kFiveBar{2, 2, 2, 2, 2, 1, {INFINITY, INFINITY}};

// The velocity scenario with `line` replacing the line that starts with its key (or added):
// the error message of loading it, "" when it loads.
std::string scenario_error(const std::string& line, const std::string& file) {
  std::string text =
      "[s]\n"
      "duration = 6.0\n"
      "settle = 1.5\n"
      "start = { theta = 0.0, speed = 0.2 }\n"
      "transversal = { lqr = { position = 1e6, velocity = 1e2, integral = 1e8, effort = 1.0 } "
      "}\n"
      "tangential = { mode = \"speed\", lqr = { velocity = 1e3, effort = 1.0 }, reference = "
      "0.2 }\n";
  const std::string key = line.substr(0, line.find(' '));
  const std::size_t at = text.find("\n" + key + " ");
  if (at != std::string::npos) {
    text.replace(at + 1, text.find('\n', at + 1) - at - 1, line);
  } else {
    text += line + "\n";
  }
  std::ofstream(file) << text;
  try {
    pfsim::load_scenario(file, "s", kFiveBar);
  } catch (const pfsim::ScenarioError& e) {
    return e.message;
  }
  return "";
}

TEST(ScenarioValuesTest, BadValuesArePositionedInputErrors) {
  const std::string file = (fresh("values") / "scenarios.toml").string();
  EXPECT_EQ(scenario_error("observer = { poles = 60.0 }", file), "");  // the base loads
  const struct {
    const char* line;
    const char* message;  // FILE:message, with LINE:COL in front
  } cases[] = {
      {"transversal = { kp = [nan], kd = [1.0], ki = [0.0] }",
       ":5:23: error: [s].transversal.kp must contain finite numbers"},
      {"transversal = { kp = [-1.0], kd = [1.0], ki = [0.0] }",
       ":5:15: error: [s].transversal: gains kp = -1, kd = 1, ki = 0 of lambda_1 are not stable"},
      {"transversal = { kp = [1.0], kd = [1.0], ki = [5.0] }",
       ":5:15: error: [s].transversal: gains kp = 1, kd = 1, ki = 5 of lambda_1 are not stable"},
      {"transversal = { kp = [1.0] }",
       ":5:15: error: [s].transversal needs kp and kd (and ki), or lqr"},
      {"observer = { poles = -60 }", ":7:22: error: [s].observer.poles must be > 0 (is -60)"},
      {"transversal = { lqr = { position = -1, velocity = 1, integral = 1, effort = 1 } }",
       ":5:36: error: [s].transversal.lqr.position must be > 0 (is -1)"},
      {"transversal = { lqr = { position = 1, velocity = 1, integral = 1, effort = 0 } }",
       ":5:76: error: [s].transversal.lqr.effort must be > 0 (is 0)"},
      {"tangential = { mode = \"speed\", lqr = { velocity = 1e3, effort = 0 } }",
       ":6:65: error: [s].tangential.lqr.effort must be > 0 (is 0)"},
      {"tangential = { mode = \"speed\", kd = 0 }",
       ":6:37: error: [s].tangential.kd must be > 0 (is 0)"},
      {"tangential = { mode = \"position\", kp = 1.0 }", ":6:14: error: missing [s].tangential.kd"},
      {"tangential = { mode = \"speed\", kd = 1.0, reference = [[0.0, nan]] }",
       ":6:61: error: [s].tangential.reference entry [time, value] must contain finite numbers"},
      {"tangential = { mode = \"speed\", kd = 1.0, reference = [[1.0, 0.2], [0.5, 0.1]] }",
       ":6:67: error: [s].tangential.reference: the times must increase (0.5 after 1)"},
      {"settle = 7.0", ":3:10: error: [s].settle = 7 s is beyond the duration 6 s"},
      {"step = 10.0", ":7:8: error: [s].step = 10 s is longer than the duration 6 s"},
      {"step = 1e-9", ":7:8: error: [s] would take 6e+09 steps; at most 1e+08 are allowed"},
      {"duration = 0", ":2:12: error: [s].duration must be > 0 (is 0)"},
      {"disturbance = { kind = \"obstruction\", start = 3.0, end = 2.0 }",
       ":7:58: error: [s].disturbance.end = 2 s must come after its start 3 s"},
      {"disturbance = { kind = \"obstruction\", start = 8.0, end = 9.0 }",
       ":7:47: error: [s].disturbance.start = 8 s is not within the run (6 s)"},
      {"disturbance = { kind = \"lock\", start = 1.0, end = 2.0 }",
       ":7:15: error: [s].disturbance (a lock) needs joints = [...]"},
      {"limits = { u = 0 }", ":7:16: error: [s].limits.u must be > 0 (is 0)"},
      {"saturation = true", ":7:14: error: [s].saturation = true needs the model's effort limits"},
      {"saturation = [1.0, -1.0]", ":7:14: error: [s].saturation: every limit must be > 0"},
      {"step = 0.7", ":7:8: error: [s].step = 0.7 s does not divide the duration 6 s"},
      {"integrator = 5", ":7:14: error: [s].integrator must be \"rk4\" or \"dopri5\""},
      {"q0 = [0.0, 0.0]", ":7:6: error: [s].q0 and [s].start exclude each other"},
      {"description = 5", ":7:15: error: [s].description must be a string"},
      {"observer = { poles = 60.0, velocity_error = -1e300 }",
       ":7:45: error: [s].observer.velocity_error must be in (-1, 10]"},
      {"tangential = { mode = \"position\", kp = 1.0, kd = 1.0 }",
       ":6:14: error: missing [s].tangential.reference"},
      {"disturbance = { kind = \"obstruction\", start = 1.0, end = 2.0, joints = [0] }",
       ":7:72: error: [s].disturbance.joints has no use for an obstruction"},
      {"transversal = { lqr = { position = 1e300, velocity = 1e300, integral = 1e300, effort = "
       "1e-300 } }",
       ":5:23: error: [s].transversal.lqr: no gains for these weights"},
      {"limits = { lambda = -1 }", ":7:21: error: [s].limits.lambda must be > 0 (is -1)"},
      {"\"x\\u001b[2J\" = 1", ":7:1: error: unknown key \"x<0x1B>[2J\" in [s]"},
  };
  for (const auto& c : cases) {
    const std::string message = scenario_error(c.line, file);
    EXPECT_NE(message.find(file + c.message), std::string::npos)
        << c.line << "\n  gave: " << message << "\n  expected: " << file << c.message;
  }
}

TEST(ScenarioValuesTest, SaturationTrueTakesTheModelsEffortLimits) {
  // A robot's emitted kInputLimit (the UR5's URDF efforts) reaches the scenario.
  const pfsim::ModelShape ur5{6, 6, 3, 2, 3, 1, {150.0, 150.0, 150.0, 28.0, 28.0, 28.0}};
  const fs::path dir = fresh("saturation");
  std::ofstream(dir / "s.toml") << "[s]\nduration = 1.0\nq0 = [0, 0, 0, 0, 0, 0]\n"
                                   "transversal = { kp = [1.0, 1.0], kd = [1.0, 1.0] }\n"
                                   "saturation = true\n";
  const runtime::Scenario s = pfsim::load_scenario((dir / "s.toml").string(), "s", ur5);
  EXPECT_EQ(s.saturation, (std::vector<double>{150.0, 150.0, 150.0, 28.0, 28.0, 28.0}));
}

TEST(ScenarioValuesTest, AnUnreachableStartIsAPositionedError) {
  const fs::path dir = fresh("unreachable");
  std::ofstream(dir / "s.toml") << "[s]\nduration = 1.0\n"
                                   "start = { theta = 0.0, offset = [10.0, 10.0] }\n"
                                   "transversal = { kp = [1.0], kd = [1.0] }\n";
  const std::string err = (dir / "err").string();
  EXPECT_EQ(run(kPfsim + " models/five_bar.toml --scenario s --scenarios " +
                (dir / "s.toml").string() + " > /dev/null 2> " + err),
            2);
  EXPECT_NE(testing::read_file(err).find("s.toml:3:9: error: [s].start: inverse kinematics did "
                                         "not reach the start point"),
            std::string::npos)
      << testing::read_file(err);
}

TEST(ScenarioValuesTest, BadValuesExitWith2BeforeTheRun) {
  // kp = [nan] used to run open loop and exit 0.
  const fs::path dir = fresh("nan_gain");
  std::ofstream(dir / "s.toml") << "[s]\nduration = 1.0\nstart = { theta = 0.0 }\n"
                                   "transversal = { kp = [nan], kd = [1.0], ki = [0.0] }\n";
  const std::string err = (dir / "err").string();
  EXPECT_EQ(run(kPfsim + " models/five_bar.toml --scenario s --scenarios " +
                (dir / "s.toml").string() + " > /dev/null 2> " + err),
            2);
  EXPECT_NE(testing::read_file(err).find("s.toml:4:23: error: [s].transversal.kp must contain "
                                         "finite numbers"),
            std::string::npos)
      << testing::read_file(err);
}

// ---- runs that fail ---------------------------------------------------------------------

runtime::Scenario velocity() {
  return pfsim::load_scenario("models/scenarios/five_bar.toml", "velocity", kFiveBar);
}

TEST(FailureTest, AnInputBeyondItsBoundStopsTheRun) {
  runtime::Scenario s = velocity();
  s.limits.u = 10.0;  // the scenario needs 15.2 N m at the reversal (3 s)
  std::vector<runtime::Sample> samples;
  const runtime::Summary summary = runtime::Simulation<five_bar_model>(s, {}).run(&samples);
  ASSERT_TRUE(summary.failure.has_value());
  EXPECT_FALSE(summary.ok());
  EXPECT_NEAR(summary.failure->time, 3.0, 0.01);
  EXPECT_NE(summary.failure->reason.find("is beyond the bound 10"), std::string::npos)
      << summary.failure->reason;
  EXPECT_NEAR(samples.back().t, summary.failure->time, 1e-12);  // it stops there
  EXPECT_LT(summary.steps, 3000);
}

// The five-bar with a feedback that is never ok (and a fallback that is not either).
struct NeverOk : five_bar_model {
  static int feedback(const Params& p, const double* x, const double* v, double* u) {
    five_bar_model::feedback(p, x, v, u);
    return 3;
  }
  static int transversal_feedback(const Params& p, const double* x, const double* v, double* u) {
    five_bar_model::transversal_feedback(p, x, v, u);
    return 3;
  }
};

// The five-bar whose feedback gives NaN.
struct NanFeedback : five_bar_model {
  static int feedback(const Params&, const double*, const double*, double* u) {
    u[0] = u[1] = NAN;
    return 0;
  }
};

TEST(FailureTest, AFeedbackNotOkForLongerThanTheFallbackAllowsFails) {
  runtime::Scenario s = velocity();
  s.limits.fallback = 0.25;
  const runtime::Summary summary = runtime::Simulation<NeverOk>(s, {}).run();
  ASSERT_TRUE(summary.failure.has_value());
  EXPECT_NEAR(summary.failure->time, 0.252, 1e-9);  // the first sample past 0.25 s
  EXPECT_NE(summary.failure->reason.find("has not been ok since t = 0 s"), std::string::npos)
      << summary.failure->reason;
  EXPECT_EQ(summary.fallback_steps, 127);  // every sample up to it used the fallback
}

TEST(FailureTest, AnOutputFarFromThePathFailsWithALambdaLimit) {
  // Inputs saturated at 1e-9: the five-bar cannot hold its end-point on the circle.
  runtime::Scenario s = velocity();
  s.saturation = {1e-9, 1e-9};
  EXPECT_TRUE(runtime::Simulation<five_bar_model>(s, {}).run().ok());  // nothing bounds lambda
  s.limits.lambda = 1e-4;
  const runtime::Summary summary = runtime::Simulation<five_bar_model>(s, {}).run();
  ASSERT_TRUE(summary.failure.has_value());
  EXPECT_NEAR(summary.failure->time, s.settle, 0.01);
  EXPECT_NE(summary.failure->reason.find("is beyond the bound 0.0001"), std::string::npos)
      << summary.failure->reason;
}

TEST(FailureTest, ANonFiniteInputFails) {
  const runtime::Summary summary = runtime::Simulation<NanFeedback>(velocity(), {}).run();
  ASSERT_TRUE(summary.failure.has_value());
  EXPECT_FALSE(summary.finite);
  EXPECT_EQ(summary.failure->time, 0.0);
  EXPECT_EQ(summary.failure->reason, "u1 = nan is not finite");
}

TEST(FailureTest, SaturationClipsTheInputsAndCountsTheSamples) {
  runtime::Scenario s = velocity();
  s.saturation = {12.0, 12.0};
  const runtime::Summary summary = runtime::Simulation<five_bar_model>(s, {}).run();
  EXPECT_LE(summary.max_abs_u, 12.0);
  EXPECT_GT(summary.saturated_steps, 0);
  EXPECT_LT(summary.saturated_steps, 100);  // only around the reversal at 3 s
  EXPECT_TRUE(summary.ok());
}

TEST(KernelTest, PostureControlThroughTheKernelBoundsARedundantArmsJointRates) {
  // The three-link arm (m = 3, p = 2) around its circle: with the kernel input 0 the tip
  // follows the path while the self-motion reaches 16.7 rad/s; held towards its start
  // posture through the kernel, the arm moves at most 1.7 rad/s, on the path as closely.
  const pfsim::ModelShape shape{3, 3, 2, 2, 2, 1, {INFINITY, INFINITY, INFINITY}};
  const std::string file = "models/scenarios/three_link_arm.toml";
  const auto free_run =
      runtime::Simulation<three_link_arm_model>(pfsim::load_scenario(file, "velocity", shape), {})
          .run();
  const auto posture =
      runtime::Simulation<three_link_arm_model>(pfsim::load_scenario(file, "posture", shape), {})
          .run();
  ASSERT_TRUE(free_run.ok() && posture.ok());
  EXPECT_GT(free_run.max_abs_dq, 10.0);
  EXPECT_LT(posture.max_abs_dq, 2.0);
  EXPECT_LT(posture.max_abs_u, 0.6 * free_run.max_abs_u);
  EXPECT_LT(posture.max_abs_lambda, 1e-9);
  EXPECT_LT(*posture.final_tangential_error, 1e-9);
  // A model without kernel inputs refuses the table.
  const std::string bad = (fresh("kernel") / "s.toml").string();
  std::ofstream(bad) << "[s]\nduration = 1.0\nstart = { theta = 0.0 }\n"
                        "transversal = { kp = [1.0], kd = [1.0] }\n"
                        "kernel = { posture = [0.0, 0.0], kp = 1.0, kd = 1.0 }\n";
  try {
    pfsim::load_scenario(bad, "s", kFiveBar);
    ADD_FAILURE() << "a kernel table for the five-bar was accepted";
  } catch (const pfsim::ScenarioError& e) {
    EXPECT_NE(e.message.find(bad + ":5:10: error: [s].kernel: the model has no kernel inputs"),
              std::string::npos)
        << e.message;
  }
}

TEST(UncertaintyTest, ThePlantIsPerturbedAndTheControllerKeepsTheNominalModel) {
  runtime::Scenario s = velocity();
  const five_bar::Params nominal{};
  five_bar::Params plant = nominal;
  plant.M11 *= 1.3;
  plant.l1 *= 1.02;
  const auto exact = runtime::Simulation<five_bar_model>(s, nominal).run();
  const auto perturbed = runtime::Simulation<five_bar_model>(s, nominal, plant).run();
  EXPECT_LT(exact.max_abs_lambda, 1e-9);
  // A 2% longer link puts the real tip off the path the controller believes in.
  EXPECT_GT(perturbed.max_abs_lambda, 1e-5);
  EXPECT_TRUE(perturbed.ok());
  // The same through the command line, and a Monte-Carlo study that its seed reproduces.
  const fs::path dir = fresh("uncertainty");
  const std::string base = kPfsim + " models/five_bar.toml --scenario velocity ";
  const std::string json = (dir / "json").string();
  ASSERT_EQ(run(base + "--perturb M11=0.3,l1=0.02 --json > " + json), 0);
  EXPECT_NEAR(json_number(testing::read_file(json), "max_abs_lambda"), perturbed.max_abs_lambda,
              1e-12 + 1e-9 * perturbed.max_abs_lambda);
  const std::string study = base + "--perturb M11=0.5,l1=0.05 --monte-carlo 12 --seed 7";
  ASSERT_EQ(run(study + " > " + (dir / "a.csv").string()), 0);
  ASSERT_EQ(run(study + " > " + (dir / "b.csv").string()), 0);
  const std::string a = testing::read_file((dir / "a.csv").string());
  EXPECT_EQ(a, testing::read_file((dir / "b.csv").string()));
  EXPECT_EQ(a.substr(0, a.find('\n')),
            "run,d_M11,d_l1,ok,max_abs_lambda,final_tangential_error,max_abs_u");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 1 + 12 + 1);  // header, runs, summary
  EXPECT_NE(a.find("12 runs (seed 7): 0 failed"), std::string::npos) << a;
  ASSERT_EQ(run(study + " --out " + (dir / "study").string() + " > /dev/null"), 0);
  EXPECT_GT(fs::file_size(dir / "study" / "monte_carlo.png"), 1000u);
  EXPECT_EQ(run(base + "--perturb m9=0.1 2> /dev/null"), 2);
  EXPECT_EQ(run(base + "--perturb M11=-1.5 2> /dev/null"), 2);
  EXPECT_EQ(run(base + "--monte-carlo 3 2> /dev/null"), 2);
}

// ---- output -----------------------------------------------------------------------------

TEST(OutputTest, TheCsvIsDecimatedToItsBudget) {
  pfsim::SeriesInfo info;  // the five-bar's: 16 columns
  info.dof = info.inputs = info.outputs = info.transversal = info.tangential = 2;
  info.tangential_law = true;
  pfsim::Options o;
  EXPECT_EQ(pfsim::sample_interval(o, info, 3001), 1);
  // 1e7 samples of 16 columns at about 20 bytes: every 65th keeps the CSV under 50 MB.
  EXPECT_EQ(pfsim::sample_interval(o, info, 10000001), 65);
  // All of them would be 3.2 GB: refused, with the --every that fits the 1 GB budget.
  o.every = 1;
  try {
    pfsim::sample_interval(o, info, 10000001);
    ADD_FAILURE() << "a 3.2 GB CSV was not refused";
  } catch (const pfsim::ScenarioError& e) {
    EXPECT_NE(e.message.find("about 3200 MB (10000001 samples, every 1), beyond the budget of "
                             "1000 MB: use --every 4 or more"),
              std::string::npos)
        << e.message;
  }
  o.every = 4;
  EXPECT_EQ(pfsim::sample_interval(o, info, 10000001), 4);
}

TEST(OutputTest, EveryKeepsEveryKthSampleAndTheFailure) {
  const fs::path dir = fresh("every");
  ASSERT_EQ(run(kPfsim + " models/five_bar.toml --scenario velocity --every 10 -q --out " +
                (dir / "out").string() + " > /dev/null"),
            0);
  const std::string csv = testing::read_file((dir / "out" / "series.csv").string());
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 301);  // header, t = 0, 0.02, ..., 6
  EXPECT_NE(csv.find("\n6,"), std::string::npos);
  EXPECT_NE(csv.find("\n0.02,"), std::string::npos);
  EXPECT_EQ(csv.find("\n0.002,"), std::string::npos);
}

TEST(OutputTest, PlotsCarryNamesUnitsTheDistanceAndAnAnimation) {
  const fs::path dir = fresh("plots");
  ASSERT_EQ(run(kPfsim + " models/five_bar.toml --scenario velocity -q --out " +
                (dir / "out").string() + " > /dev/null"),
            0);
  for (const char* file :
       {"trajectory.png", "q.png", "dq.png", "u.png", "xi.png", "distance.png", "eta.png"}) {
    EXPECT_GT(fs::file_size(dir / "out" / file), 5000u) << file;
  }
  EXPECT_GT(fs::file_size(dir / "out" / "animation.gif"), 20000u);
  const std::string gp = testing::read_file((dir / "out" / "plots.gp").string());
  for (const char* text :
       {"set ylabel 'u [N m]'", "title 'tau1'", "title 'q2'", "set ylabel 'dq/dt [rad/s]'",
        "set ylabel 'lambda [m^2]'", "set ylabel 'speed [m/s]'", "set ylabel 'distance [m]'",
        "set xlabel 'y1 [m]'", "set multiplot layout 2,1"}) {
    EXPECT_NE(gp.find(text), std::string::npos) << text;
  }
  // 6 s at 0.05 s per frame: 121 frames (0 to 6 s) of one closed polyline of 5 points.
  const std::string sketch = testing::read_file((dir / "out" / "sketch.csv").string());
  std::size_t frames = 0;
  for (std::size_t at = 0; (at = sketch.find("\n\n\n", at)) != std::string::npos; at += 3) ++frames;
  EXPECT_EQ(frames, 121u);
  EXPECT_EQ(std::count(sketch.begin(), sketch.end(), '\n'), 121 * (5 + 2));
  // The distance column: the start offset (0.004, 0.003) from (r, 0) on the circle of radius
  // 0.05 is |(0.054, 0.003)| - 0.05 = 0.0040833 m from it; on the path after the settling.
  std::ifstream csv(dir / "out" / "series.csv");
  std::string header, line;
  std::getline(csv, header);
  ASSERT_EQ(header.substr(header.rfind(',') + 1), "distance");
  double worst = 0.0;
  bool first = true;
  while (std::getline(csv, line)) {
    const double t = std::stod(line.substr(0, line.find(',')));
    const double distance = std::stod(line.substr(line.rfind(',') + 1));
    if (first) {
      EXPECT_NEAR(distance, std::hypot(0.054, 0.003) - 0.05, 1e-9);
    }
    first = false;
    if (t >= 1.5) worst = std::max(worst, distance);
  }
  EXPECT_LT(worst, 2e-9);  // max |lambda| 8.9e-11 m^2 is about 9e-10 m at radius 0.05
}

// A set of dimension 2 (docs/sets.md): the sphere's spiral, built into pfsim. Its CSV has
// one reference per component of pi, its plots a 3-D view of the set and each component.
TEST(OutputTest, ASetHasAReferencePerComponentAndItsOwnPlots) {
  const fs::path dir = fresh("set_plots");
  const std::string json = (dir / "json").string();
  ASSERT_EQ(run(kPfsim + " spatial_arm_sphere --scenario spiral -q --json --out " +
                (dir / "out").string() + " > " + json),
            0);
  EXPECT_NE(testing::read_file(json).find("\"ok\": true"), std::string::npos);
  for (const char* file :
       {"trajectory.png", "xi.png", "eta1.png", "eta2.png", "pi.png", "distance.png"}) {
    EXPECT_GT(fs::file_size(dir / "out" / file), 5000u) << file;
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "eta.png"));
  const std::string gp = testing::read_file((dir / "out" / "plots.gp").string());
  for (const char* text :
       {"Output trajectory on the set", "splot 'path.csv' using 1:2:3", "set view equal xyz",
        "Motion along the set: eta = (pi2, d/dt pi2)", "pi2 against pi1",
        // the azimuth (closed, period 2 pi R) in one period around the field's centre u = 0.9
        "using ($13 - 3.7699111843077517 * floor(($13 - 0.9) / 3.7699111843077517 + 0.5)):15"}) {
    EXPECT_NE(gp.find(text), std::string::npos) << text;
  }
  std::ifstream csv(dir / "out" / "series.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "t,q1,q2,q3,dq1,dq2,dq3,u1,u2,u3,xi1,xi2,eta1,eta2,eta3,eta4,y1,y2,y3,reference1,"
            "reference2,observer_error,status,distance");
  // path.csv: 26 grid lines of the sphere, each of 121 points and two blank lines.
  const std::string path = testing::read_file((dir / "out" / "path.csv").string());
  EXPECT_EQ(std::count(path.begin(), path.end(), '\n'), 26 * (121 + 2));
}

TEST(ScenarioValuesTest, ASetTakesALawPerComponentOrAField) {
  const pfsim::ModelShape sphere{3, 3, 3, 4, 3, 2, {INFINITY, INFINITY, INFINITY}};
  const fs::path dir = fresh("set_values");
  const std::string file = (dir / "s.toml").string();
  const std::string head =
      "[s]\nduration = 1.0\nstart = { theta = [0.3, 1.2], speed = [0.1, 0.0] }\n"
      "transversal = { kp = [1.0], kd = [1.0] }\n";
  auto error = [&](const std::string& line) {
    std::ofstream(file) << head << line << "\n";
    try {
      pfsim::load_scenario(file, "s", sphere);
    } catch (const pfsim::ScenarioError& e) {
      return e.message;
    }
    return std::string();
  };
  EXPECT_EQ(error("tangential = [{ kd = 1.0 }, { mode = \"position\", kp = 1.0, kd = 2.0, "
                  "reference = 0.5 }]"),
            "");
  EXPECT_EQ(error("tangential = { kd = 3.0, field = { kind = \"spiral\", centre = [0.9, 1.0], "
                  "pitch = 0.04, speed = 0.1 } }"),
            "");
  const struct {
    const char* line;
    const char* message;
  } cases[] = {
      {"tangential = { kd = 1.0 }",
       ":5:14: error: [s].tangential: a set of dimension 2 needs one law per component of pi (an "
       "array of 2 tables) or a field"},
      {"tangential = [{ kd = 1.0 }]",
       ":5:14: error: [s].tangential needs 2 laws (one per component of pi), has 1"},
      {"tangential = [{ kd = 1.0 }, { kd = 0.0 }]",
       ":5:36: error: [s].tangential[1].kd must be > 0 (is 0)"},
      {"tangential = { kd = 1.0, field = { kind = \"zigzag\", speed = 0.1 } }",
       ":5:34: error: [s].tangential.field.kind must be \"spiral\" or \"raster\""},
      {"tangential = { kd = 1.0, field = { kind = \"raster\", width = 0.1, spacing = 0.01, "
       "lines = 2.5, speed = 0.1 } }",
       ":5:90: error: [s].tangential.field.lines must be a whole number from 1 to 10000 (is "
       "2.5)"},
      {"tangential = { kd = 1.0, field = { kind = \"spiral\", pitch = 0.04, speed = 0.1 } }",
       ":5:34: error: missing [s].tangential.field.centre"},
      {"disturbance = { kind = \"obstruction\", start = 0.1, end = 0.2 }",
       ":5:15: error: [s].disturbance: an obstruction pushes back along a path's tangent; on a "
       "set use kind = \"lock\""},
  };
  for (const auto& c : cases) {
    const std::string message = error(c.line);
    EXPECT_NE(message.find(file + c.message), std::string::npos)
        << c.line << "\n  gave: " << message << "\n  expected: " << file << c.message;
  }
  // theta and speed: one value per parameter.
  std::ofstream(file) << "[s]\nduration = 1.0\nstart = { theta = 0.3 }\n"
                         "transversal = { kp = [1.0], kd = [1.0] }\n";
  try {
    pfsim::load_scenario(file, "s", sphere);
    ADD_FAILURE() << "a scalar theta on a set loaded";
  } catch (const pfsim::ScenarioError& e) {
    EXPECT_NE(e.message.find(file + ":3:19: error: [s].start.theta (one value per set "
                                    "parameter) must be an array of numbers"),
              std::string::npos)
        << e.message;
  }
}

TEST(OutputTest, OutIsReplacedWholeAndForeignFilesAreKept) {
  const fs::path dir = fresh("atomic");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine";
  const std::string err = (dir / "err").string();
  EXPECT_EQ(run(kPfsim + " models/five_bar.toml --scenario position -q --out " + out.string() +
                " > /dev/null 2> " + err),
            2);
  EXPECT_NE(testing::read_file(err).find("notes.txt"), std::string::npos)
      << testing::read_file(err);
  EXPECT_EQ(testing::read_file((out / "notes.txt").string()), "mine");
  fs::remove(out / "notes.txt");
  // Nor is a folder of the user's deleted, whatever its name.
  fs::create_directories(out / "figs.png");
  EXPECT_EQ(run(kPfsim + " models/five_bar.toml --scenario position -q --out " + out.string() +
                " > /dev/null 2> " + err),
            2);
  EXPECT_TRUE(fs::exists(out / "figs.png"));
  EXPECT_NE(testing::read_file(err).find("--out " + out.string() + ": it holds figs.png"),
            std::string::npos)
      << testing::read_file(err);
  EXPECT_EQ(testing::read_file(err).find("--force"), std::string::npos);
  fs::remove(out / "figs.png");
  EXPECT_EQ(run(kPfsim + " models/five_bar.toml --scenario position --out '' 2> /dev/null"), 2);
  EXPECT_EQ(run(kPfsim + " models/five_bar.toml --scenario position --every 0 2> /dev/null"), 2);
  // An earlier output of pfsim is replaced, and no temporary folder is left beside it.
  std::ofstream(out / "old.png") << "x";
  ASSERT_EQ(run(kPfsim + " models/five_bar.toml --scenario position -q --out " + out.string() +
                " > /dev/null"),
            0);
  EXPECT_FALSE(fs::exists(out / "old.png"));
  EXPECT_TRUE(fs::exists(out / "series.csv"));
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2);  // out and err
}

TEST(OutputTest, ATransversalOnlyRunHasNoTangentialFigures) {
  // The puck with one force (m = p - 1): no projection, no tangential law.
  const fs::path dir = fresh("transversal_only");
  std::ofstream(dir / "s.toml") << "[s]\nduration = 2.0\n"
                                   "start = { theta = 0.3, offset = [0.01, 0.0] }\n"
                                   "transversal = { kp = [100.0], kd = [20.0], ki = [0.0] }\n";
  const std::string json = (dir / "json").string();
  ASSERT_EQ(
      run(kPfsim + " models/puck_one_force_circle.toml --scenario s --scenarios " +
          (dir / "s.toml").string() + " --json -q --out " + (dir / "out").string() + " > " + json),
      0);
  const std::string text = testing::read_file(json);
  EXPECT_NE(text.find("\"final_tangential_error\": null"), std::string::npos) << text;
  EXPECT_LT(json_number(text, "max_abs_lambda"), 0.03);
  const std::string csv = testing::read_file((dir / "out" / "series.csv").string());
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t,q1,q2,dq1,dq2,u1,xi1,xi2,y1,y2,observer_error,status,distance");
  EXPECT_FALSE(fs::exists(dir / "out" / "eta.png"));
  EXPECT_TRUE(fs::exists(dir / "out" / "xi.png"));
  std::ofstream(dir / "t.toml") << "[s]\nduration = 2.0\nstart = { theta = 0.3 }\n"
                                   "transversal = { kp = [100.0], kd = [20.0] }\n"
                                   "tangential = { kd = 1.0 }\n";
  const std::string err = (dir / "err").string();
  EXPECT_EQ(run(kPfsim + " models/puck_one_force_circle.toml --scenario s --scenarios " +
                (dir / "t.toml").string() + " > /dev/null 2> " + err),
            2);
  EXPECT_NE(testing::read_file(err).find("does not linearize the motion along the path"),
            std::string::npos);
}

// ---- model files that are not built in: plugins ------------------------------------------

#ifndef PFGEN_SANITIZE  // the plugins are compiled without the sanitizers: tested in Release

std::string without_wall_time(std::string json) {
  return std::regex_replace(json, std::regex("\"wall_seconds\": [-+0-9.eE]+"), "");
}

TEST(PluginTest, AnEditedModelFileIsSimulatedAsWritten) {
  // A copy of five_bar.toml with links 4 times as heavy, its name unchanged: not the
  // built-in code, a plugin, whose functions are its own (not pfsim's five_bar::dynamics of
  // the same name). Two runs at once on an empty cache build it once and give the same
  // result; a third finds it.
  const fs::path dir = fresh("edited");
  fs::create_directories(dir / "scenarios");
  std::string model = testing::read_file("models/five_bar.toml");
  const std::string light = "kinetic = \"1/2*M11*dq1^2 + 1/2*M22*dq2^2\"";
  const std::size_t at = model.find(light);
  ASSERT_NE(at, std::string::npos);
  model.replace(at, light.size(), "kinetic = \"1/2*4*M11*dq1^2 + 1/2*4*M22*dq2^2\"");
  std::ofstream(dir / "five_bar.toml") << model;
  fs::copy_file("models/scenarios/five_bar.toml", dir / "scenarios" / "five_bar.toml");
  const std::string command = kPfsim + " " + (dir / "five_bar.toml").string() +
                              " --scenario velocity --json --cache " + (dir / "cache").string();
  ASSERT_EQ(run("(" + command + " > " + (dir / "a.json").string() + " 2> " +
                (dir / "a.err").string() + " & " + command + " > " + (dir / "b.json").string() +
                " 2> " + (dir / "b.err").string() + "; wait $!) && exit $?"),
            0);
  const std::string a = testing::read_file((dir / "a.json").string());
  const std::string b = testing::read_file((dir / "b.json").string());
  EXPECT_EQ(without_wall_time(a), without_wall_time(b));
  // Four times the inertia needs about four times the torque (15.23 N m, plus friction).
  EXPECT_NEAR(json_number(a, "max_abs_u"), 61.49, 0.01) << a;
  EXPECT_NE(a.find("\"ok\": true"), std::string::npos);
  const std::string builds =
      testing::read_file((dir / "a.err").string()) + testing::read_file((dir / "b.err").string());
  EXPECT_NE(builds.find("pfsim: building the simulation of"), std::string::npos) << builds;
  const std::string err = (dir / "c.err").string();
  ASSERT_EQ(run(command + " > /dev/null 2> " + err), 0);
  EXPECT_EQ(testing::read_file(err), "");  // cached
  int plugins = 0;
  for (const auto& e : fs::directory_iterator(dir / "cache" / "plugins"))
    plugins += e.path().extension() == ".so";
  EXPECT_EQ(plugins, 1);
  // The unedited file is the built-in model: 15.23 N m, no plugin.
  const std::string builtin = (dir / "builtin.json").string();
  ASSERT_EQ(run(kPfsim + " models/five_bar.toml --scenario velocity --json --cache " +
                (dir / "none").string() + " > " + builtin),
            0);
  EXPECT_NEAR(json_number(testing::read_file(builtin), "max_abs_u"), 15.23, 0.01);
  EXPECT_FALSE(fs::exists(dir / "none"));
}

TEST(PluginTest, AnArmDrivenOutOfItsWorkspaceFails) {
  // Moving along the line at 0.2 m/s reaches full stretch at 2.6 s; the torque diverges.
  const fs::path dir = fresh("diverges");
  const std::string cache = (fs::path(::testing::TempDir()) / "pfsim_cache").string();
  const std::string model = " tests/models/two_link_line.toml --json --cache " + cache;
  const std::string json = (dir / "json").string();
  EXPECT_EQ(run(kPfsim + model + " --scenario too_far > " + json + " 2> /dev/null"), 1);
  const std::string text = testing::read_file(json);
  EXPECT_NE(text.find("\"ok\": false"), std::string::npos) << text;
  EXPECT_NEAR(json_number(text, "time"), 2.6, 0.05) << text;
  EXPECT_NE(text.find("is beyond the bound 100000"), std::string::npos) << text;
  EXPECT_EQ(run(kPfsim + model + " --scenario short > " + json + " 2> /dev/null"), 0);
  EXPECT_LT(json_number(testing::read_file(json), "max_abs_lambda"), 1e-9);
}

TEST(PluginTest, ModelErrorsAndBuildFailuresAreClear) {
  const fs::path dir = fresh("broken");
  std::ofstream(dir / "arm.toml") << "name = \"arm\"\n[parameters]\nm = \n";
  std::ofstream(dir / "s.toml") << "[s]\nduration = 1.0\nq0 = [0.0]\n";
  const std::string err = (dir / "err").string();
  const std::string args = " --scenario s --scenarios " + (dir / "s.toml").string() + " --cache " +
                           (dir / "cache").string() + " > /dev/null 2> " + err;
  EXPECT_EQ(run(kPfsim + " " + (dir / "arm.toml").string() + args), 2);
  EXPECT_NE(testing::read_file(err).find((dir / "arm.toml").string() + ":3:"), std::string::npos)
      << testing::read_file(err);
  // A name that is not an identifier is pfgen's positioned error, not a path of pfsim's.
  std::ofstream(dir / "escape.toml") << "name = \"../../escaped\"\n";
  EXPECT_EQ(run(kPfsim + " " + (dir / "escape.toml").string() + args), 2);
  EXPECT_NE(testing::read_file(err).find("escape.toml:1:8: error: name \"../../escaped\" must be"),
            std::string::npos)
      << testing::read_file(err);
  for (const auto& e : fs::recursive_directory_iterator(dir)) {  // cache/plugins/../../ is dir
    if (e.path().filename().string().find("escaped") != std::string::npos) {
      ADD_FAILURE() << "pfsim made " << e.path();
      break;
    }
  }
  // A compiler that is not there is named.
  std::string model = testing::read_file("models/five_bar.toml");
  std::ofstream(dir / "five_bar.toml") << model << "\n# edited\n";
  EXPECT_EQ(run("PFSIM_CXX=/nonexistent/c++ " + kPfsim + " " + (dir / "five_bar.toml").string() +
                " --scenario velocity --scenarios models/scenarios/five_bar.toml --cache " +
                (dir / "cache").string() + " > /dev/null 2> " + err),
            2);
  EXPECT_NE(testing::read_file(err).find("the C++ compiler /nonexistent/c++ that pfsim was "
                                         "configured with is not there"),
            std::string::npos)
      << testing::read_file(err);
  // A compiler that fails: its command and output are shown.
  EXPECT_EQ(run("PFSIM_CXX=/bin/false " + kPfsim + " " + (dir / "five_bar.toml").string() +
                " --scenario velocity --scenarios models/scenarios/five_bar.toml --cache " +
                (dir / "cache").string() + " > /dev/null 2> " + err),
            2);
  EXPECT_NE(testing::read_file(err).find("building the plugin failed: `/bin/false -std=c++17"),
            std::string::npos)
      << testing::read_file(err);
}

// The columns of a pfsim series.csv, by name, after `from` seconds.
std::map<std::string, std::vector<double>> series_after(const fs::path& csv, double from) {
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> names;
  for (std::size_t at = 0; at != std::string::npos;) {
    const std::size_t comma = header.find(',', at);
    names.push_back(header.substr(at, comma == std::string::npos ? comma : comma - at));
    at = comma == std::string::npos ? comma : comma + 1;
  }
  std::map<std::string, std::vector<double>> columns;
  for (std::string line; std::getline(in, line);) {
    std::istringstream row(line);
    std::vector<double> values;
    for (std::string cell; std::getline(row, cell, ',');) values.push_back(std::stod(cell));
    if (values.empty() || values[0] < from) continue;
    for (std::size_t i = 0; i < names.size() && i < values.size(); ++i)
      columns[names[i]].push_back(values[i]);
  }
  return columns;
}

TEST(PluginTest, TheFiveBarOnASplineThroughItsCircleStaysOnTheCircle) {
  // 64 waypoints on the circle of models/five_bar.toml, the velocity scenario: after it has
  // settled the tip stays within 1e-4 m of the true circle (the spline itself is within
  // about 1e-8 m of it, tests/path_test.cpp).
  const fs::path dir = fresh("circle64");
  ASSERT_EQ(run(kPfsim + " tests/models/five_bar_circle64.toml --scenario velocity --cache " +
                (dir / "cache").string() + " --out " + (dir / "out").string() +
                " > /dev/null 2> /dev/null"),
            0);
  const auto c = series_after(dir / "out" / "series.csv", 1.5);
  ASSERT_GT(c.at("y1").size(), 2000u);
  double worst = 0;
  for (std::size_t i = 0; i < c.at("y1").size(); ++i)
    worst = std::max(worst, std::abs(std::hypot(c.at("y1")[i], c.at("y2")[i]) - 0.05));
  EXPECT_LT(worst, 1e-4);
  std::printf("five_bar_circle64 velocity: max ||y| - r| after 1.5 s = %.3e m\n", worst);
}

TEST(PluginTest, AnOpenWaypointPathIsFollowedToNearItsEndsAndNotOffThem) {
  // 0.2 m/s towards each end of a 0.75 m spline: the reference is brought to zero over the
  // last tenth of the way, so the run stays ok and pi stops short of each end.
  const fs::path dir = fresh("open_path");
  const std::string json = (dir / "json").string();
  ASSERT_EQ(run(kPfsim + " tests/models/puck_s_curve.toml --scenario forward_and_back --json " +
                "--cache " + (dir / "cache").string() + " --out " + (dir / "out").string() + " > " +
                json + " 2> /dev/null"),
            0)
      << testing::read_file(json);
  EXPECT_NE(testing::read_file(json).find("\"ok\": true"), std::string::npos);
  EXPECT_LT(json_number(testing::read_file(json), "max_abs_lambda"), 1e-3);
  const auto c = series_after(dir / "out" / "series.csv", 0.0);
  const auto& eta = c.at("eta1");
  const double top = *std::max_element(eta.begin(), eta.end());
  const double bottom = *std::min_element(eta.begin(), eta.end());
  double interval_end = 0;
  for (int k = 0; k + 1 < 11; ++k) {
    interval_end += std::hypot(0.06, 0.1 * (std::sin(0.48 * (k + 1)) - std::sin(0.48 * k)));
  }
  std::printf("open path of length %.4f m: pi from %.4f to %.4f m\n", interval_end, bottom, top);
  EXPECT_LT(top, interval_end * 0.985);
  EXPECT_GT(top, interval_end * 0.9);
  EXPECT_GT(bottom, interval_end * 0.015);
  EXPECT_LT(bottom, interval_end * 0.1);
  // The redundant three-link arm to the end of its open seam (models/): ok, on the seam.
  ASSERT_EQ(run(kPfsim + " models/three_link_arm_seam.toml --scenario seam --json --cache " +
                (dir / "cache").string() + " > " + json + " 2> /dev/null"),
            0)
      << testing::read_file(json);
  EXPECT_LT(json_number(testing::read_file(json), "max_abs_lambda"), 1e-6);
}

#endif  // PFGEN_SANITIZE

}  // namespace
}  // namespace pfgen
