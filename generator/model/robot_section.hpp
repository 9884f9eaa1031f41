// The [robot] table of a model file (docs/robots.md): the URDF chain it names, read and
// turned into coordinates, inputs, parameters, a Lagrangian and link-frame positions.
#pragma once

#include <toml++/toml.h>

#include <optional>
#include <string>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/robot/chain_lagrangian.hpp"
#include "pfgen/robot/urdf_chain.hpp"

namespace pfgen {

struct RobotSection {
  std::string urdf;    // as the model file writes it
  SourcePos urdf_pos;  // of [robot].urdf, where the URDF's warnings point
  RobotChain chain;
  Vec3 gravity{0, 0, -9.81};  // in the base frame
  bool damping = true;        // the URDF's joint damping is modelled
  ChainLagrangian lagrangian;
  std::vector<GiNaC::realsymbol> q, dq;
};

// Reads [robot] (the table at `node`) of the model at `model_path` (its URDF is relative to
// the model's folder). Reports problems at the [robot] key they belong to; nullopt then.
std::optional<RobotSection> load_robot_section(const toml::node& node,
                                               const std::string& model_path, Diagnostics& diag);

}  // namespace pfgen
