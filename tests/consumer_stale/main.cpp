// Prints the content hash the firmware was built with.
#include <cstdio>

#include "five_bar_waypoints.hpp"

int main() {
  std::printf("%s\n", five_bar_waypoints::kContentHash);
  return 0;
}
