// The pfgen command line (docs/cli.md): subcommands eval and check.
#pragma once

#include <ostream>

namespace pfgen {

inline constexpr int kExitOk = 0;
inline constexpr int kExitPropertyFails = 1;
inline constexpr int kExitBadInput = 2;
// A fault of pfgen itself (an internal error): nothing was written.
inline constexpr int kExitInternal = 3;

// Runs pfgen with the given arguments; machine-readable output goes to `out`,
// diagnostics and progress to `err`. Returns the exit status.
int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace pfgen
