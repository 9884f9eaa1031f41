// The command line contract (docs/cli.md): eval and check JSON keys, exit statuses, help.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::run_pfgen;

// The keys of a JSON object's top level, in order (our own writer: one key per line).
std::vector<std::string> top_level_keys(const std::string& json) {
  std::vector<std::string> keys;
  std::regex key("^  \"([A-Za-z0-9_]+)\": ");
  std::istringstream lines(json);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, key)) keys.push_back(m[1]);
  }
  return keys;
}

TEST(CliTest, EvalPrintsEveryKeyInOrder) {
  std::string out, err;
  ASSERT_EQ(
      run_pfgen({"eval", "models/five_bar.toml", "--q", "1.2,2.9", "--dq", "0.3,-0.4"}, out, err),
      0)
      << err;
  const std::vector<std::string> expected = {
      "q",           "dq", "M",  "C",     "G",      "dissipation", "B",
      "y",           "dh", "f",  "g",     "lambda", "Lf_lambda",   "Lf2_lambda",
      "LgLf_lambda", "xi", "pi", "Lf_pi", "Lf2_pi", "LgLf_pi",     "eta"};
  EXPECT_EQ(top_level_keys(out), expected);
  EXPECT_NE(out.find("\"g\": [[0, 0], [0, 0], [3.125, 0], [0, 20]]"), std::string::npos) << out;
  // lambda = (l1 cos q1 - l4 cos q2 - l4)^2 + (l1 sin q1 - l4 sin q2 - l1)^2 - r^2
  std::smatch lambda;
  ASSERT_TRUE(std::regex_search(out, lambda, std::regex("\"lambda\": \\[([-0-9.e]+)\\]"))) << out;
  const double lambda_expected = std::pow(0.3 * std::cos(1.2) - 0.593 * std::cos(2.9) - 0.593, 2) +
                                 std::pow(0.3 * std::sin(1.2) - 0.593 * std::sin(2.9) - 0.3, 2) -
                                 0.05 * 0.05;
  EXPECT_NEAR(std::stod(lambda[1]), lambda_expected, 1e-16);
  EXPECT_EQ(lambda[1].str().size(), 20u);  // 17 significant digits
  EXPECT_EQ(err, "");
}

TEST(CliTest, EvalWithoutProjectionHasNoPiGroup) {
  std::string out, err;
  ASSERT_EQ(
      run_pfgen({"eval", "models/puck_one_force_circle.toml", "--q=0.5,0.5", "--dq=1,0"}, out, err),
      0);
  const auto keys = top_level_keys(out);
  EXPECT_EQ(keys.back(), "xi");
  EXPECT_EQ(std::count(keys.begin(), keys.end(), "pi"), 0);
}

TEST(CliTest, EvalAcceptsConstantExpressionsAndParameterOverrides) {
  std::string out, err;
  ASSERT_EQ(
      run_pfgen({"eval", "models/five_bar.toml", "--q", "Pi/2,Pi", "--param", "r=0.1"}, out, err),
      0)
      << err;
  // At q = (pi/2, pi) the end-point is at the origin: lambda = -r^2.
  EXPECT_NE(out.find("\"lambda\": [-0.010000000000000002]"), std::string::npos) << out;
}

TEST(CliTest, EvalBadOptionsExitWith2) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"eval", "models/five_bar.toml", "--q", "1,2,3"}, out, err), 2);
  EXPECT_EQ(err, "pfgen: error: --q needs 2 comma-separated values, got 3\n");
  EXPECT_EQ(run_pfgen({"eval", "models/five_bar.toml", "--q", "1,zz"}, out, err), 2);
  EXPECT_EQ(err, "pfgen: error: --q[1]: unknown name \"zz\" in --q[1]\n");
  EXPECT_EQ(
      run_pfgen({"eval", "models/five_bar.toml", "--q", "1,2", "--param", "nope=1"}, out, err), 2);
  EXPECT_EQ(err, "pfgen: error: --param: the model has no parameter \"nope\"\n");
  EXPECT_EQ(run_pfgen({"eval", "models/five_bar.toml"}, out, err), 2);
  EXPECT_NE(err.find("--q is required"), std::string::npos) << err;
  EXPECT_EQ(run_pfgen({"frobnicate"}, out, err), 2);
}

TEST(CliTest, CheckSaysWhereItReachedThePathAndOnWhichBranch) {
  // Issue 20.3: the two-link arm seeded at full stretch (q2 = 0, where dh has rank 1).
  // check's damped inverse kinematics reaches the ellipse's start on the elbow-down branch
  // (a trust region keeps it from landing turns away), and says so; the emitted self-test
  // continues from the same configuration (self_plain_two_link_ellipse_test runs it).
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "tests/models/two_link_ellipse.toml"}, out, err), 0) << err;
  EXPECT_NE(out.find("  starts at theta = 0 with q = (1.02632, -1.21619) (reached from "
                     "[check].seed)\n"),
            std::string::npos)
      << out;
  ASSERT_EQ(run_pfgen({"check", "tests/models/two_link_ellipse.toml", "--json"}, out, err), 0);
  EXPECT_NE(out.find("\"start\": {"), std::string::npos) << out;
  EXPECT_NE(out.find("\"q\": [1.0263187909632243, -1.2161889227679905]"), std::string::npos) << out;
}

TEST(CliTest, CheckJsonHasTheContractKeys) {
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "models/five_bar.toml", "--json"}, out, err), 0) << err;
  const std::vector<std::string> expected = {"dof",
                                             "inputs",
                                             "outputs",
                                             "states",
                                             "manifold_dim",
                                             "relative_degree",
                                             "transversal_feasible",
                                             "tangential_feasible",
                                             "condition_3_15",
                                             "condition_3_26",
                                             "along_path"};
  EXPECT_EQ(top_level_keys(out), expected);
  for (const char* key :
       {"\"samples\": 256", "\"transversal_ok\": true", "\"tangential_ok\": true",
        "\"min_margin_3_15\": ", "\"min_margin_3_26\": ", "\"failures\": []",
        "\"expression\": \"l1*l4*sin(q1-q2)/(M11*M22)\"", "\"dof\": 2", "\"manifold_dim\": 2"}) {
    EXPECT_NE(out.find(key), std::string::npos) << key << "\n" << out;
  }
}

TEST(CliTest, CheckRequireGivesExitStatus1WhenThePropertyFails) {
  std::string out, err;
  EXPECT_EQ(
      run_pfgen({"check", "models/puck_rotation_line.toml", "--require", "transversal"}, out, err),
      0);
  EXPECT_EQ(
      run_pfgen({"check", "models/puck_rotation_line.toml", "--require", "tangential"}, out, err),
      1);
  EXPECT_NE(err.find("required property 'tangential' does not hold"), std::string::npos);
  EXPECT_EQ(run_pfgen({"check", "models/puck_one_force_circle.toml", "--require", "transversal"},
                      out, err),
            1);
  EXPECT_EQ(run_pfgen({"check", "models/five_bar.toml", "--require", "tangential"}, out, err), 0);
  EXPECT_EQ(run_pfgen({"check", "models/five_bar.toml", "--require", "sideways"}, out, err), 2);
}

TEST(CliTest, CheckTextSaysWhatWasCheckedNumerically) {
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "models/puck_one_force_circle.toml"}, out, err), 0);
  EXPECT_NE(out.find("along the path (256 samples, checked numerically)"), std::string::npos)
      << out;
  EXPECT_NE(out.find("fails (3.15) at theta = 1.57079633"), std::string::npos) << out;
  ASSERT_EQ(run_pfgen({"check", "bench/models/chain6.toml"}, out, err), 0);
  EXPECT_NE(out.find("checked numerically only"), std::string::npos) << out;
}

TEST(CliTest, HelpAndVersion) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"--help"}, out, err), 0);
  EXPECT_NE(out.find("eval"), std::string::npos);
  EXPECT_NE(out.find("check"), std::string::npos);
  EXPECT_EQ(run_pfgen({"eval", "--help"}, out, err), 0);
  EXPECT_NE(out.find("--dq"), std::string::npos);
  EXPECT_NE(out.find("--param"), std::string::npos);
  EXPECT_EQ(run_pfgen({"check", "--help"}, out, err), 0);
  EXPECT_NE(out.find("--require"), std::string::npos);
  EXPECT_EQ(run_pfgen({"--version"}, out, err), 0);
  EXPECT_EQ(out.rfind("pfgen ", 0), 0u);
}

// --quiet means the same on every subcommand: stdout keeps the result, stderr loses notes,
// warnings, progress and the closing summary, and the exit status is unchanged.
TEST(CliTest, QuietSilencesNotesAndWarningsOnEverySubcommand) {
  std::string out, err;
  const std::vector<std::string> singular_mass = {
      "eval", "models/five_bar.toml", "--q", "1,2", "--param", "M11=0"};
  EXPECT_EQ(run_pfgen(singular_mass, out, err), 1);
  EXPECT_NE(err.find("warning: some quantities are not finite"), std::string::npos) << err;
  std::vector<std::string> quiet = singular_mass;
  quiet.push_back("-q");
  EXPECT_EQ(run_pfgen(quiet, out, err), 1);
  EXPECT_EQ(err, "");
  EXPECT_NE(out.find("\"M\": [[0, 0], [0, 0.05"), std::string::npos) << out;

  // A path without a curve: --require is decided without the along-path check, with a note.
  const std::string model = ::testing::TempDir() + "/pfgen_no_curve.toml";
  {
    std::ifstream in("models/puck_circle.toml");
    std::ofstream o(model);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("[check]", 0) == 0) break;
      if (line.rfind("curve", 0) == 0 || line.rfind("interval", 0) == 0) continue;
      o << line << "\n";
    }
  }
  EXPECT_EQ(run_pfgen({"check", model, "--require", "transversal"}, out, err), 0);
  EXPECT_NE(err.find("note: the path has no [path].curve"), std::string::npos) << err;
  EXPECT_EQ(run_pfgen({"check", model, "--require", "transversal", "--quiet"}, out, err), 0);
  EXPECT_EQ(err, "");
  EXPECT_NE(out.find("(3.15)"), std::string::npos) << out;

  EXPECT_EQ(run_pfgen({"beam", "--length", "0.593", "-q"}, out, err), 0);
  EXPECT_NE(out.find("phi4l = "), std::string::npos);
  EXPECT_EQ(err, "");
  for (const char* sub : {"eval", "check", "generate", "report", "beam"}) {
    EXPECT_EQ(run_pfgen({sub, "--help"}, out, err), 0);
    EXPECT_NE(out.find("-q,--quiet"), std::string::npos) << sub;
  }
}

TEST(CliTest, RealBinaryExitStatuses) {
  auto status_of = [](const std::string& args) {
    const int s =
        std::system((std::string(PFGEN_BINARY) + " " + args + " > /dev/null 2>&1").c_str());
    return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  };
  EXPECT_EQ(status_of("check models/five_bar.toml"), 0);
  EXPECT_EQ(status_of("check models/puck_rotation_line.toml --require tangential"), 1);
  EXPECT_EQ(status_of("check tests/bad_models/binary_garbage.toml"), 2);
  EXPECT_EQ(status_of("eval models/five_bar.toml --q 1"), 2);
}

// GiNaC's term order follows memory addresses, which address-space randomization moves from
// run to run: `check` must print the same bytes in separate processes of the real binary
// (not only in forks of one process, which share the parent's addresses).
TEST(CliTest, CheckIsByteIdenticalAcrossSeparateRuns) {
  for (const char* model : {"models/flexible_five_bar.toml", "models/five_bar.toml"}) {
    SCOPED_TRACE(model);
    std::string first, second;
    const std::string command = std::string(PFGEN_BINARY) + " check " + model + " --json";
    ASSERT_EQ(testing::run_command(command, &first), 0) << first;
    ASSERT_EQ(testing::run_command(command, &second), 0) << second;
    EXPECT_EQ(first, second);
    EXPECT_NE(first.find("\"expression\": \""), std::string::npos);  // the symbolic form is there
  }
}

}  // namespace
}  // namespace pfgen

namespace pfgen {
namespace {

TEST(CliTest, ARobotModelFromItsUrdfPassesCheckAndGenerates) {
  // The UR5 from its URDF (models/ur5_circle.toml): the along-path check holds at every
  // sample, and the emitted controller is written.
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "models/ur5_circle.toml", "--require", "tangential"}, out, err), 0)
      << err;
  EXPECT_NE(out.find("N = 6 coordinates, m = 6 inputs, p = 3 outputs"), std::string::npos) << out;
  EXPECT_NE(out.find("(3.15) transversal: holds"), std::string::npos) << out;
  EXPECT_NE(out.find("(3.26) tangential: holds"), std::string::npos) << out;
  EXPECT_NE(out.find("joint limits: respected"), std::string::npos) << out;
  const std::string dir = ::testing::TempDir() + "pfgen_ur5_generate";
  std::filesystem::remove_all(dir);
  ASSERT_EQ(run_pfgen({"generate", "models/ur5_circle.toml", "-o", dir, "--quiet"}, out, err), 0)
      << err;
  const std::string header = testing::read_file(dir + "/ur5_circle.hpp");
  EXPECT_NE(header.find("double wrist_3_link_m = 0.1879;"), std::string::npos);
  EXPECT_NE(header.find("double shoulder_pan_joint_damping = 0.0;"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(CliTest, ConfigurationsBeyondTheUrdfsJointLimitsFailCheck) {
  // tests/models/limited_arm.toml: the circle needs an elbow angle of 2 acos(0.75) = 1.4455
  // rad at every sample; the URDF allows 0.5.
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "tests/models/limited_arm.toml"}, out, err), 0) << err;
  EXPECT_NE(out.find("joint limits: EXCEEDED"), std::string::npos) << out;
  EXPECT_NE(out.find("fails (joint_limit: elbow beyond its limit by 0.945)"), std::string::npos)
      << out;
  EXPECT_EQ(
      run_pfgen({"check", "tests/models/limited_arm.toml", "--require", "transversal"}, out, err),
      1);
  ASSERT_EQ(run_pfgen({"check", "tests/models/limited_arm.toml", "--json"}, out, err), 0) << err;
  EXPECT_NE(out.find("\"joint_limits_ok\": false"), std::string::npos) << out;
  const std::regex failure(
      R"re("condition": "joint_limit",\s*"margin": ([0-9.e-]+),\s*"joint": "elbow")re");
  int failures = 0;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), failure);
       it != std::sregex_iterator(); ++it, ++failures) {
    EXPECT_NEAR(std::stod((*it)[1]), 2 * std::acos(0.75) - 0.5, 1e-9);
  }
  EXPECT_EQ(failures, 21);  // every sample
}

TEST(CliTest, ThePendubotFromItsUrdfFailsTransversalityWhereItsOneInputIsTangent) {
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "models/pendubot_line.toml", "--json"}, out, err), 0) << err;
  EXPECT_NE(out.find("\"transversal_ok\": false"), std::string::npos) << out;
  EXPECT_NE(out.find("\"inverse_kinematics_failures\": []"), std::string::npos) << out;
  const std::regex failure(
      R"re("theta": ([0-9.e-]+),\s*"y": \[[^\]]*\],\s*"q": \[[^\]]*\],\s*"condition": "3.15")re");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, failure)) << out;
  EXPECT_NEAR(std::stod(m[1]), 0.1125024, 1e-6);
}

TEST(CliTest, TheRedundantPandaFromItsUrdfHoldsBothConditionsOnItsLine) {
  // Seven joints, p = 3: a kernel of dimension 4 for the tangential inputs.
  std::string out, err;
  ASSERT_EQ(run_pfgen({"check", "models/panda_line.toml", "--require", "tangential"}, out, err), 0)
      << err << out;
  EXPECT_NE(out.find("N = 7 coordinates, m = 7 inputs, p = 3 outputs"), std::string::npos) << out;
  EXPECT_NE(out.find("joint limits: respected"), std::string::npos) << out;
}

// pfgen init: for each robot of models/robots, a starter model that passes check as written.
TEST(CliTest, InitWritesAStarterModelThatPassesCheckForEachRobot) {
  const std::string dir = ::testing::TempDir() + "pfgen_init";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  struct Robot {
    const char *urdf, *tip, *base, *output;
  };
  for (const Robot& r : {Robot{"ur5_robot.urdf", "tool0", "", "y = [\"tool0_x\""},
                         Robot{"panda.urdf", "panda_hand", "panda_link0", "y = [\"panda_hand_x\""},
                         Robot{"double_pendulum.urdf", "link2", "", "y = [\"link2_com_y\""}}) {
    SCOPED_TRACE(r.urdf);
    const std::string model = dir + "/" + std::string(r.tip) + ".toml";
    std::vector<std::string> args = {
        "init", "--urdf", std::string("models/robots/") + r.urdf, "--tip", r.tip, "-o", model};
    if (*r.base) args.insert(args.end(), {"--base", r.base});
    std::string out, err;
    ASSERT_EQ(run_pfgen(args, out, err), 0) << err;
    const std::string text = testing::read_file(model);
    EXPECT_NE(text.find(r.output), std::string::npos) << text;
    EXPECT_NE(text.find("[check]\nseed = ["), std::string::npos) << text;
    // Fully actuated, so both conditions; and within the joint limits.
    ASSERT_EQ(run_pfgen({"check", model, "--require", "tangential"}, out, err), 0) << err << out;
    EXPECT_NE(out.find("joint limits: respected"), std::string::npos) << out;
    // An existing file is kept unless --force is given.
    EXPECT_EQ(run_pfgen(args, out, err), 2);
    EXPECT_NE(err.find("exists; give --force to replace it"), std::string::npos) << err;
    EXPECT_EQ(testing::read_file(model), text);
  }
  std::filesystem::remove_all(dir);
}

TEST(CliTest, InertiasThatBreakTheTriangleInequalityAreAPositionedWarning) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", "tests/models/triangle_inertia.toml"}, out, err), 0) << err;
  EXPECT_EQ(err,
            "tests/models/triangle_inertia.toml:7:8: warning: [robot] (URDF "
            "\"triangle_inertia.urdf\"): link \"l1\": the principal moments 0.01, 0.01, 0.05 break "
            "the triangle inequality I3 <= I1 + I2 by 150 % (no rigid body has them; they are "
            "used as written)\n");
  EXPECT_EQ(run_pfgen({"check", "tests/models/triangle_inertia.toml", "--quiet"}, out, err), 0);
  EXPECT_EQ(err, "");
}

TEST(CliTest, InitRefusesAnUnusableUrdfAndWritesNothing) {
  const std::string dir = ::testing::TempDir() + "pfgen_init_bad";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::string out, err;
  EXPECT_EQ(run_pfgen({"init", "--urdf", "tests/hostile_urdfs/urdf/negative_mass.urdf", "--tip",
                       "l1", "-o", dir + "/m.toml"},
                      out, err),
            2);
  EXPECT_NE(err.find("link \"l1\": mass -2 is negative"), std::string::npos) << err;
  EXPECT_EQ(run_pfgen({"init", "--urdf", "models/robots/ur5_robot.urdf", "--tip", "hand", "-o",
                       dir + "/m.toml"},
                      out, err),
            2);
  EXPECT_NE(err.find("has no link \"hand\""), std::string::npos) << err;
  EXPECT_EQ(run_pfgen({"init", "--urdf", "models/robots/ur5_robot.urdf", "--tip", "tool0", "-o",
                       dir + "/no/such/folder/m.toml"},
                      out, err),
            2);
  EXPECT_NE(err.find("its folder does not exist"), std::string::npos) << err;
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  // -o naming the URDF itself is refused even with --force: the robot file is kept.
  const std::string urdf = dir + "/arm.urdf";
  std::filesystem::copy_file(testing::source_path("tests/models/limited_arm.urdf"), urdf);
  EXPECT_EQ(run_pfgen({"init", "--urdf", urdf, "--tip", "tool", "-o", urdf, "--force"}, out, err),
            2);
  EXPECT_NE(err.find("is the URDF itself"), std::string::npos) << err;
  EXPECT_EQ(testing::read_file(urdf),
            testing::read_file(testing::source_path("tests/models/limited_arm.urdf")));
  std::filesystem::remove_all(dir);
}

TEST(CliTest, InitQuotesUrdfNamesAndLeavesMechanismsOnTheBaseOut) {
  // An off-chain joint named "grip.x" (not a bare TOML key) below the tool, and a camera's
  // pan joint on a mount fixed to the base (it does not move the chain: left out unlocked).
  std::string urdf = testing::read_file(testing::source_path("tests/models/limited_arm.urdf"));
  const std::string extra = R"x(  <link name="finger"><inertial><mass value="0.1"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="grip.x" type="prismatic"><parent link="tool"/><child link="finger"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="5" velocity="1"/></joint>
  <link name="mount"/>
  <link name="camera"><inertial><mass value="0.3"/>
    <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <joint name="mount_joint" type="fixed"><parent link="base"/><child link="mount"/></joint>
  <joint name="pan" type="revolute"><parent link="mount"/><child link="camera"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)x";
  urdf.replace(urdf.rfind("</robot>"), 8, extra);
  // An elbow free enough for a circle (the file's own limit of 0.5 rad is the point of
  // limited_arm.toml).
  const std::string limit = R"(lower="-0.5" upper="0.5")";
  ASSERT_NE(urdf.find(limit), std::string::npos);
  urdf.replace(urdf.find(limit), limit.size(), R"(lower="-2.5" upper="2.5")");
  const std::string dir = ::testing::TempDir() + "pfgen_init_names";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  { std::ofstream(dir + "/arm.urdf") << urdf; }
  std::string out, err;
  ASSERT_EQ(
      run_pfgen({"init", "--urdf", dir + "/arm.urdf", "--tip", "tool", "-o", dir + "/arm.toml"},
                out, err),
      0)
      << err;
  const std::string model = testing::read_file(dir + "/arm.toml");
  EXPECT_NE(model.find(R"(locked = { "grip.x" = 0 })"), std::string::npos) << model;
  EXPECT_EQ(model.find("pan"), std::string::npos) << model;
  EXPECT_EQ(run_pfgen({"check", dir + "/arm.toml", "--require", "tangential"}, out, err), 0)
      << err << out;
  std::filesystem::remove_all(dir);
}

TEST(CliTest, SubcommandHelpShowsTheCommandAsTypedAndPlainOptionNames) {
  std::string out, err;
  ASSERT_EQ(run_pfgen({"generate", "--help"}, out, err), 0) << err;
  EXPECT_NE(out.find("Usage: pfgen generate [OPTIONS] MODEL"), std::string::npos) << out;
  EXPECT_NE(out.find("--tests [=gtest|plain]"), std::string::npos) << out;
  EXPECT_EQ(out.find("{gtest}"), std::string::npos) << out;
  ASSERT_EQ(run_pfgen({"--help"}, out, err), 0) << err;
  EXPECT_NE(out.find("Usage: pfgen [OPTIONS] SUBCOMMAND"), std::string::npos) << out;
}

TEST(CliTest, AnUnreachablePathHasNoMarginAndSaysWhy) {
  // limited_arm reaches 0.4 m; a circle of radius 1 m is out of reach everywhere.
  std::string text = testing::read_file(testing::source_path("tests/models/limited_arm.toml"));
  text.replace(text.find("r = 0.3"), 7, "r = 1.0");
  const std::string urdf = R"(urdf = "limited_arm.urdf")";
  text.replace(text.find(urdf), urdf.size(),
               "urdf = \"" + testing::source_path("tests/models/limited_arm.urdf") + "\"");
  const std::string model = ::testing::TempDir() + "pfgen_unreachable_arm.toml";
  { std::ofstream(model) << text; }
  std::string out, err;
  const int text_status = run_pfgen({"check", model}, out, err);
  const std::string text_out = out;
  const int json_status = run_pfgen({"check", model, "--json"}, out, err);
  const std::string json_out = out;
  // generate writes the controller, and warns (issue 20.4).
  const std::string dir = ::testing::TempDir() + "pfgen_unreachable_arm_code";
  std::filesystem::remove_all(dir);
  const int generate_status = run_pfgen({"generate", model, "-o", dir}, out, err);
  std::filesystem::remove(model);
  EXPECT_EQ(generate_status, 0) << err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/limited_arm.cpp"));
  EXPECT_NE(err.find(": warning: inverse kinematics reaches no point of the path from "
                     "[check].seed: the controller is written, but the path may be out of "
                     "reach (pfgen check lists where)\n"),
            std::string::npos)
      << err;
  std::filesystem::remove_all(dir);
  out = json_out;
  ASSERT_EQ(text_status, 0) << err;
  EXPECT_NE(text_out.find("no configuration on the path was reached"), std::string::npos)
      << text_out;
  ASSERT_EQ(json_status, 0) << err;
  EXPECT_NE(out.find("\"min_margin_3_15\": null"), std::string::npos) << out;
  EXPECT_NE(out.find("\"start\": null"), std::string::npos) << out;  // no branch taken
  EXPECT_NE(out.find("\"transversal_ok\": false"), std::string::npos) << out;
  EXPECT_EQ(out.find("\"inverse_kinematics_failures\": []"), std::string::npos) << out;
}

// Issue 20.6: the two-link ellipse arm with its parameters changed as a typo would.
std::string two_link_with(const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = testing::read_file(testing::source_path("tests/models/two_link_ellipse.toml"));
  for (const auto& [from, to] : edits) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  return text;
}

TEST(CliTest, ANegativeMassOrLengthIsAWarningAtItsValue) {
  // M stays positive definite (m1 = -0.05 beside m2 = 0.5 away from full stretch): the
  // model is usable, and every command says where the suspicious numbers are.
  const std::string model = ::testing::TempDir() + "pfgen_negative_mass.toml";
  testing::write_file(model, two_link_with({{"m1 = 1.0", "m1 = -0.05"},
                                            {"l2 = 0.3", "l2 = -0.3"},
                                            {"seed = [0.5, 0]", "seed = [0.5, 1.0]"}}));
  const std::string m1 = model +
                         ":9:6: warning: parameter m1 = -0.05 is negative, but named "
                         "like a mass, which is positive (the model is used as written)\n";
  const std::string l2 = model +
                         ":12:6: warning: parameter l2 = -0.3 is negative, but named "
                         "like a length, which is positive (the model is used as written)\n";
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", model}, out, err), 0) << err;
  EXPECT_EQ(err, m1 + l2);
  EXPECT_NE(out.find("(3.15) transversal: holds"), std::string::npos) << out;
  EXPECT_EQ(run_pfgen({"eval", model, "--q", "0.5,1"}, out, err), 0) << err;
  EXPECT_EQ(err, m1 + l2);
  EXPECT_EQ(run_pfgen({"check", model, "--quiet"}, out, err), 0) << err;
  EXPECT_EQ(err, "");
  const std::string dir = ::testing::TempDir() + "pfgen_negative_mass_code";
  std::filesystem::remove_all(dir);
  EXPECT_EQ(run_pfgen({"generate", model, "-o", dir}, out, err), 0) << err;
  EXPECT_EQ(err.find(m1 + l2), 0u) << err;
  std::filesystem::remove_all(dir);
  std::filesystem::remove(model);
}

TEST(CliTest, ANegativeMassThatMakesMIndefinitePointsAtTheParameter) {
  // At full stretch the second link's part of M is singular: any negative m1 makes M
  // indefinite there. The error names the parameter at its value, beside the kinetic energy.
  const std::string model = ::testing::TempDir() + "pfgen_indefinite_mass.toml";
  testing::write_file(model, two_link_with({{"m1 = 1.0", "m1 = -0.5"}}));
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", model}, out, err), 2);
  std::filesystem::remove(model);
  EXPECT_EQ(out, "");
  EXPECT_NE(err.find(model + ":9:6: error: parameter m1 = -0.5 makes the mass matrix of "
                             "[lagrangian].kinetic indefinite at q = (0.5, 0); with m1 = 0.5 it "
                             "is positive definite\n"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find(model + ":22:11: error: the mass matrix of [lagrangian].kinetic is not "
                             "positive definite at the configuration [check].seed = (0.5, 0)\n"),
            std::string::npos)
      << err;
}

TEST(CliTest, DampingThatIsNotLinearIsJudgedByItsPowerToo) {
  // R = b/3 (dq1^3 + dq2^3): D = 0 at rest, but dq . dR/ddq = b dq^3 < 0 for dq < 0. And a
  // negative parameter defined from another (m1 = -m0) is blamed at its own value.
  const std::string model = ::testing::TempDir() + "pfgen_cubic_damping.toml";
  testing::write_file(
      model, two_link_with({{"b = 0.08\n", "b = 0.08\nb1 = 0.05\n"},
                            {"[inputs]", "dissipation = \"b1/3*(dq1^3 + dq2^3)\"\n\n[inputs]"}}));
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", model, "--json"}, out, err), 0) << err;
  EXPECT_NE(out.find("\"dissipation_ok\": false"), std::string::npos) << out;
  testing::write_file(model, two_link_with({{"m1 = 1.0", "m0 = 0.5\nm1 = \"-m0\""}}));
  EXPECT_EQ(run_pfgen({"check", model}, out, err), 2);
  std::filesystem::remove(model);
  EXPECT_NE(err.find(":10:6: error: parameter m1 = -0.5 makes the mass matrix of "
                     "[lagrangian].kinetic indefinite at q = (0.5, 0); with m1 = 0.5 it is "
                     "positive definite\n"),
            std::string::npos)
      << err;
}

TEST(CliTest, NegativeDampingFailsCheckAlongThePath) {
  // R = 1/2 (b1 dq1^2 + b2 dq2^2) with b1 < 0 adds energy at every configuration.
  const std::string model = ::testing::TempDir() + "pfgen_negative_damping.toml";
  testing::write_file(
      model,
      two_link_with({{"b = 0.08\n", "b = 0.08\nb1 = -0.05\nb2 = 0.1\n"},
                     {"[inputs]", "dissipation = \"1/2*b1*dq1^2 + 1/2*b2*dq2^2\"\n\n[inputs]"}}));
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", model}, out, err), 0) << err;
  EXPECT_NE(out.find("  dissipation: NEGATIVE, R < 0 for some velocity (the damping adds "
                     "energy)\n"),
            std::string::npos)
      << out;
  // D = diag(b1, b2): its smallest eigenvalue is b1.
  EXPECT_NE(out.find("  fails (dissipation: smallest eigenvalue -0.05) at theta = 0: "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("(3.15) transversal: holds"), std::string::npos) << out;
  EXPECT_EQ(run_pfgen({"check", model, "--require", "transversal"}, out, err), 1);
  EXPECT_EQ(run_pfgen({"check", model, "--json"}, out, err), 0);
  std::filesystem::remove(model);
  EXPECT_NE(out.find("\"dissipation_ok\": false"), std::string::npos) << out;
  std::smatch margin;
  ASSERT_TRUE(std::regex_search(
      out, margin, std::regex(R"re("condition": "dissipation",\s*"margin": ([-0-9.e]+))re")))
      << out;
  EXPECT_NEAR(std::stod(margin[1]), -0.05, 1e-15);
}

}  // namespace
}  // namespace pfgen
