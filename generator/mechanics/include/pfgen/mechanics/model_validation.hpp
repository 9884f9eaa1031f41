// Semantic checks of a parsed model that need symbolic or numeric work: the kinetic
// energy is a quadratic form in dq, M is symmetric positive definite, the forces are
// linear and homogeneous in u, the path interval is well formed.
#pragma once

#include <ginac/ginac.h>

#include <string>

#include "pfgen/model/model.hpp"

namespace pfgen {

// Checks a loaded model (model_loader.hpp) where that needs derivation, and throws
// InputError with every problem found. Returns M = d^2 K / d dq^2 for a Lagrangian model
// (empty for [equations]), for derive_mechanics.
GiNaC::matrix validate_model(const Model& model);

// load_model (or load_model_from_string) followed by validate_model: a model fit for
// derivation, as every command needs it.
Model load_valid_model(const std::string& path);
Model load_valid_model_from_string(const std::string& text, const std::string& path);

}  // namespace pfgen
