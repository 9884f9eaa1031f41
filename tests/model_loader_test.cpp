// Model loading: the thesis' models load with the right counts; file order of
// parameters; every broken model of tests/bad_models gets its exact diagnostics.
#include "pfgen/model/model_loader.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pfgen/mechanics/model_validation.hpp"
#include "pfgen/model/cpp_names.hpp"
#include "pfgen/model/parameter_plausibility.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::read_file;
using testing::run_pfgen;
using testing::source_path;

struct Counts {
  const char* file;
  std::size_t n, m, p;
  bool projection;
};

TEST(ModelLoaderTest, ThesisModelsLoadWithTheirCounts) {
  const Counts expected[] = {
      {"models/five_bar.toml", 2, 2, 2, true},
      {"models/flexible_five_bar.toml", 6, 3, 3, true},
      {"models/puck_circle.toml", 2, 2, 2, true},
      {"models/puck_one_force_circle.toml", 2, 1, 2, false},
      {"models/puck_one_force_line.toml", 2, 1, 2, false},
      {"models/puck_rotation_line.toml", 3, 2, 2, false},
      {"models/three_link_arm.toml", 3, 3, 2, true},
      {"models/pendubot_line.toml", 2, 1, 2, true},
      {"models/ur5_circle.toml", 6, 6, 3, true},
      {"models/panda_line.toml", 7, 7, 3, true},
  };
  for (const auto& c : expected) {
    SCOPED_TRACE(c.file);
    const Model m = load_model(source_path(c.file));
    EXPECT_EQ(m.dof(), c.n);
    EXPECT_EQ(m.inputs(), c.m);
    EXPECT_EQ(m.outputs(), c.p);
    EXPECT_EQ(m.has_projection(), c.projection);
    EXPECT_EQ(m.constraint.size(), c.p - 1);
    EXPECT_EQ(m.seed.size(), c.n);
  }
}

TEST(ModelLoaderTest, EveryModelInModelsDirectoryLoads) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(source_path("models"))) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(load_valid_model(entry.path().string()));
    ++count;
  }
  EXPECT_GE(count, 7);
}

TEST(ModelLoaderTest, UnitsAndSketchesHaveTheirDefaults) {
  const Model five_bar = load_model(source_path("models/five_bar.toml"));
  EXPECT_EQ(five_bar.units.output, "m");
  EXPECT_EQ(five_bar.units.coordinates, (std::vector<std::string>{"rad", "rad"}));
  EXPECT_EQ(five_bar.units.inputs, (std::vector<std::string>{"N m", "N m"}));
  EXPECT_EQ(five_bar.units.projection, "m");
  EXPECT_EQ(five_bar.units.constraint, "m^2");
  ASSERT_EQ(five_bar.sketch_points.size(), 4u);
  EXPECT_EQ(five_bar.sketch_lines, (std::vector<std::vector<int>>{{0, 1, 2, 3, 0}}));
  // Without [units]: metres for y and pi, nothing given for q and u; no sketch.
  const Model puck = load_model(source_path("models/puck_circle.toml"));
  EXPECT_EQ(puck.units.coordinates, (std::vector<std::string>{"", ""}));
  EXPECT_EQ(puck.units.output, "m");
  EXPECT_TRUE(puck.sketch_points.empty());
  // A robot: its joints' units, and its link frames as the sketch (the base, then the
  // origins of the UR5's frames), 3 coordinates each, one polyline.
  const Model ur5 = load_model(source_path("models/ur5_circle.toml"));
  EXPECT_EQ(ur5.units.coordinates, std::vector<std::string>(6, "rad"));
  EXPECT_EQ(ur5.units.inputs, std::vector<std::string>(6, "N m"));
  ASSERT_GE(ur5.sketch_points.size(), 7u);
  EXPECT_EQ(ur5.sketch_points[0].size(), 3u);
  ASSERT_EQ(ur5.sketch_lines.size(), 1u);
  EXPECT_EQ(ur5.sketch_lines[0].size(), ur5.sketch_points.size());
}

TEST(ModelLoaderTest, ParametersAreEvaluatedInFileOrderNotKeyOrder) {
  const std::string text = R"toml(name = "order"
[parameters]
z = 2
a = "3*z"
b = "a + z/4"
[coordinates]
q = ["q1", "q2"]
[lagrangian]
kinetic = "1/2*a*(dq1^2 + dq2^2)"
[inputs]
u = ["u1", "u2"]
[output]
y = ["q1", "q2"]
[path]
constraint = ["y1 - y2"]
)toml";
  const Model m = load_model_from_string(text, "order.toml");
  ASSERT_EQ(m.parameters.size(), 3u);
  EXPECT_EQ(m.parameters[0].name, "z");
  EXPECT_EQ(m.parameters[1].name, "a");
  EXPECT_DOUBLE_EQ(m.parameters[1].value, 6.0);
  EXPECT_DOUBLE_EQ(m.parameters[2].value, 6.5);
  // Overriding z re-evaluates the parameters defined from it.
  const auto v = m.parameter_values({{"z", 4.0}});
  EXPECT_DOUBLE_EQ(v[1], 12.0);
  EXPECT_DOUBLE_EQ(v[2], 13.0);
  EXPECT_EQ(m.dq[0].get_name(), "dq1");             // default velocity names
  EXPECT_TRUE(m.forces[1].value.is_equal(m.u[1]));  // default forces = u when m == N
}

// tests/bad_models: broken models; tests/hostile_models: the reproductions of issue 14
// (injection, names, numbers), each with a comment saying which item it is;
// tests/hostile_urdfs: [robot] models whose URDF (in urdf/) cannot be used; tests/bad_waypoints:
// waypoint paths that cannot be used, whose CSV errors name the CSV (next to the model).
TEST(ModelLoaderTest, ParameterNamesSayWhichMustBePositive) {
  for (const char* mass : {"m", "m1", "m_tip", "M", "M22", "mass", "Mass2"})
    EXPECT_EQ(physical_kind(mass), "mass") << mass;
  for (const char* length : {"l", "l1", "L2", "lc1", "length", "len_3"})
    EXPECT_EQ(physical_kind(length), "length") << length;
  for (const char* inertia : {"I", "I1", "J2", "Izz", "Ixx_1", "inertia"})
    EXPECT_EQ(physical_kind(inertia), "inertia") << inertia;
  // Names that may well be negative: offsets, angles, semi-axes, products of inertia, damping.
  for (const char* other : {"cx", "a", "b", "b1", "r", "phi", "Ixy", "mu", "lambda", "g0", "h"})
    EXPECT_EQ(physical_kind(other), std::nullopt) << other;
}

TEST(ModelLoaderTest, BadModelsGetTheirExactDiagnosticsAndExitStatus2) {
  int count = 0;
  std::vector<std::filesystem::directory_entry> entries;
  for (const char* folder :
       {"tests/bad_models", "tests/hostile_models", "tests/hostile_urdfs", "tests/bad_waypoints"}) {
    for (const auto& e : std::filesystem::directory_iterator(source_path(folder))) {
      entries.push_back(e);
    }
  }
  for (const auto& entry : entries) {
    if (entry.path().extension() != ".toml") continue;
    const std::string relative = entry.path().parent_path().parent_path().filename().string() +
                                 "/" + entry.path().parent_path().filename().string() + "/" +
                                 entry.path().filename().string();
    SCOPED_TRACE(relative);
    std::string expected_path = entry.path().string();
    expected_path.replace(expected_path.size() - 5, 5, ".err");
    const std::string expected = read_file(expected_path);
    ASSERT_FALSE(expected.empty()) << "missing " << expected_path;
    std::string out, err;
    EXPECT_EQ(run_pfgen({"check", relative}, out, err), 2);
    EXPECT_EQ(err, expected);
    EXPECT_EQ(out, "");
    // Every line is FILE:LINE:COL: error: ... or FILE: error: ...
    std::istringstream lines(err);
    for (std::string line; std::getline(lines, line);) {
      // The model's own lines, or a CSV's next to it (tests/bad_waypoints).
      const std::string file = line.substr(0, line.find(':'));
      const bool csv = file.size() > 4 && file.compare(file.size() - 4, 4, ".csv") == 0 &&
                       file.rfind(relative.substr(0, relative.rfind('/') + 1), 0) == 0;
      EXPECT_TRUE(csv || line.rfind(relative + ":", 0) == 0) << line;
      EXPECT_NE(line.find(": error: "), std::string::npos) << line;
    }
    ++count;
  }
  EXPECT_GE(count, 70);
}

TEST(ModelLoaderTest, AllErrorsOfAFileAreReportedTogether) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", "tests/bad_models/reserved_names.toml"}, out, err), 2);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 7);
}

std::string repeat(const std::string& piece, std::size_t times) {
  std::string s;
  s.reserve(piece.size() * times);
  for (std::size_t i = 0; i < times; ++i) s += piece;
  return s;
}

TEST(ModelLoaderTest, HostileExpressionsInAFileGiveExitStatus2FromTheRealBinary) {
  const std::string base = read_file(source_path("models/puck_circle.toml"));
  const std::string dir = ::testing::TempDir();
  struct Case {
    std::string name, from, to, message;
  };
  const std::string deep = std::string(200000, '(') + "x1" + std::string(200000, ')');
  const Case cases[] = {
      {"deep.toml", "y = [\"x1\", \"x2\"]", "y = [\"" + deep + "\", \"x2\"]",
       "is nested deeper than 256 levels"},
      {"power.toml", "y = [\"x1\", \"x2\"]", "y = [\"x1^100000000\", \"x2\"]",
       "exponent in [output].y[0] is too large"},
      {"long.toml", "y = [\"x1\", \"x2\"]", "y = [\"x1" + std::string(1 << 21, ' ') + "\", \"x2\"]",
       "is longer than 1048576 bytes"},
      {"ten_megabytes.toml", "y = [\"x1\", \"x2\"]",
       "y = [\"x1" + repeat("+x1", 3500000) + "\", \"x2\"]",
       "expression in [output].y[0] is longer than 1048576 bytes"},
      {"huge_file.toml", "# The magnetized", "#" + std::string(17 << 20, 'x'),
       "error: file is larger than 16777216 bytes"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    std::string text = base;
    ASSERT_NE(text.find(c.from), std::string::npos);
    text.replace(text.find(c.from), c.from.size(), c.to);
    const std::string path = dir + "/" + c.name;
    std::ofstream(path) << text;
    const std::string command = std::string(PFGEN_BINARY) + " check " + path + " > " + dir +
                                "/out.txt 2> " + dir + "/err.txt";
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    const std::string err = read_file(dir + "/err.txt");
    EXPECT_NE(err.find(path + ":"), std::string::npos) << err;
    EXPECT_NE(err.find(c.message), std::string::npos) << err;
    EXPECT_EQ(read_file(dir + "/out.txt"), "");
  }
}

TEST(ModelLoaderTest, MissingFileIsAnError) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", "tests/bad_models/no_such_file.toml"}, out, err), 2);
  EXPECT_EQ(err, "tests/bad_models/no_such_file.toml: error: cannot open file\n");
}

TEST(ModelLoaderTest, NameValidation) {
  EXPECT_TRUE(is_identifier("q_1"));
  EXPECT_FALSE(is_identifier("1q"));
  EXPECT_FALSE(is_identifier("a-b"));
  EXPECT_TRUE(is_reserved_cpp_name("int"));
  EXPECT_TRUE(is_reserved_cpp_name("_Foo"));
  EXPECT_TRUE(is_reserved_cpp_name("a__b"));
  EXPECT_FALSE(is_reserved_cpp_name("_foo"));
  EXPECT_FALSE(is_reserved_cpp_name("M11"));
}

TEST(ModelLoaderTest, WaypointsComeInlineOrFromACsvThatIsPartOfTheModel) {
  const Model m = load_model(source_path("tests/models/puck_outline.toml"));
  ASSERT_TRUE(m.has_waypoints());
  EXPECT_TRUE(m.closed);
  ASSERT_EQ(m.waypoints->points.size(), 12u);
  EXPECT_DOUBLE_EQ(m.waypoints->points[1][0], 0.09);
  EXPECT_DOUBLE_EQ(m.waypoints->points[11][1], -0.06);
  EXPECT_EQ(m.waypoints->csv, "puck_outline.csv");
  EXPECT_TRUE(m.constraint.empty());
  // The same points inline: the same path, but the CSV's bytes are in the file's hash.
  const std::string dir = ::testing::TempDir() + "/waypoints_inline";
  std::filesystem::create_directories(dir);
  std::string text = read_file(source_path("tests/models/puck_outline.toml"));
  std::string points = "[";
  for (const auto& p : m.waypoints->points)
    points += "[" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + "], ";
  points += "]";
  text.replace(text.find("\"puck_outline.csv\""), 18, points);
  testing::write_file(dir + "/inline.toml", text);
  const Model inline_model = load_model(dir + "/inline.toml");
  ASSERT_TRUE(inline_model.has_waypoints());
  EXPECT_EQ(inline_model.waypoints->points, m.waypoints->points);
  EXPECT_TRUE(inline_model.waypoints->csv.empty());
  testing::write_file(dir + "/puck_outline.csv",
                      read_file(source_path("tests/models/puck_outline.csv")) + "# edited\n");
  testing::write_file(dir + "/from_csv.toml",
                      read_file(source_path("tests/models/puck_outline.toml")));
  EXPECT_NE(load_model(dir + "/from_csv.toml").content_hash, m.content_hash);
}

TEST(ModelLoaderTest, AHugeWaypointFileIsRefusedBeforeItIsRead) {
  const std::string dir = ::testing::TempDir() + "/waypoints_huge";
  std::filesystem::create_directories(dir);
  {
    std::ofstream csv(dir + "/puck_outline.csv");
    for (int i = 0; i < 540000; ++i) csv << 0.1 * std::cos(i * 1e-5) << ", " << i * 1e-6 << "\n";
  }
  ASSERT_GT(std::filesystem::file_size(dir + "/puck_outline.csv"), 10u << 20);
  testing::write_file(dir + "/m.toml", read_file(source_path("tests/models/puck_outline.toml")));
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", dir + "/m.toml"}, out, err), 2);
  EXPECT_NE(err.find("puck_outline.csv: error: the waypoint file is larger than 2097152 bytes"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("m.toml:20:13: error: [path].waypoints: cannot read \"puck_outline.csv\""),
            std::string::npos)
      << err;
  EXPECT_EQ(out, "");
}

TEST(ModelLoaderTest, AWaypointModelIsCheckedAlongItsSpline) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", "tests/models/puck_outline.toml"}, out, err), 0) << err;
  EXPECT_NE(out.find("waypoint path: tube of unique projection"), std::string::npos) << out;
  EXPECT_NE(out.find("the seed's output is"), std::string::npos) << out;
  EXPECT_NE(out.find("(3.15) transversal: holds, smallest margin 1"), std::string::npos) << out;
  EXPECT_EQ(err, "");
}

}  // namespace
}  // namespace pfgen
