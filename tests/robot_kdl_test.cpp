// Robots from URDF against Orocos KDL, the reference rigid-body library: the same URDF read
// by urdfdom into a KDL tree (as kdl_parser does), and M, C(q, dq) dq, G, inverse dynamics
// and the tip position compared with pfgen's at random states, entry by entry.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <filesystem>
#include <fstream>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <map>
#include <set>
#include <sstream>

#include "kdl_reference.hpp"
#include "pfgen/model/model_loader.hpp"
#include "test_support.hpp"
#if !PFGEN_SANITIZE
#include "panda_line.hpp"  // generated/, built in the Release suite only
#include "ur5_circle.hpp"
#endif

namespace pfgen {
namespace {

using kdl_reference::kdl_chain_of;

KDL::Chain kdl_chain(const std::string& urdf_file, const std::string& base, const std::string& tip,
                     const std::map<std::string, double>& locked) {
  return kdl_chain_of(testing::read_file(testing::source_path(urdf_file)), base, tip, locked);
}

// ---- the comparison ---------------------------------------------------------------------
// |a - b| <= 1e-12 * (|b| + scale): relative per entry, with a floor at the size of the
// quantity the entry belongs to (an entry that is zero in exact arithmetic is rounding
// noise of the others).
void expect_entries_near(const Eigen::MatrixXd& ours, const Eigen::MatrixXd& kdl,
                         const std::string& what) {
  ASSERT_EQ(ours.rows(), kdl.rows()) << what;
  ASSERT_EQ(ours.cols(), kdl.cols()) << what;
  const double scale = kdl.cwiseAbs().maxCoeff();
  for (long i = 0; i < kdl.rows(); ++i) {
    for (long j = 0; j < kdl.cols(); ++j) {
      EXPECT_NEAR(ours(i, j), kdl(i, j), 1e-12 * (std::abs(kdl(i, j)) + scale))
          << what << "(" << i << ", " << j << ")";
    }
  }
}

struct RobotCase {
  const char* urdf;
  const char* base;
  const char* tip;
  std::map<std::string, double> locked;  // [robot].locked
};

// A model of the robot with the tip position as output and damping off (KDL has none).
std::string comparison_model(const RobotCase& c) {
  std::ostringstream m;
  m << "name = \"kdl_comparison\"\n[robot]\nurdf = \"" << c.urdf << "\"\nbase = \"" << c.base
    << "\"\ntip = \"" << c.tip << "\"\ndamping = false\n";
  if (!c.locked.empty()) {
    m << "locked = {";
    for (const auto& [joint, value] : c.locked) m << " " << joint << " = " << value << ",";
    m.seekp(-1, std::ios_base::cur);
    m << " }\n";
  }
  m << "[output]\ny = [\"" << c.tip << "_x\", \"" << c.tip << "_y\", \"" << c.tip << "_z\"]\n"
    << "[path]\nconstraint = [\"y1 - 0.3\", \"y2\"]\n";
  return m.str();
}

void compare_with_kdl(const RobotCase& c, const std::map<std::string, double>& kdl_locked) {
  SCOPED_TRACE(c.urdf);
  const std::string text = comparison_model(c);
  // The model sits in models/ so that the URDF path is relative to it.
  const Model model = load_model_from_string(text, testing::source_path("models/kdl.toml"));
  const Mechanics mech = derive_mechanics(model);
  const ControlQuantities control = derive_control(model);
  const Evaluator ev(model, mech, control);

  // KDL's chain reaches only the segments below base; the URDF paths are the project's.
  const KDL::Chain chain = kdl_chain(std::string("models/") + c.urdf, c.base, c.tip, kdl_locked);
  const unsigned n = chain.getNrOfJoints();
  ASSERT_EQ(n, model.dof());
  const KDL::Vector gravity(0, 0, -9.81);
  KDL::ChainDynParam dyn(chain, gravity);
  KDL::ChainIdSolver_RNE rne(chain, gravity);
  KDL::ChainFkSolverPos_recursive fk(chain);

  testing::RandomStates rng(2026);
  for (int k = 0; k < 100; ++k) {
    SCOPED_TRACE(k);
    const Eigen::VectorXd q = rng.vector(n, -M_PI, M_PI), dq = rng.vector(n, -2, 2),
                          ddq = rng.vector(n, -5, 5);
    KDL::JntArray kq(n), kdq(n), kddq(n), coriolis(n), gravity_torque(n), tau(n);
    kq.data = q;
    kdq.data = dq;
    kddq.data = ddq;
    KDL::JntSpaceInertiaMatrix mass(n);
    ASSERT_GE(dyn.JntToMass(kq, mass), 0);
    ASSERT_GE(dyn.JntToCoriolis(kq, kdq, coriolis), 0);
    ASSERT_GE(dyn.JntToGravity(kq, gravity_torque), 0);
    KDL::Wrenches no_wrenches(chain.getNrOfSegments(), KDL::Wrench::Zero());
    ASSERT_GE(rne.CartToJnt(kq, kdq, kddq, no_wrenches, tau), 0);
    KDL::Frame tip;
    ASSERT_GE(fk.JntToCart(kq, tip), 0);

    const Evaluation e = ev.evaluate(q, dq);
    expect_entries_near(e.M, mass.data, "M");
    expect_entries_near(e.C * dq, coriolis.data, "C dq");
    expect_entries_near(e.G, gravity_torque.data, "G");
    expect_entries_near(e.M * ddq + e.C * dq + e.G, tau.data, "inverse dynamics");
    expect_entries_near(e.y, Eigen::Vector3d(tip.p.x(), tip.p.y(), tip.p.z()), "tip position");
  }
}

void compare_with_kdl(const RobotCase& c) {
  compare_with_kdl(c, c.locked);
}

TEST(RobotKdlTest, Ur5AgreesWithKdl) {
  compare_with_kdl({"robots/ur5_robot.urdf", "base_link", "tool0", {}});
}

#if !PFGEN_SANITIZE  // the robots' emitted code is built in the Release suite only
// The emitted functions of one model of models/, as pointers (NS::Params, NS::Status).
template <typename Params, typename Status>
struct EmittedDynamics {
  Status (*mass_matrix)(const Params&, const double*, double*) noexcept;
  Status (*bias_forces)(const Params&, const double*, const double*, double*) noexcept;
  Status (*gravity_vector)(const Params&, const double*, double*) noexcept;
  Status (*dissipation_vector)(const Params&, const double*, const double*, double*) noexcept;
  Status (*inverse_dynamics)(const Params&, const double*, const double*, const double*,
                             double*) noexcept;
  Status (*output)(const Params&, const double*, double*) noexcept;
};

// The controller code pfgen emits (generated/): M, the bias forces C dq + G (less the emitted
// joint damping, which KDL does not model), G, inverse dynamics (by the emitted sweeps, not
// M ddq + C dq + G) and the tip position, against KDL on the same URDF at 100 states.
template <int n, typename Params, typename Status>
void emitted_code_agrees_with_kdl(const EmittedDynamics<Params, Status>& f,
                                  const KDL::Chain& chain) {
  ASSERT_EQ(chain.getNrOfJoints(), static_cast<unsigned>(n));
  KDL::ChainDynParam dyn(chain, KDL::Vector(0, 0, -9.81));
  KDL::ChainIdSolver_RNE rne(chain, KDL::Vector(0, 0, -9.81));
  KDL::ChainFkSolverPos_recursive fk(chain);
  const Params params;
  testing::RandomStates rng(15);
  for (int k = 0; k < 100; ++k) {
    SCOPED_TRACE(k);
    const Eigen::VectorXd q = rng.vector(n, -M_PI, M_PI), dq = rng.vector(n, -2, 2),
                          ddq = rng.vector(n, -5, 5);
    KDL::JntArray kq(n), kdq(n), kddq(n), coriolis(n), gravity(n), tau(n);
    kq.data = q;
    kdq.data = dq;
    kddq.data = ddq;
    KDL::JntSpaceInertiaMatrix mass(n);
    ASSERT_GE(dyn.JntToMass(kq, mass), 0);
    ASSERT_GE(dyn.JntToCoriolis(kq, kdq, coriolis), 0);
    ASSERT_GE(dyn.JntToGravity(kq, gravity), 0);
    KDL::Wrenches no_wrenches(chain.getNrOfSegments(), KDL::Wrench::Zero());
    ASSERT_GE(rne.CartToJnt(kq, kdq, kddq, no_wrenches, tau), 0);
    KDL::Frame tip;
    ASSERT_GE(fk.JntToCart(kq, tip), 0);

    Eigen::Matrix<double, n, n, Eigen::RowMajor> m;
    Eigen::Matrix<double, n, 1> h, g, d, t;
    Eigen::Vector3d y;
    ASSERT_EQ(f.mass_matrix(params, q.data(), m.data()), Status::ok);
    ASSERT_EQ(f.bias_forces(params, q.data(), dq.data(), h.data()), Status::ok);
    ASSERT_EQ(f.gravity_vector(params, q.data(), g.data()), Status::ok);
    ASSERT_EQ(f.dissipation_vector(params, q.data(), dq.data(), d.data()), Status::ok);
    ASSERT_EQ(f.inverse_dynamics(params, q.data(), dq.data(), ddq.data(), t.data()), Status::ok);
    ASSERT_EQ(f.output(params, q.data(), y.data()), Status::ok);
    expect_entries_near(m, mass.data, "emitted M");
    expect_entries_near(h - d, coriolis.data + gravity.data, "emitted bias_forces");
    expect_entries_near(g, gravity.data, "emitted G");
    expect_entries_near(t - d, tau.data, "emitted inverse_dynamics");
    expect_entries_near(y, Eigen::Vector3d(tip.p.x(), tip.p.y(), tip.p.z()), "emitted tip");
  }
}

#define PFGEN_EMITTED_DYNAMICS(NS)                                                \
  EmittedDynamics<NS::Params, NS::Status> {                                       \
    NS::mass_matrix, NS::bias_forces, NS::gravity_vector, NS::dissipation_vector, \
        NS::inverse_dynamics, NS::output                                          \
  }

TEST(RobotKdlTest, EmittedUr5CodeAgreesWithKdl) {
  emitted_code_agrees_with_kdl<ur5_circle::kDof>(
      PFGEN_EMITTED_DYNAMICS(ur5_circle),
      kdl_chain("models/robots/ur5_robot.urdf", "base_link", "tool0", {}));
}

TEST(RobotKdlTest, EmittedPandaCodeAgreesWithKdl) {
  // models/panda_line.toml locks finger 1 at 0.02; finger 2 mimics it.
  emitted_code_agrees_with_kdl<panda_line::kDof>(
      PFGEN_EMITTED_DYNAMICS(panda_line),
      kdl_chain("models/robots/panda.urdf", "panda_link0", "panda_hand",
                {{"panda_finger_joint1", 0.02}, {"panda_finger_joint2", 0.02}}));
}
#endif

TEST(RobotKdlTest, PandaAgreesWithKdl) {
  // Full inertia tensors, rpy origins, seven joints; the fingers below the hand locked.
  compare_with_kdl({"robots/panda.urdf",
                    "panda_link0",
                    "panda_hand",
                    {{"panda_finger_joint1", 0.02}, {"panda_finger_joint2", 0.03}}});
}

TEST(RobotKdlTest, AMimicJointIsLockedWithTheJointItMimics) {
  // panda_finger_joint2 mimics panda_finger_joint1 (multiplier 1, offset 0): locking the
  // first holds both at 0.02, as KDL's chain with both at 0.02 has them.
  compare_with_kdl(
      {"robots/panda.urdf", "panda_link0", "panda_hand", {{"panda_finger_joint1", 0.02}}},
      {{"panda_finger_joint1", 0.02}, {"panda_finger_joint2", 0.02}});
}

// What the three real robots do not have: a prismatic joint on the chain, joint axes that
// are not along a coordinate direction, inertials turned by their own rpy, and a massive
// link fixed to a moving one (tests/models/odd_joints.urdf).
TEST(RobotKdlTest, PrismaticAndTiltedJointsAgreeWithKdl) {
  compare_with_kdl({"../tests/models/odd_joints.urdf", "base_link", "tool", {}});
}

TEST(RobotKdlTest, DoublePendulumAgreesWithKdl) {
  compare_with_kdl({"robots/double_pendulum.urdf", "base_link", "link2", {}});
}

// The vendor URDFs of ../shared/robots (models/robots/README.md lists them and their tips):
// point-mass sensor links and zero inertias (Baxter, TALOS), a thin rod with a principal
// moment of 0 (the TriFinger finger), pi rounded in the joint origins (all but the pendulum).
TEST(RobotKdlTest, Ur3AgreesWithKdl) {
  compare_with_kdl({"robots/ur3_robot.urdf", "world", "tool0", {}});
}

TEST(RobotKdlTest, Bravo7AgreesWithKdl) {
  compare_with_kdl({"robots/bravo7_no_ee.urdf", "link1", "contact_point", {}});
}

TEST(RobotKdlTest, BaxterRightArmWithMasslessSensorLinksAgreesWithKdl) {
  // The joints off the right arm are locked at 0 (init writes that); r_gripper_r_finger_joint
  // mimics r_gripper_l_finger_joint (multiplier -1), so it is held at 0 too, which KDL's chain
  // is told explicitly.
  std::map<std::string, double> locked;
  for (const char* joint :
       {"head_pan", "l_gripper_l_finger_joint", "left_e0", "left_e1", "left_s0", "left_s1",
        "left_w0", "left_w1", "left_w2", "r_gripper_l_finger_joint"}) {
    locked[joint] = 0.0;
  }
  std::map<std::string, double> kdl_locked = locked;
  kdl_locked["r_gripper_r_finger_joint"] = 0.0;
  compare_with_kdl({"robots/baxter.urdf", "base", "right_hand_link", locked}, kdl_locked);
}

TEST(RobotKdlTest, TalosArmWithAZeroInertiaSensorAgreesWithKdl) {
  compare_with_kdl({"robots/talos_left_arm.urdf",
                    "arm_left_1_link",
                    "arm_left_7_link",
                    {{"gripper_left_joint", 0}}});
}

TEST(RobotKdlTest, FingerWithThinRodInertiasAgreesWithKdl) {
  compare_with_kdl({"robots/finger_edu.urdf", "base_link", "finger_tip_link", {}});
}

// pi as 3.14159265359 and pi/2 as 1.57079632679 in every joint origin of a 6- and an 8-joint
// arm: the products of their rounding residues left double's range and aborted `init`.
TEST(RobotKdlTest, ArmsWithRoundedPiInEveryJointAgreeWithKdl) {
  compare_with_kdl({"../tests/models/rounded_pi_arm6.urdf", "base", "tool", {}});
  compare_with_kdl({"../tests/models/rounded_pi_arm8.urdf", "base", "tool", {}});
}

// 20 links with a small rpy twist in every joint: the lowering's folded coefficients left
// double's range from 18 links on (docs/performance.md) until issue 30.
TEST(RobotKdlTest, ATwentyLinkSpatialChainAgreesWithKdl) {
  compare_with_kdl({"../tests/models/spatial_chain20.urdf", "base", "tool", {}});
}

TEST(RobotKdlTest, UrdfNumbersAreParameters) {
  // Identified values replace the URDF's (the emitted Params, `pfgen eval --param`):
  // doubling the last link's mass changes M, and M agrees with KDL on the edited URDF.
  const std::string text = comparison_model({"robots/ur5_robot.urdf", "base_link", "tool0", {}});
  const Model model = load_model_from_string(text, testing::source_path("models/kdl.toml"));
  const Mechanics mech = derive_mechanics(model);
  const ControlQuantities control = derive_control(model);
  Evaluator ev(model, mech, control);
  const Eigen::VectorXd q = (Eigen::VectorXd(6) << 0.1, -1.2, 1.5, -1.87, -1.57, 0.3).finished();
  const Eigen::VectorXd dq = Eigen::VectorXd::Zero(6);
  const Eigen::MatrixXd before = ev.evaluate(q, dq).M;
  ev.set_parameters(model.parameter_values({{"wrist_3_link_m", 2 * 0.1879}}));
  const Eigen::MatrixXd after = ev.evaluate(q, dq).M;
  EXPECT_GT((after - before).norm(), 1e-4);
  std::string urdf = testing::read_file(testing::source_path("models/robots/ur5_robot.urdf"));
  const std::string mass = R"(<mass value="0.1879"/>)";
  ASSERT_NE(urdf.find(mass), std::string::npos);
  urdf.replace(urdf.find(mass), mass.size(), R"(<mass value="0.3758"/>)");
  const KDL::Chain chain = kdl_chain_of(urdf, "base_link", "tool0", {});
  KDL::ChainDynParam dyn(chain, KDL::Vector(0, 0, -9.81));
  KDL::JntArray kq(6);
  kq.data = q;
  KDL::JntSpaceInertiaMatrix mass_matrix(6);
  ASSERT_GE(dyn.JntToMass(kq, mass_matrix), 0);
  expect_entries_near(after, mass_matrix.data, "M with the heavier wrist");
}

}  // namespace
}  // namespace pfgen
