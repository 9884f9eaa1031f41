// What every part of the emitter shares: how a number is printed, and the time spent
// lowering.
#pragma once

#include <string>

namespace pfgen {

// Time spent lowering expressions into the IR (with CSE), filled by emit_controller.
struct EmitStats {
  double lowering_seconds = 0.0;
};

// The shortest text that reads back to the same value, always with a decimal point
// (2.0, 1.0e-09, 0.1), and with an f suffix for float. Throws RangeError when the scalar
// type cannot hold the value (exact_double.hpp).
std::string format_literal(double value, bool use_float);

}  // namespace pfgen
