// Semantic checks of a parsed model that need symbolic or numeric work: the kinetic
// energy is a quadratic form in dq, M is symmetric positive definite, the forces are
// linear and homogeneous in u, the path interval is well formed.
#pragma once

#include "pfgen/diagnostics.hpp"
#include "pfgen/model.hpp"

namespace pfgen {

void validate_model(const Model& model, Diagnostics& diagnostics);

}  // namespace pfgen
