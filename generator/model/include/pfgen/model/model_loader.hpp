// Reads a model file (TOML) into a Model, checking everything that needs no derivation
// (syntax, keys, names, counts, expressions); see docs/model-format.md. The checks that
// need derivation come next, in mechanics/model_validation.hpp.
#pragma once

#include <string>

#include "pfgen/model/exact_double.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

inline constexpr std::size_t kMaxModelFileSize = std::size_t{16} << 20;  // 16 MiB
// Largest N, m and p: the Christoffel symbols alone take N^3 derivatives.
inline constexpr std::size_t kMaxDimension = 64;

// Loads the model at `path`. Throws InputError with every diagnostic of the file
// (FILE:LINE:COL: error: MESSAGE lines) when the model cannot be used.
Model load_model(const std::string& path);

// The same for text already in memory; `path` names it in diagnostics.
Model load_model_from_string(const std::string& text, const std::string& path);

// A range error of the derivation (exact_double.hpp) as the model's diagnostic, at its
// largest (overflow) or smallest (underflow) number.
InputError range_input_error(const Model& model, const RangeError& e);

}  // namespace pfgen
