// `pfgen init --urdf FILE --tip LINK`: a starter model for a robot, written so that
// `pfgen check` passes on it as it stands (docs/robots.md, "Starting from a URDF").
#pragma once

#include <ostream>
#include <string>

namespace pfgen {

struct InitRequest {
  std::string urdf;    // the URDF file
  std::string tip;     // the chain's tip link
  std::string base;    // empty: the URDF's root link
  std::string output;  // the model file to write
  bool force = false;  // replace an existing file
  bool quiet = false;
};

// Writes the model and returns 0, or explains on `err` and returns 2 (nothing written).
int run_init(const InitRequest& request, std::ostream& out, std::ostream& err);

}  // namespace pfgen
