// Every real robot description we ship (models/robots, from ../shared/robots) and two arms
// with pi rounded in every joint origin go the way a user goes (issue 30): `pfgen init` writes a
// model, `check` passes, `generate --tests=plain` writes a controller, and its self-test,
// compiled with the controller's strict flags, passes. (Their dynamics against KDL:
// tests/robot_kdl_test.cpp.)
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "test_support.hpp"

namespace pfgen {
namespace {

struct Robot {
  const char* urdf;  // relative to the source tree
  const char* tip;
  const char* name;  // the model's name that init derives (its file stem)
};

const Robot kRobots[] = {
    {"models/robots/ur3_robot.urdf", "tool0", "ur3_circle"},
    {"models/robots/ur5_robot.urdf", "tool0", "ur5_circle"},
    {"models/robots/panda.urdf", "panda_hand", "panda_circle"},
    {"models/robots/bravo7_no_ee.urdf", "contact_point", "bravo7_no_ee_circle"},
    {"models/robots/baxter.urdf", "right_hand_link", "baxter_circle"},
    {"models/robots/talos_left_arm.urdf", "arm_left_7_link", "talos_circle"},
    {"models/robots/finger_edu.urdf", "finger_tip_link", "fingeredu_circle"},
    {"models/robots/double_pendulum.urdf", "link2", "robot_2dof_planar_circle"},
    {"tests/models/rounded_pi_arm6.urdf", "tool", "rounded_pi_arm6_circle"},
    {"tests/models/rounded_pi_arm8.urdf", "tool", "rounded_pi_arm8_circle"},
};

class RobotSweepTest : public ::testing::TestWithParam<Robot> {};

TEST_P(RobotSweepTest, InitCheckGenerateAndTheSelfTestPass) {
  const Robot& r = GetParam();
  const std::string dir = testing::scratch_folder(
      std::string("robot_sweep_") + std::filesystem::path(r.urdf).stem().string() + "_" + r.tip);
  const std::string model = dir + "/model.toml";
  std::string out, err;
  ASSERT_EQ(
      testing::run_pfgen(
          {"init", "--urdf", testing::source_path(r.urdf), "--tip", r.tip, "-o", model}, out, err),
      0)
      << err;
  ASSERT_EQ(testing::run_pfgen({"check", model, "--require", "tangential", "-q"}, out, err), 0)
      << out << err;
  ASSERT_EQ(
      testing::run_pfgen({"generate", model, "-o", dir + "/out", "--tests=plain", "-q"}, out, err),
      0)
      << err;
  const std::string name = r.name;
  const std::string sources = dir + "/out/" + name + ".cpp " + dir + "/out/" + name + "_test.cpp";
  std::string log;
  ASSERT_EQ(testing::run_command("c++ -std=c++17 -O1 -Wall -Wextra -Werror -I" + dir + "/out " +
                                     sources + " -o " + dir + "/self_test 2>&1",
                                 &log),
            0)
      << log;
  ASSERT_EQ(testing::run_command(dir + "/self_test 2>&1", &log), 0) << log;
  EXPECT_NE(log.find(name + " self-test: 0 failure(s)"), std::string::npos) << log;
}

std::string robot_name(const ::testing::TestParamInfo<Robot>& info) {
  std::string name = std::filesystem::path(info.param.urdf).stem().string() + "_" + info.param.tip;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Urdfs, RobotSweepTest, ::testing::ValuesIn(kRobots), robot_name);

}  // namespace
}  // namespace pfgen
