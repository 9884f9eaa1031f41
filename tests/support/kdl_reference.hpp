// The reference for robots: Orocos KDL's chain built from a URDF read by urdfdom, as
// kdl_parser builds its tree, with the links pfgen lumps into a body (fixed or locked to it,
// off the path base -> tip) added with KDL's own inertia algebra. Shared by
// tests/robot_kdl_test.cpp and bench/robots (header-only; test and benchmark code only).
#pragma once

#include <urdf_parser/urdf_parser.h>

#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/segment.hpp>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace pfgen::kdl_reference {

inline KDL::Vector to_kdl(const urdf::Vector3& v) {
  return KDL::Vector(v.x, v.y, v.z);
}
inline KDL::Rotation to_kdl(const urdf::Rotation& r) {
  return KDL::Rotation::Quaternion(r.x, r.y, r.z, r.w);
}
inline KDL::Frame to_kdl(const urdf::Pose& p) {
  return KDL::Frame(to_kdl(p.rotation), to_kdl(p.position));
}

inline KDL::Joint to_kdl(const urdf::Joint& j) {
  const KDL::Frame origin = to_kdl(j.parent_to_joint_origin_transform);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, origin.p, origin.M * to_kdl(j.axis), KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, origin.p, origin.M * to_kdl(j.axis), KDL::Joint::TransAxis);
    default:
      return KDL::Joint(j.name, KDL::Joint::None);
  }
}

inline KDL::RigidBodyInertia to_kdl(const urdf::Inertial& i) {
  const KDL::Frame origin = to_kdl(i.origin);
  const KDL::RotationalInertia tensor(i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz);
  const KDL::RotationalInertia about_com =
      (origin.M * KDL::RigidBodyInertia(0, KDL::Vector::Zero(), tensor)).getRotationalInertia();
  return KDL::RigidBodyInertia(i.mass, origin.p, about_com);
}

// pfgen lumps the links fixed (or locked) to a chain link into its body; KDL's chain holds
// only the path base -> tip. So the reference adds, with KDL's own inertia algebra, every
// such off-path link to its parent segment (at the locked value for a locked joint).
inline KDL::RigidBodyInertia lumped_inertia(const urdf::Link& link,
                                            const std::set<std::string>& path,
                                            const std::map<std::string, double>& locked) {
  KDL::RigidBodyInertia inertia = link.inertial ? to_kdl(*link.inertial) : KDL::RigidBodyInertia();
  for (const urdf::LinkSharedPtr& child : link.child_links) {
    if (path.count(child->name)) continue;
    const urdf::Joint& j = *child->parent_joint;
    const auto it = locked.find(j.name);
    if (j.type != urdf::Joint::FIXED && it == locked.end()) continue;
    const KDL::Segment segment(child->name, to_kdl(j), to_kdl(j.parent_to_joint_origin_transform));
    inertia = inertia + segment.pose(it == locked.end() ? 0.0 : it->second) *
                            lumped_inertia(*child, path, locked);
  }
  return inertia;
}

inline KDL::Chain kdl_chain_of(const std::string& text, const std::string& base,
                               const std::string& tip,
                               const std::map<std::string, double>& locked) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(text);
  if (!urdf) throw std::runtime_error("urdfdom cannot read the URDF");
  std::vector<urdf::LinkConstSharedPtr> path;  // tip up to, without, base
  for (urdf::LinkConstSharedPtr l = urdf->getLink(tip); l && l->name != base; l = l->getParent()) {
    path.push_back(l);
  }
  std::set<std::string> names;
  for (const auto& l : path) names.insert(l->name);
  KDL::Chain chain;
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const urdf::Joint& j = *(*it)->parent_joint;
    chain.addSegment(KDL::Segment((*it)->name, to_kdl(j),
                                  to_kdl(j.parent_to_joint_origin_transform),
                                  lumped_inertia(**it, names, locked)));
  }
  return chain;
}

}  // namespace pfgen::kdl_reference
