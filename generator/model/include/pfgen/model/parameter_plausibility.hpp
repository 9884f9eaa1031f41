// Parameters whose names say what physical quantity they are (m1, l2, Izz) and whose values
// contradict it: a warning, not an error, since the name is only a convention.
#pragma once

#include <optional>
#include <string>

#include "pfgen/model/model.hpp"

namespace pfgen {

// "mass", "length" or "inertia" when the name reads like one (m, m1, m_tip, mass2, M;
// l, L2, lc1, length; I, I1, Izz, J2, inertia; not the products Ixy), nullopt otherwise. The
// letters before the first digit or underscore decide.
std::optional<std::string> physical_kind(const std::string& name);

// Appends to model.warnings, at its value's position, every [parameters] entry that is
// negative while named like a mass, length or inertia.
void warn_implausible_parameters(Model& model);

}  // namespace pfgen
