// The symbolic forms of the conditions of transverse feedback linearization, (3.15) and
// (3.26): determinants of dh*g_v and [dh*g_v | kappa] in canonical form, where they are
// square and small enough to print.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "pfgen/control/control.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

struct SymbolicCondition {
  bool applies = false;                   // false: the counts rule the condition out
  std::optional<std::string> expression;  // the condition holds where expression != 0
  std::string form;                       // what the expression is, e.g. "det(dh*g_v)"
  bool identically_zero = false;          // the condition fails everywhere
  bool sufficient_only = false;           // expression != 0 implies the condition
  std::string note;                       // why there is no symbolic form, or a remark
};

// The symbolic forms alone (run in the current process, no time limit).
std::pair<SymbolicCondition, SymbolicCondition> symbolic_conditions(
    const Model& model, const Mechanics& mechanics, const ControlQuantities& control);

// (3.15) and (3.26) as the result of a child process (child_process.hpp records), and back.
std::string serialize_conditions(const SymbolicCondition& c315, const SymbolicCondition& c326);
bool deserialize_conditions(const std::string& data, SymbolicCondition& c315,
                            SymbolicCondition& c326);

}  // namespace pfgen
