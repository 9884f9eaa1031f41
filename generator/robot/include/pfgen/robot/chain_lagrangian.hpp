// The Lagrangian of a URDF chain: kinetic energy from each body's twist in its own frame,
// potential from the centres of mass, Rayleigh dissipation from joint damping, and the
// positions of the link frames in the base frame (docs/robots.md).
#pragma once

#include <ginac/ginac.h>

#include <array>
#include <string>
#include <vector>

#include "pfgen/robot/urdf_chain.hpp"

namespace pfgen {

// A number of the URDF that becomes a model parameter, so that identified values can
// replace it (`pfgen eval --param`, the emitted Params).
struct RobotParameter {
  std::string name;  // LINK_m, LINK_cx, LINK_ixx, ..., JOINT_damping
  GiNaC::realsymbol symbol;
  double value = 0.0;
};

struct FramePosition {
  std::string link;                // the URDF's name; LINK_x, LINK_y, LINK_z in [output].y
  std::array<GiNaC::ex, 3> value;  // in the base frame
};

struct ChainLagrangian {
  GiNaC::ex kinetic, potential, dissipation;
  std::vector<RobotParameter> parameters;
  std::vector<FramePosition> frames;
  // The centre of mass of every moving link with an inertial, in the base frame:
  // LINK_com_x, LINK_com_y, LINK_com_z in [output].y.
  std::vector<FramePosition> centres;
};

// q and dq: one symbol per chain joint, base to tip. gravity in the base frame.
ChainLagrangian chain_lagrangian(const RobotChain& chain, const std::vector<GiNaC::realsymbol>& q,
                                 const std::vector<GiNaC::realsymbol>& dq, const Vec3& gravity,
                                 bool damping);

// The exact rational a double's shortest decimal writes (0.1 -> 1/10): what the model
// loader makes of a number in a model file, so URDF numbers behave the same.
GiNaC::numeric decimal_value(double v);

}  // namespace pfgen
