// Reads a model file (TOML) into a validated Model; see docs/model-format.md.
#pragma once

#include <string>

#include "pfgen/model.hpp"

namespace pfgen {

inline constexpr std::size_t kMaxModelFileSize = std::size_t{16} << 20;  // 16 MiB
// Largest N, m and p: the Christoffel symbols alone take N^3 derivatives.
inline constexpr std::size_t kMaxDimension = 64;

// Loads and validates the model at `path`. Throws InputError with every diagnostic of
// the file (FILE:LINE:COL: error: MESSAGE lines) when the model cannot be used.
Model load_model(const std::string& path);

// The same for text already in memory; `path` names it in diagnostics.
Model load_model_from_string(const std::string& text, const std::string& path);

// True when `name` matches [A-Za-z_][A-Za-z0-9_]*.
bool is_identifier(const std::string& name);
// True for C++ keywords and alternative tokens, and for reserved identifiers
// (a leading underscore followed by an upper-case letter, or a double underscore).
bool is_reserved_cpp_name(const std::string& name);

}  // namespace pfgen
