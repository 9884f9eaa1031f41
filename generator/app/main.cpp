#include <exception>
#include <iostream>

#include "pfgen/app/cli.hpp"

int main(int argc, char** argv) {
  // No input may end pfgen by an uncaught exception: whatever escapes the subcommands (their
  // own handlers turn input errors into positioned messages) is an internal error, exit 3.
  try {
    return pfgen::run_cli(argc, argv, std::cout, std::cerr);
  } catch (const std::exception& e) {
    std::cerr << "pfgen: error: internal error, please report: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "pfgen: error: internal error, please report: an unknown exception\n";
  }
  return pfgen::kExitInternal;
}
