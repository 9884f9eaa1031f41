// A waypoint CSV (docs/paths.md): one point a line, `dimension` comma-separated numbers,
// '#' starting a comment, blank lines skipped. Errors name the CSV's own line and column.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "pfgen/common/diagnostics.hpp"

namespace pfgen {

// Files larger than this are refused before they are read whole.
inline constexpr std::size_t kMaxWaypointFileSize = 2u << 20;

struct WaypointList {
  std::vector<std::vector<double>> points;
  std::vector<SourcePos> positions;  // of each point (its line, column 1 or its first number)
};

// The points of `text` (the contents of a CSV); errors go to `diag`, whose file is the CSV.
WaypointList parse_waypoint_csv(const std::string& text, std::size_t dimension, Diagnostics& diag);

// Reads the file at `path` (at most kMaxWaypointFileSize bytes) into `text`; false (with an
// error in `diag`) when it cannot be read or is too large.
bool read_waypoint_file(const std::string& path, std::string& text, Diagnostics& diag);

}  // namespace pfgen
