#include <iostream>

#include "pfgen/app/cli.hpp"

int main(int argc, char** argv) {
  return pfgen::run_cli(argc, argv, std::cout, std::cerr);
}
