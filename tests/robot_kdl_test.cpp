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
#include "ur5_circle.hpp"  // emitted at build time from tests/models/ur5_circle.toml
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

#if !PFGEN_SANITIZE  // the UR5's emitted code is built in the Release suite only
TEST(RobotKdlTest, EmittedUr5CodeAgreesWithKdl) {
  // The controller code pfgen emits for tests/models/ur5_circle.toml: M, the bias forces
  // C dq + G (the URDF's damping is 0), G, inverse dynamics (by the emitted sweeps, not
  // M ddq + C dq + G) and the tool position, against KDL on the same URDF.
  const KDL::Chain chain = kdl_chain("models/robots/ur5_robot.urdf", "base_link", "tool0", {});
  constexpr int n = ur5_circle::kDof;
  ASSERT_EQ(chain.getNrOfJoints(), static_cast<unsigned>(n));
  KDL::ChainDynParam dyn(chain, KDL::Vector(0, 0, -9.81));
  KDL::ChainIdSolver_RNE rne(chain, KDL::Vector(0, 0, -9.81));
  KDL::ChainFkSolverPos_recursive fk(chain);
  const ur5_circle::Params params;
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
    Eigen::Matrix<double, n, 1> h, g, t;
    Eigen::Vector3d y;
    ASSERT_EQ(ur5_circle::mass_matrix(params, q.data(), m.data()), ur5_circle::Status::ok);
    ASSERT_EQ(ur5_circle::bias_forces(params, q.data(), dq.data(), h.data()),
              ur5_circle::Status::ok);
    ASSERT_EQ(ur5_circle::gravity_vector(params, q.data(), g.data()), ur5_circle::Status::ok);
    ASSERT_EQ(ur5_circle::inverse_dynamics(params, q.data(), dq.data(), ddq.data(), t.data()),
              ur5_circle::Status::ok);
    ASSERT_EQ(ur5_circle::output(params, q.data(), y.data()), ur5_circle::Status::ok);
    expect_entries_near(m, mass.data, "emitted M");
    expect_entries_near(h, coriolis.data + gravity.data, "emitted bias_forces");
    expect_entries_near(g, gravity.data, "emitted G");
    expect_entries_near(t, tau.data, "emitted inverse_dynamics");
    expect_entries_near(y, Eigen::Vector3d(tip.p.x(), tip.p.y(), tip.p.z()), "emitted tip");
  }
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

TEST(RobotKdlTest, DoublePendulumAgreesWithKdl) {
  compare_with_kdl({"robots/double_pendulum.urdf", "base_link", "link2", {}});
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
