// Sets of dimension c > 1 (docs/sets.md, issue 19): the model format, check over the grid
// of the parameters' box with the generalized (3.15), and paths (c = 1) unchanged byte for
// byte. (Lie derivatives of lambda and of both pi components against finite differences:
// control_test's LieDerivativeTest on the sphere and plane models.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "pfgen/emit/emit.hpp"
#include "pfgen/model/model_loader.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::read_file;
using testing::run_pfgen;
using testing::source_path;

// The model file `relative` with each (from, to) replaced once, written to the test's
// temporary folder as `name`; its path.
std::string written_with(const std::string& relative, const std::string& name,
                         const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = read_file(source_path(relative));
  for (const auto& [from, to] : edits) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const std::string path = ::testing::TempDir() + name;
  testing::write_file(path, text);
  return path;
}

// check --json and eval --json of the thesis' models (and a waypoint path in the plane and
// in space) as they were before sets existed: tests/data/c1_golden, written by pfgen at
// 8e353ae.
TEST(SetTest, PathsKeepTheirOutputsByteForByte) {
  for (const char* model : {"five_bar", "flexible_five_bar", "flexible_five_bar_computed",
                            "five_bar_waypoints", "ur5_seam"}) {
    SCOPED_TRACE(model);
    std::string out, err;
    ASSERT_EQ(run_pfgen({"check", "models/" + std::string(model) + ".toml", "--json"}, out, err), 0)
        << err;
    EXPECT_EQ(out,
              read_file(source_path("tests/data/c1_golden/" + std::string(model) + ".check.json")));
  }
  std::string out, err;
  ASSERT_EQ(
      run_pfgen({"eval", "models/five_bar.toml", "--q", "1.2,2.9", "--dq", "0.3,-0.4"}, out, err),
      0);
  EXPECT_EQ(out, read_file(source_path("tests/data/c1_golden/five_bar.eval.json")));
  ASSERT_EQ(run_pfgen({"eval", "models/flexible_five_bar.toml", "--q",
                       "0.1,-1.7,0.12,0.01,0.02,0.03", "--dq", "0.1,0.2,0.3,0.4,0.5,0.6"},
                      out, err),
            0);
  EXPECT_EQ(out, read_file(source_path("tests/data/c1_golden/flexible_five_bar.eval.json")));
}

TEST(SetTest, APathWrittenWithArraysOfOneIsTheSamePath) {
  // parameter, interval, closed and projection as arrays of one entry (the set form with
  // c = 1) give the five-bar's check byte for byte.
  const std::string model = written_with(
      "models/five_bar.toml", "pfgen_five_bar_arrays.toml",
      {{"interval = [0, \"2*Pi*r\"]", "interval = [[0, \"2*Pi*r\"]]\nparameter = [\"theta\"]"},
       {"closed = true", "closed = [true]"},
       {"projection = \"r*atan2(y2, y1)\"", "projection = [\"r*atan2(y2, y1)\"]"}});
  std::string out, err, expected;
  ASSERT_EQ(run_pfgen({"check", "models/five_bar.toml", "--json"}, expected, err), 0);
  EXPECT_EQ(run_pfgen({"check", model, "--json"}, out, err), 0) << err;
  std::filesystem::remove(model);
  EXPECT_EQ(out, expected);
}

TEST(SetTest, TheSphereLoadsWithTwoParametersAndTwoProjections) {
  const Model m = load_model("models/spatial_arm_sphere.toml");
  EXPECT_EQ(m.set_dimension(), 2u);
  ASSERT_EQ(m.set_parameters.size(), 2u);
  EXPECT_EQ(m.set_parameters[0].name, "u");
  EXPECT_EQ(m.set_parameters[1].name, "v");
  EXPECT_TRUE(m.set_parameters[0].closed);
  EXPECT_FALSE(m.set_parameters[1].closed);
  EXPECT_EQ(m.constraint.size(), 1u);
  EXPECT_EQ(m.projections.size(), 2u);
  EXPECT_EQ(m.samples, kSetSamplesPerParameter);  // 32 x 32 by default
  EXPECT_EQ(m.theta_name, "u");
}

// The arm keeps its tip on a sphere around its shoulder: both conditions hold at every one
// of the 32 x 32 grid points, each reached by continuation from a neighbour.
TEST(SetTest, BothConditionsHoldOverTheSphere) {
  std::string out, err;
  ASSERT_EQ(
      run_pfgen({"check", "models/spatial_arm_sphere.toml", "--json", "--require", "tangential"},
                out, err),
      0)
      << err << out;
  for (const char* key :
       {"\"set_dimension\": 2", "\"samples\": 32", "\"reached\": 1024", "\"transversal_ok\": true",
        "\"tangential_ok\": true", "\"failures\": []", "\"inverse_kinematics_failures\": []"}) {
    EXPECT_NE(out.find(key), std::string::npos) << key << "\n" << out;
  }
  // The start carries both parameters: u = 0, v = 0.3 R.
  EXPECT_NE(out.find("\"parameters\": [0, 0.17999999999999999]"), std::string::npos) << out;
  ASSERT_EQ(run_pfgen({"check", "models/spatial_arm_sphere.toml"}, out, err), 0);
  EXPECT_NE(out.find("a set of dimension c = 2: lambda has p-c = 1 component, pi 2\n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("over the set of dimension 2 (a 32 x 32 grid of its parameters, checked "
                     "numerically):\n  starts at u = 0, v = 0.18 with q = ("),
            std::string::npos)
      << out;
}

// On the vertical plane through the base axis, the base yaw stops moving the tip where the
// tip crosses the axis, s = 0: (3.26) fails on that line and nowhere else, found by
// bisection between the grid's columns on each of its 16 rows; (3.15) holds throughout.
TEST(SetTest, TheTangentialConditionFailsExactlyOnTheBaseAxisLine) {
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "tests/models/spatial_arm_plane.toml", "--json"}, out, err), 0)
      << err;
  EXPECT_NE(out.find("\"transversal_ok\": true"), std::string::npos) << out;
  EXPECT_NE(out.find("\"tangential_ok\": false"), std::string::npos) << out;
  EXPECT_NE(out.find("\"reached\": 256"), std::string::npos) << out;
  const std::regex failure(
      R"re("theta": ([-0-9.e]+),\s*"parameters": \[([-0-9.e]+), ([-0-9.e]+)\],[^}]*"condition": "([0-9.a-z_]+)")re");
  std::vector<double> heights;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), failure);
       it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    EXPECT_EQ(m[4], "3.26") << m[0];
    EXPECT_EQ(std::stod(m[1]), std::stod(m[2]));  // theta is the first parameter
    EXPECT_LT(std::abs(std::stod(m[2])), 1e-9) << m[0];
    heights.push_back(std::stod(m[3]));
  }
  ASSERT_EQ(heights.size(), 16u) << out;
  std::sort(heights.begin(), heights.end());  // the failures are listed by theta = s
  for (std::size_t k = 0; k < heights.size(); ++k)
    EXPECT_NEAR(heights[k], 0.2 + 0.4 * static_cast<double>(k) / 15, 1e-12) << k;
  EXPECT_EQ(run_pfgen({"check", "tests/models/spatial_arm_plane.toml", "--require", "tangential"},
                      out, err),
            1);
  EXPECT_EQ(run_pfgen({"check", "tests/models/spatial_arm_plane.toml", "--require", "transversal"},
                      out, err),
            0);
}

// One process emitting a path and then a set (the fuzzer does, a tool embedding pfgen may):
// the set's curve sizes are its own (the emitter once kept the first model's in a static).
TEST(SetTest, APathEmittedFirstLeavesASetItsOwnSizes) {
  for (const char* file : {"models/five_bar.toml", "models/spatial_arm_sphere.toml"}) {
    const testing::Derived d = testing::derive(file);
    EmitOptions options;
    options.tests = SelfTest::plain;
    GeneratedFiles files;
    ASSERT_NO_THROW(files = emit_controller(d.model, d.mechanics, d.control, options)) << file;
    EXPECT_EQ(files.header.find("kSetDimension = 2;") != std::string::npos,
              d.model.set_dimension() == 2)
        << file;
  }
}

// A tilted plane whose box stays clear of the base axis: both conditions hold at all 256
// grid points. (Widened to a in [-0.35, 0.35], the box holds the one point where the tip
// crosses the axis, an isolated zero of det(dh g_v) that changes sign along no grid line:
// the grid sees it only as a small margin, 0.0896; docs/sets.md.)
TEST(SetTest, OnATiltedPlaneClearOfTheBaseAxisBothConditionsHold) {
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "tests/models/spatial_arm_tilted_plane.toml", "--json", "--require",
                       "tangential"},
                      out, err),
            0)
      << err;
  for (const char* text : {"\"set_dimension\": 2", "\"reached\": 256", "\"transversal_ok\": true",
                           "\"tangential_ok\": true", "\"min_margin_3_15\": 1.26889",
                           "\"min_margin_3_26\": 0.82764"}) {
    EXPECT_NE(out.find(text), std::string::npos) << text << "\n" << out;
  }
  const std::string wide =
      written_with("tests/models/spatial_arm_tilted_plane.toml", "pfgen_tilted_wide.toml",
                   {{"[[0.0, 0.35], [-0.3, 0.3]]", "[[-0.35, 0.35], [-0.3, 0.3]]"}});
  EXPECT_EQ(run_pfgen({"check", wide, "--json"}, out, err), 0) << err;
  std::filesystem::remove(wide);
  EXPECT_NE(out.find("\"min_margin_3_26\": 0.08961"), std::string::npos) << out;
}

// One input (the elbow) and a box over the poles, where the polar parameterization
// degenerates and K turns over: (3.15) holds everywhere (a sign flip of det [dh g_v | K]
// between neighbours is not a failure unless the margin says so).
TEST(SetTest, ThePolesOfASphereAreNoFalseFailures) {
  const std::string model = written_with(
      "models/spatial_arm_sphere.toml", "pfgen_sphere_poles.toml",
      {{"u = [\"u1\", \"u2\", \"u3\"]", "u = [\"u3\"]\nforces = [\"0\", \"0\", \"u3\"]"},
       {"[\"0.3*R\", \"2.8*R\"]]", "[0, \"Pi*R\"]]"}});
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", model, "--json", "--require", "transversal"}, out, err), 0) << err;
  std::filesystem::remove(model);
  EXPECT_NE(out.find("\"transversal_ok\": true"), std::string::npos) << out;
  EXPECT_NE(out.find("\"reached\": 1024"), std::string::npos) << out;
}

// The report of a set: the derivation with its c components of pi, the check over the grid,
// and the map over the parameters' box from check's grid (the plane's (3.26) fails on the
// line s = 0, its 16 zeros located between grid points).
TEST(SetTest, TheReportMapsTheConditionsOverTheSetsParameters) {
  const std::string dir = ::testing::TempDir() + "pfgen_plane_report";
  std::filesystem::remove_all(dir);
  std::string out, err;
  ASSERT_EQ(run_pfgen({"report", "tests/models/spatial_arm_plane.toml", "-o", dir, "-q"}, out, err),
            0)
      << err;
  const std::string md = testing::read_file(dir + "/spatial_arm_plane.md");
  for (const char* text :
       {"a set of dimension c = 2 (λ has p − c = 1 component, π has 2)", "\\pi_{2}",
        "Over the set, at the 256 points of a grid of 16 per parameter",
        "Over the 16×16 points of the set's parameters (s, z)", "- (3.26) fails at s = "}) {
    EXPECT_NE(md.find(text), std::string::npos) << text;
  }
  // map.dat: 16 rows of 16 points over s in [-0.5, 0.5], z in [0.2, 0.6]; the (3.26) ratio is
  // smallest on the two columns beside s = 0, and the 16 located zeros all have |s| < 1e-9.
  std::ifstream map(dir + "/map.dat");
  std::string line;
  std::getline(map, line);
  int points = 0;
  double smallest = INFINITY, smallest_s = NAN;
  while (std::getline(map, line)) {
    if (line.empty()) continue;
    std::istringstream in(line);
    double s_value, z, r326, r315;
    in >> s_value >> z >> r326 >> r315;
    ++points;
    if (points == 1) {
      EXPECT_DOUBLE_EQ(s_value, -0.5);
      EXPECT_DOUBLE_EQ(z, 0.2);
    }
    EXPECT_GT(r315, 1e-3) << line;  // (3.15) holds everywhere
    if (r326 < smallest) {
      smallest = r326;
      smallest_s = s_value;
    }
  }
  EXPECT_EQ(points, 256);
  EXPECT_NEAR(std::abs(smallest_s), 1.0 / 30.0, 1e-9);  // the grid's nearest columns to s = 0
  // path.dat: (3.26)'s block of zeros, then (3.15)'s, empty.
  std::ifstream zeros(dir + "/path.dat");
  std::getline(zeros, line);
  int located = 0;
  while (std::getline(zeros, line) && !line.empty()) {
    std::istringstream in(line);
    double s_value, z;
    in >> s_value >> z;
    EXPECT_LT(std::abs(s_value), 1e-9) << line;
    ++located;
  }
  EXPECT_EQ(located, 16);
  std::string rest, next;
  while (std::getline(zeros, next)) rest += next + "\n";
  EXPECT_EQ(rest, "\n# zeros of det([dh*g_v | K]) (3.15) located between grid points: u v\n");
  EXPECT_NE(md.find("(3.26) fails at 0 and has 16 zeros between them, (3.15) fails at 0 and has 0"),
            std::string::npos)
      << md;
  const std::string gp = testing::read_file(dir + "/singularity_map.gp");
  EXPECT_NE(gp.find("set xlabel 's'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("[dh*g_v | K]"), std::string::npos) << gp;
  // The zeros on (3.26)'s panel only: (3.15) holds everywhere.
  EXPECT_NE(gp.find("'path.dat' index 0 using 1:2 with points"), std::string::npos) << gp;
  EXPECT_EQ(gp.find("'path.dat' index 1"), std::string::npos) << gp;
}

}  // namespace
}  // namespace pfgen
