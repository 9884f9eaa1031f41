// A URDF kinematic chain, read with urdfdom and checked: the links from a base to a tip,
// the links fixed (or locked) to them, their joints and inertials, all numeric. The
// symbolic Lagrangian is built from it by chain_lagrangian.hpp (docs/robots.md).
#pragma once

#include <array>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pfgen {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  // row-major

// What the model's [robot] table asks for.
struct RobotRequest {
  std::string base;  // empty: the URDF's root link
  std::string tip;
  std::vector<std::pair<std::string, double>> locked;  // joint -> held value
  std::optional<std::vector<std::string>> actuated;    // empty optional: every movable joint
};

// The inertial of one link, as the URDF writes it: mass, centre of mass and the inertia
// tensor's six components about the centre of mass in the inertial frame (rotation).
struct ChainInertial {
  double mass = 0.0;
  Vec3 com{};
  Mat3 rotation{};                  // link frame <- inertial frame
  std::array<double, 6> inertia{};  // ixx ixy ixz iyy iyz izz
};

// One link frame. Its pose relative to its parent frame is origin (xyz, rotation), then, when
// it is the child of a movable joint, the joint's motion about / along axis (in this frame).
struct ChainFrame {
  std::string link;  // the URDF's name
  int parent = -1;   // index into RobotChain::frames; -1 for the base
  Vec3 xyz{};
  Mat3 rotation{};
  int coordinate = -1;  // index into RobotChain::joints when moved by a joint, else -1
  Vec3 axis{};
  bool moving = false;  // some movable joint lies between the base and this frame
  std::optional<ChainInertial> inertial;
};

struct ChainJoint {
  std::string name;  // the URDF's name
  bool prismatic = false;
  bool actuated = true;
  std::optional<double> lower, upper;   // position limits (none for continuous joints)
  double effort = 0.0, velocity = 0.0;  // 0: the URDF gives none
  double damping = 0.0;                 // <dynamics damping>, viscous
};

struct RobotChain {
  std::string robot_name;
  std::vector<ChainFrame> frames;  // parents before children; frames[0] is the base
  std::vector<ChainJoint> joints;  // the coordinates, base to tip
  // What the URDF has that is usable but suspicious (a link's moments that break the
  // triangle inequality): shown as warnings at the model's [robot].urdf.
  std::vector<std::string> warnings;
};

// A URDF the request cannot use. `key` is the [robot] key the problem belongs to ("urdf",
// "base", "tip", "locked", "actuated"), where the model's diagnostic points.
class RobotError : public std::runtime_error {
 public:
  RobotError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }
  // Where in the URDF the element the message names (`link "l2"`, `joint "j1"`) is, when it
  // was found: 1-based line and column of its tag; 0 when not known.
  int urdf_line = 0, urdf_column = 0;

 private:
  std::string key_;
};

// The largest URDF file read (a 100 MB file is refused before it is parsed).
inline constexpr std::size_t kMaxUrdfSize = std::size_t{16} << 20;

// Reads the file (at most kMaxUrdfSize bytes) and the chain the request names from it.
RobotChain read_robot_chain(const std::string& urdf_path, const RobotRequest& request);
// The same from the URDF's text.
RobotChain parse_robot_chain(const std::string& urdf_text, const RobotRequest& request);

// The movable joints a chain base -> tip of the URDF at urdf_path would have to lock (off the
// chain, not mimicking another one), each with a value inside its limits (0 where allowed):
// what `pfgen init` writes as [robot].locked.
std::vector<std::pair<std::string, double>> joints_to_lock(const std::string& urdf_path,
                                                           const std::string& base,
                                                           const std::string& tip);

// A URDF name as a C++ identifier: characters outside [A-Za-z0-9_] become '_'.
std::string identifier_of(const std::string& urdf_name);

}  // namespace pfgen
