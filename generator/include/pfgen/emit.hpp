// Emission of the allocation-free controller code (docs/generated-api.md): lowering of
// every function's expressions into the IR, printing with the literal policy, and the
// templates of templates/ filled in.
#pragma once

#include <string>

#include "pfgen/control.hpp"
#include "pfgen/mechanics.hpp"
#include "pfgen/model.hpp"

namespace pfgen {

// Time spent lowering expressions into the IR (with CSE), filled by emit_controller.
struct EmitStats {
  double lowering_seconds = 0.0;
};

struct EmitOptions {
  bool use_float = false;         // --scalar float
  std::string generator_version;  // for the banner
  EmitStats* stats = nullptr;     // optional
};

struct GeneratedFiles {
  std::string header;  // NAME.hpp
  std::string source;  // NAME.cpp
};

GeneratedFiles emit_controller(const Model& model, const Mechanics& mechanics,
                               const ControlQuantities& control, const EmitOptions& options);

// The shortest text that reads back to the same value, always with a decimal point
// (2.0, 1.0e-09, 0.1), and with an f suffix for float.
std::string format_literal(double value, bool use_float);

// Writes DIR/NAME.hpp and DIR/NAME.cpp: into a temporary sibling folder first, renamed
// into place only once both files are complete. Throws std::runtime_error on failure.
void write_generated(const GeneratedFiles& files, const std::string& dir, const std::string& name);

}  // namespace pfgen
