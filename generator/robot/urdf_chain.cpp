#include "pfgen/robot/urdf_chain.hpp"

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>

namespace pfgen {

namespace {

// A rotation entry this close to 0 or +-1 is that number: cos(pi/2) = 6.1e-17 in an rpy
// origin is a rounding error of the URDF's decimal, and keeping it would add a product to
// every expression through that joint. The change, 1e-14 at most, is far below the
// accuracy of any URDF's geometry.
constexpr double kSnap = 1e-14;

double snapped(double v) {
  if (std::abs(v) < kSnap) return 0.0;
  if (std::abs(v - 1.0) < kSnap) return 1.0;
  if (std::abs(v + 1.0) < kSnap) return -1.0;
  return v;
}

// The rotation of a unit quaternion, entry for entry as KDL computes it (so that both start
// from the same doubles).
Mat3 rotation_of(const urdf::Rotation& r) {
  const double x = r.x, y = r.y, z = r.z, w = r.w;
  const double x2 = x * x, y2 = y * y, z2 = z * z, w2 = w * w;
  Mat3 m = {w2 + x2 - y2 - z2,     2 * x * y - 2 * w * z, 2 * x * z + 2 * w * y,
            2 * x * y + 2 * w * z, w2 - x2 + y2 - z2,     2 * y * z - 2 * w * x,
            2 * x * z - 2 * w * y, 2 * y * z + 2 * w * x, w2 - x2 - y2 + z2};
  for (double& v : m) v = snapped(v);
  return m;
}

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
    }
  }
  return c;
}

// Rotation by angle about the unit axis a (Rodrigues).
Mat3 axis_rotation(const Vec3& a, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  return {t * a[0] * a[0] + c,        t * a[0] * a[1] - s * a[2], t * a[0] * a[2] + s * a[1],
          t * a[0] * a[1] + s * a[2], t * a[1] * a[1] + c,        t * a[1] * a[2] - s * a[0],
          t * a[0] * a[2] - s * a[1], t * a[1] * a[2] + s * a[0], t * a[2] * a[2] + c};
}

bool finite(std::initializer_list<double> values) {
  for (const double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// urdfdom reports its problems through console_bridge: collect them for our message
// instead of letting them reach stderr.
class CollectedMessages : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && messages_.size() < 3 &&
        std::find(messages_.begin(), messages_.end(), text) == messages_.end()) {
      messages_.push_back(text);
    }
  }
  std::string joined() const {
    std::string all;
    for (const auto& m : messages_) all += (all.empty() ? "" : "; ") + m;
    return all;
  }

 private:
  std::vector<std::string> messages_;
};

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& text) {
  static std::mutex mutex;  // console_bridge's handler is global
  const std::lock_guard<std::mutex> lock(mutex);
  CollectedMessages messages;
  console_bridge::useOutputHandler(&messages);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    throw RobotError("urdf", fmt::format("the URDF cannot be read: {}", e.what()));
  }
  console_bridge::restorePreviousOutputHandler();
  const std::string why = messages.joined();
  if (!model) {
    throw RobotError("urdf", "the URDF cannot be read" + (why.empty() ? "" : ": " + why));
  }
  // urdfdom reports some elements it cannot read (an <inertial> whose mass is "1,5") and goes
  // on without them: the link would silently lose its mass. Any error it reports is ours.
  if (!why.empty()) throw RobotError("urdf", "the URDF cannot be read: " + why);
  return model;
}

bool is_massless(const ChainInertial& in) {
  if (in.mass != 0) return false;
  for (const double v : in.inertia) {
    if (v != 0) return false;
  }
  return true;
}

// Refuses an inertial no body can have; returns a warning for one that is suspicious but
// usable ("" when it is fine). Semi-definite tensors are accepted, as KDL, Pinocchio and
// MuJoCo accept them: a point mass (a sensor or frame link with mass and a zero tensor) and a
// thin rod (one principal moment 0). Whether M is positive definite along the path is what
// matters, and `check` tests that.
std::string check_inertial(const ChainInertial& in, const std::string& link) {
  if (!finite({in.mass, in.com[0], in.com[1], in.com[2]}) ||
      !finite({in.inertia[0], in.inertia[1], in.inertia[2], in.inertia[3], in.inertia[4],
               in.inertia[5]})) {
    throw RobotError("urdf", fmt::format("link \"{}\": its inertial has a number that is not "
                                         "finite",
                                         link));
  }
  if (!(in.mass >= 0)) {
    throw RobotError("urdf", fmt::format("link \"{}\": mass {} is negative", link, in.mass));
  }
  // A subnormal number (1e-310) has lost its precision: no URDF means it.
  for (const double v : {in.mass, in.com[0], in.com[1], in.com[2], in.inertia[0], in.inertia[1],
                         in.inertia[2], in.inertia[3], in.inertia[4], in.inertia[5]}) {
    if (v != 0 && !std::isnormal(v)) {
      throw RobotError("urdf", fmt::format("link \"{}\": its inertial has {:g}, below double's "
                                           "normal range (2.2e-308): write 0 or a normal number",
                                           link, v));
    }
  }
  const auto& i = in.inertia;
  Eigen::Matrix3d tensor;
  tensor << i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5];
  const Eigen::Vector3d moments =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(tensor).eigenvalues();
  // The eigenvalues of a semi-definite tensor written in decimals may come out a rounding
  // below zero: only more than that is a negative moment.
  const double rounding = 1e-12 * std::max(std::abs(moments[2]), 1e-300);
  if (moments[0] < -rounding) {
    throw RobotError("urdf", fmt::format("link \"{}\": the inertia tensor has a negative principal "
                                         "moment (principal moments {:g}, {:g}, {:g})",
                                         link, moments[0], moments[1], moments[2]));
  }
  if (in.mass == 0 && moments[2] > 0) {
    throw RobotError("urdf", fmt::format("link \"{}\": mass 0 with a nonzero inertia tensor "
                                         "(principal moments {:g}, {:g}, {:g})",
                                         link, moments[0], moments[1], moments[2]));
  }
  // A rigid body's principal moments satisfy I3 <= I1 + I2; CAD exports break it by their
  // rounding and by lumping parts, so it is a warning with the margin, a relative slack of
  // 1e-6 for the decimals.
  const double sum = moments[0] + moments[1];
  if (moments[2] > sum * (1 + 1e-6)) {
    return fmt::format(
        "link \"{}\": the principal moments {:g}, {:g}, {:g} break the triangle "
        "inequality I3 <= I1 + I2 by {:.3g} % (no rigid body has them; they are "
        "used as written)",
        link, moments[0], moments[1], moments[2],
        sum > 0 ? 100.0 * (moments[2] - sum) / sum : 100.0);
  }
  return "";
}

class ChainBuilder {
 public:
  ChainBuilder(const urdf::ModelInterface& urdf, const RobotRequest& request)
      : urdf_(urdf), request_(request) {}

  RobotChain build() {
    chain_.robot_name = urdf_.getName();
    const urdf::LinkConstSharedPtr base =
        find_link(request_.base.empty() ? urdf_.getRoot()->name : request_.base, "base");
    const urdf::LinkConstSharedPtr tip = find_link(request_.tip, "tip");
    check_single_parents();
    mark_path(base, tip);
    check_locked_names();
    ChainFrame frame;
    frame.link = base->name;
    frame.rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    chain_.frames.push_back(frame);
    add_children(*base, 0, 0);
    mark_actuated();
    check_bodies();
    return chain_;
  }

 private:
  urdf::LinkConstSharedPtr find_link(const std::string& name, const std::string& key) {
    const urdf::LinkConstSharedPtr link = urdf_.getLink(name);
    if (!link) {
      throw RobotError(key,
                       fmt::format("the URDF \"{}\" has no link \"{}\"", urdf_.getName(), name));
    }
    return link;
  }

  // The links from tip up to base: the chain.
  void mark_path(const urdf::LinkConstSharedPtr& base, const urdf::LinkConstSharedPtr& tip) {
    urdf::LinkConstSharedPtr link = tip;
    std::size_t steps = 0;
    while (link && link->name != base->name) {
      on_path_.insert(link->name);
      link = link->getParent();
      if (++steps > urdf_.links_.size()) {
        throw RobotError("urdf", "the URDF's links form a loop");
      }
    }
    if (!link) {
      throw RobotError("tip", fmt::format("link \"{}\" is not below the base \"{}\" in the URDF",
                                          tip->name, base->name));
    }
  }

  void check_locked_names() {
    for (const auto& [name, value] : request_.locked) {
      const urdf::JointConstSharedPtr j = urdf_.getJoint(name);
      if (!j) {
        throw RobotError("locked", fmt::format("the URDF has no joint \"{}\" to lock", name));
      }
      if (!(j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS ||
            j->type == urdf::Joint::PRISMATIC)) {
        throw RobotError("locked",
                         fmt::format("joint \"{}\" is not revolute, continuous or prismatic; only "
                                     "those can be locked",
                                     name));
      }
      if (!std::isfinite(value)) {
        throw RobotError("locked", fmt::format("joint \"{}\" is locked at a value that is not "
                                               "finite",
                                               name));
      }
    }
  }

  std::optional<double> locked_value(const urdf::Joint& j, std::size_t depth = 0) const {
    for (const auto& [name, value] : request_.locked) {
      if (name == j.name) return value;
    }
    // A joint that mimics a locked one is locked with it.
    if (j.mimic) {
      if (depth > urdf_.joints_.size()) {
        throw RobotError("urdf",
                         fmt::format("joint \"{}\": its <mimic> joints form a loop", j.name));
      }
      const urdf::JointConstSharedPtr leader = urdf_.getJoint(j.mimic->joint_name);
      if (leader) {
        if (const auto v = locked_value(*leader, depth + 1)) {
          const double value = j.mimic->multiplier * *v + j.mimic->offset;
          if (!std::isfinite(value)) {
            throw RobotError("urdf", fmt::format("joint \"{}\" mimics joint \"{}\" at a value "
                                                 "that is not finite",
                                                 j.name, leader->name));
          }
          return value;
        }
      }
    }
    return std::nullopt;
  }

  // Every link has at most one parent joint: two would close a loop, which a tree (and the
  // chain's recursion) cannot hold.
  void check_single_parents() const {
    std::set<std::string> children;
    for (const auto& [name, joint] : urdf_.joints_) {
      if (joint->child_link_name == joint->parent_link_name ||
          !children.insert(joint->child_link_name).second) {
        throw RobotError("urdf", fmt::format("link \"{}\" is the child of more than one joint "
                                             "(joint \"{}\" closes a loop); a URDF is a tree",
                                             joint->child_link_name, name));
      }
    }
  }

  void add_children(const urdf::Link& link, int parent, int depth) {
    if (depth > 10000) throw RobotError("urdf", "the URDF's tree is deeper than 10000 links");
    // A frame fixed to the base does not move: mechanisms mounted on it (a camera's pan
    // joint on a table) do not move the chain and are left out.
    const bool parent_is_static = !chain_.frames[static_cast<std::size_t>(parent)].moving;
    for (const urdf::JointSharedPtr& j : link.child_joints) {
      const urdf::LinkConstSharedPtr child = urdf_.getLink(j->child_link_name);
      if (!child) continue;  // urdfdom refuses such files; kept safe anyway
      const bool on_path = on_path_.count(child->name) > 0;
      const bool movable = j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS ||
                           j->type == urdf::Joint::PRISMATIC;
      const std::optional<double> locked = movable ? locked_value(*j) : std::nullopt;
      // Other mechanisms on the fixed base do not move the chain: they are left out.
      if (parent_is_static && !on_path && movable && !locked) continue;
      if (j->type == urdf::Joint::FLOATING || j->type == urdf::Joint::PLANAR ||
          j->type == urdf::Joint::UNKNOWN) {
        if (parent_is_static && !on_path) continue;
        throw RobotError("urdf", fmt::format("joint \"{}\" is {}; the chain takes revolute, "
                                             "continuous, prismatic and fixed joints",
                                             j->name,
                                             j->type == urdf::Joint::FLOATING ? "floating"
                                             : j->type == urdf::Joint::PLANAR ? "planar"
                                                                              : "of unknown type"));
      }
      if (movable && !locked && !on_path) {
        throw RobotError(
            "locked",
            fmt::format("joint \"{}\" moves link \"{}\", which is not on the chain "
                        "\"{}\" -> \"{}\": lock it (locked = {{ \"{}\" = 0.0 }})",
                        j->name, child->name, chain_.frames.front().link, request_.tip, j->name));
      }
      if (movable && !locked && j->mimic) {
        throw RobotError("locked", fmt::format("joint \"{}\" mimics joint \"{}\"; pfgen takes a "
                                               "mimic joint only locked (lock it or the joint it "
                                               "mimics)",
                                               j->name, j->mimic->joint_name));
      }
      add_frame(*j, *child, parent, movable, locked);
      add_children(*child, static_cast<int>(chain_.frames.size()) - 1, depth + 1);
    }
  }

  void add_frame(const urdf::Joint& j, const urdf::Link& child, int parent, bool movable,
                 const std::optional<double>& locked) {
    const urdf::Pose& o = j.parent_to_joint_origin_transform;
    if (!finite({o.position.x, o.position.y, o.position.z, o.rotation.x, o.rotation.y, o.rotation.z,
                 o.rotation.w})) {
      throw RobotError("urdf", fmt::format("joint \"{}\": its origin has a number that is not "
                                           "finite",
                                           j.name));
    }
    ChainFrame f;
    f.link = child.name;
    f.parent = parent;
    f.xyz = {o.position.x, o.position.y, o.position.z};
    f.rotation = rotation_of(o.rotation);
    f.moving = chain_.frames[static_cast<std::size_t>(parent)].moving;
    if (movable) {
      const double n = std::sqrt(j.axis.x * j.axis.x + j.axis.y * j.axis.y + j.axis.z * j.axis.z);
      if (!(n > 0) || !std::isfinite(n)) {
        throw RobotError("urdf",
                         fmt::format("joint \"{}\": its axis is zero or not finite", j.name));
      }
      const Vec3 axis = {snapped(j.axis.x / n), snapped(j.axis.y / n), snapped(j.axis.z / n)};
      const bool prismatic = j.type == urdf::Joint::PRISMATIC;
      if (locked && j.limits && j.type != urdf::Joint::CONTINUOUS &&
          j.limits->lower < j.limits->upper &&
          (*locked < j.limits->lower || *locked > j.limits->upper)) {
        throw RobotError("locked", fmt::format("joint \"{}\" is locked at {}, outside its limits "
                                               "[{}, {}]",
                                               j.name, *locked, j.limits->lower, j.limits->upper));
      }
      if (locked) {
        // Held: part of the fixed transform, at the locked value.
        if (prismatic) {
          for (int i = 0; i < 3; ++i) {
            f.xyz[i] += *locked * (f.rotation[3 * i] * axis[0] + f.rotation[3 * i + 1] * axis[1] +
                                   f.rotation[3 * i + 2] * axis[2]);
          }
        } else {
          f.rotation = multiply(f.rotation, axis_rotation(axis, *locked));
        }
      } else {
        f.coordinate = static_cast<int>(chain_.joints.size());
        f.axis = axis;
        f.moving = true;
        chain_.joints.push_back(joint_of(j, prismatic));
      }
    }
    if (!finite({f.xyz[0], f.xyz[1], f.xyz[2]}) ||
        !std::all_of(f.rotation.begin(), f.rotation.end(),
                     [](double v) { return std::isfinite(v); })) {
      throw RobotError("urdf", fmt::format("joint \"{}\": the pose of link \"{}\" (at its locked "
                                           "value) is not finite",
                                           j.name, child.name));
    }
    if (child.inertial) f.inertial = inertial_of(*child.inertial, child.name);
    chain_.frames.push_back(f);
  }

  static ChainJoint joint_of(const urdf::Joint& j, bool prismatic) {
    ChainJoint c;
    c.name = j.name;
    c.prismatic = prismatic;
    if (j.limits) {
      if (!finite({j.limits->lower, j.limits->upper, j.limits->effort, j.limits->velocity})) {
        throw RobotError("urdf", fmt::format("joint \"{}\": a limit is not finite", j.name));
      }
      if (j.type != urdf::Joint::CONTINUOUS && j.limits->lower < j.limits->upper) {
        c.lower = j.limits->lower;
        c.upper = j.limits->upper;
      }
      c.effort = j.limits->effort;
      c.velocity = j.limits->velocity;
    }
    if (j.dynamics) {
      if (!std::isfinite(j.dynamics->damping) || j.dynamics->damping < 0) {
        throw RobotError("urdf", fmt::format("joint \"{}\": damping {} is not a finite number "
                                             ">= 0",
                                             j.name, j.dynamics->damping));
      }
      c.damping = j.dynamics->damping;
    }
    return c;
  }

  static ChainInertial inertial_of(const urdf::Inertial& in, const std::string& link) {
    ChainInertial c;
    c.mass = in.mass;
    c.com = {in.origin.position.x, in.origin.position.y, in.origin.position.z};
    if (!finite({in.origin.rotation.x, in.origin.rotation.y, in.origin.rotation.z,
                 in.origin.rotation.w})) {
      throw RobotError("urdf", fmt::format("link \"{}\": its inertial origin is not finite", link));
    }
    c.rotation = rotation_of(in.origin.rotation);
    c.inertia = {in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz};
    return c;
  }

  void mark_actuated() {
    if (!request_.actuated) return;
    for (auto& j : chain_.joints) j.actuated = false;
    std::set<std::string> seen;
    for (const auto& name : *request_.actuated) {
      if (!seen.insert(name).second) {
        throw RobotError("actuated", fmt::format("joint \"{}\" is listed twice", name));
      }
      bool found = false;
      for (auto& j : chain_.joints) {
        if (j.name == name) {
          j.actuated = found = true;
        }
      }
      if (!found) {
        throw RobotError("actuated", fmt::format("\"{}\" is not a movable joint of the chain "
                                                 "\"{}\" -> \"{}\"",
                                                 name, chain_.frames.front().link, request_.tip));
      }
    }
  }

  // Each body a joint moves (its link and the links fixed to it) must have mass; every
  // inertial that moves must be physical.
  void check_bodies() {
    if (chain_.joints.empty()) {
      throw RobotError("tip", fmt::format("the chain \"{}\" -> \"{}\" has no movable joint",
                                          chain_.frames.front().link, request_.tip));
    }
    std::vector<double> body_mass(chain_.joints.size(), 0.0);
    std::vector<int> body_of(chain_.frames.size(), -1);
    for (std::size_t k = 1; k < chain_.frames.size(); ++k) {
      const ChainFrame& f = chain_.frames[k];
      body_of[k] = f.coordinate >= 0 ? f.coordinate : body_of[static_cast<std::size_t>(f.parent)];
      if (!f.moving || !f.inertial) continue;
      if (is_massless(*f.inertial)) {
        // <mass value="0"/> with a zero tensor: a frame's placeholder, not a body.
        chain_.frames[k].inertial.reset();
        continue;
      }
      const std::string warning = check_inertial(*f.inertial, f.link);
      if (!warning.empty()) chain_.warnings.push_back(warning);
      body_mass[static_cast<std::size_t>(body_of[k])] += f.inertial->mass;
    }
    // A joint of the serial chain moves its own body and every body after it. A massless
    // body between massive ones is fine (M stays positive definite where the others make it
    // so, and check tests that along the path); a joint that moves no mass at all is not.
    std::vector<double> moved_mass(body_mass.size() + 1, 0.0);
    for (std::size_t i = body_mass.size(); i-- > 0;)
      moved_mass[i] = moved_mass[i + 1] + body_mass[i];
    for (std::size_t k = 1; k < chain_.frames.size(); ++k) {
      const ChainFrame& f = chain_.frames[k];
      if (f.coordinate >= 0 && !(moved_mass[static_cast<std::size_t>(f.coordinate)] > 0)) {
        throw RobotError(
            "urdf",
            fmt::format("link \"{}\", moved by joint \"{}\", has no inertial "
                        "urdfdom could read, nor has any link it moves: a joint must move mass",
                        f.link, chain_.joints[static_cast<std::size_t>(f.coordinate)].name));
      }
    }
  }

  const urdf::ModelInterface& urdf_;
  const RobotRequest& request_;
  std::set<std::string> on_path_;
  RobotChain chain_;
};

}  // namespace

namespace {

// The position of the tag of the first link or joint a message names (`link "l2"`), found in
// the URDF's text: `<link name="l2"` (either quote, any spacing).
void locate(RobotError& e, const std::string& text) {
  // pfgen's own messages say `link "l2"`, urdfdom's `Link [l2]`.
  static const std::regex named(R"(\b(link|joint) \"([^"]+)\")");
  static const std::regex urdfdom(R"(\b(Link|Joint) \[([^\]]+)\])");
  std::smatch m;
  const std::string message = e.what();
  if (!std::regex_search(message, m, named) && !std::regex_search(message, m, urdfdom)) return;
  std::string kind = m[1].str();
  kind[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(kind[0])));
  // The text is searched by hand, not by std::regex (whose backtracking recurses per
  // character of a 16 MiB file): each `name="X"` (or 'X') whose tag opens with `<kind`.
  const std::string name = m[2].str();
  std::size_t at = std::string::npos;
  for (const char quote : {'"', '\''}) {
    const std::string key = std::string("name=") + quote + name + quote;
    for (std::size_t found = text.find(key); found != std::string::npos;
         found = text.find(key, found + 1)) {
      const std::size_t open = text.rfind('<', found);
      if (open == std::string::npos || text.find('>', open) < found) continue;
      std::size_t word = open + 1;
      while (word < found && std::isspace(static_cast<unsigned char>(text[word]))) ++word;
      if (text.compare(word, kind.size(), kind) == 0) {
        at = std::min(at, open);
        break;
      }
    }
  }
  if (at == std::string::npos) return;
  e.urdf_line =
      1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  const std::size_t line_start = text.rfind('\n', at == 0 ? 0 : at - 1);
  e.urdf_column =
      static_cast<int>(at - (line_start == std::string::npos || at == 0 ? 0 : line_start + 1)) + 1;
}

}  // namespace

RobotChain parse_robot_chain(const std::string& urdf_text, const RobotRequest& request) {
  try {
    const urdf::ModelInterfaceSharedPtr urdf = parse_urdf(urdf_text);
    return ChainBuilder(*urdf, request).build();
  } catch (RobotError& e) {
    if (urdf_text.size() <= kMaxUrdfSize) locate(e, urdf_text);
    throw;
  }
}

namespace {

std::string read_urdf_file(const std::string& urdf_path) {
  std::ifstream in(urdf_path, std::ios::binary);
  if (!in) throw RobotError("urdf", fmt::format("cannot open the URDF file \"{}\"", urdf_path));
  std::string text;
  char chunk[1 << 16];
  while (text.size() <= kMaxUrdfSize && in.read(chunk, sizeof chunk).gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad())
    throw RobotError("urdf", fmt::format("cannot read the URDF file \"{}\"", urdf_path));
  if (text.size() > kMaxUrdfSize) {
    throw RobotError("urdf", fmt::format("the URDF file \"{}\" is larger than {} bytes", urdf_path,
                                         kMaxUrdfSize));
  }
  return text;
}

}  // namespace

RobotChain read_robot_chain(const std::string& urdf_path, const RobotRequest& request) {
  return parse_robot_chain(read_urdf_file(urdf_path), request);
}

std::vector<std::pair<std::string, double>> joints_to_lock(const std::string& urdf_path,
                                                           const std::string& base,
                                                           const std::string& tip) {
  const std::string text = read_urdf_file(urdf_path);
  urdf::ModelInterfaceSharedPtr urdf;
  try {
    urdf = parse_urdf(text);
  } catch (RobotError& e) {
    locate(e, text);
    throw;
  }
  const std::string base_name = base.empty() ? urdf->getRoot()->name : base;
  std::set<std::string> on_path;
  for (urdf::LinkConstSharedPtr l = urdf->getLink(tip); l && l->name != base_name;
       l = l->getParent()) {
    on_path.insert(l->name);
  }
  std::vector<std::pair<std::string, double>> locked;
  for (const auto& [name, joint] : urdf->joints_) {
    const bool movable = joint->type == urdf::Joint::REVOLUTE ||
                         joint->type == urdf::Joint::CONTINUOUS ||
                         joint->type == urdf::Joint::PRISMATIC;
    if (!movable || on_path.count(joint->child_link_name) || joint->mimic) continue;
    // Only joints below a link of the chain matter (other mechanisms on the base are left out).
    bool below_chain = false;
    for (urdf::LinkConstSharedPtr l = urdf->getLink(joint->parent_link_name); l;
         l = l->getParent()) {
      if (on_path.count(l->name)) below_chain = true;
      if (l->name == base_name) break;
    }
    if (!below_chain) continue;
    double value = 0.0;
    if (joint->limits && joint->type != urdf::Joint::CONTINUOUS &&
        joint->limits->lower < joint->limits->upper) {
      value = std::min(std::max(0.0, joint->limits->lower), joint->limits->upper);
    }
    locked.emplace_back(name, value);
  }
  return locked;
}

std::string identifier_of(const std::string& urdf_name) {
  std::string id = urdf_name;
  for (char& c : id) {
    const auto u = static_cast<unsigned char>(c);
    if (!(std::isalnum(u) || c == '_')) c = '_';
  }
  return id;
}

}  // namespace pfgen
