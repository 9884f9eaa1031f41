// Which names a model may give to what it declares, so that the emitted C++ compiles and
// means what the model says (docs/model-format.md, "Names").
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace pfgen {

// Longest name a model may declare: file names NAME_test.cpp and the output folder's
// temporary sibling stay far below the 255 bytes of a file name.
inline constexpr std::size_t kMaxNameLength = 64;

// True when `name` matches [A-Za-z_][A-Za-z0-9_]*.
bool is_identifier(const std::string& name);
// True for C++ keywords and alternative tokens, and for reserved identifiers
// (a leading underscore followed by an upper-case letter, or a double underscore).
bool is_reserved_cpp_name(const std::string& name);

// Where a declared name ends up in the emitted code.
enum class NameUse {
  kNamespace,  // the model's name: a namespace at global scope
  kField,      // a parameter: a field of Params
  kUnemitted,  // coordinates, velocities, inputs: only inside expressions
};

// Why `name` cannot be used as `use` (for a diagnostic: "... is <reason>"), or nullopt.
// Covers the length limit, keywords and reserved identifiers, object-like macros of the
// headers emitted code includes or that compilers predefine (`NAN`, `M_PI`, `linux`),
// names the C library declares at global scope (`sin`, `tm`), and the emitted code's
// own names (`Params`, `Status`, `main`).
std::optional<std::string> unusable_name_reason(const std::string& name, NameUse use);

// True for an object-like macro of the headers emitted code includes (reserved_names.inc).
bool is_header_macro(const std::string& name);

}  // namespace pfgen
