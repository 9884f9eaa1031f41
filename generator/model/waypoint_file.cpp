#include "pfgen/model/waypoint_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace pfgen {

namespace {

bool blank(char c) {
  return c == ' ' || c == '\t' || c == '\r';
}

}  // namespace

WaypointList parse_waypoint_csv(const std::string& text, std::size_t dimension, Diagnostics& diag) {
  WaypointList list;
  int line_number = 0;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (const std::size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::size_t first = 0;
    while (first < line.size() && blank(line[first])) ++first;
    if (first == line.size()) continue;
    std::vector<double> point;
    bool bad = false;
    for (std::size_t at = 0; at <= line.size() && !bad;) {
      std::size_t comma = line.find(',', at);
      if (comma == std::string::npos) comma = line.size();
      std::size_t a = at, b = comma;
      while (a < b && blank(line[a])) ++a;
      while (b > a && blank(line[b - 1])) --b;
      const SourcePos pos{line_number, static_cast<int>(a) + 1};
      const std::string field = line.substr(a, b - a);
      char* stop = nullptr;
      errno = 0;
      const double v = field.empty() ? 0.0 : std::strtod(field.c_str(), &stop);
      if (field.empty() || stop != field.c_str() + field.size()) {
        diag.error(pos, field.empty() ? std::string("a number is missing here")
                                      : fmt::format("\"{}\" is not a number", field));
        bad = true;
      } else if (!std::isfinite(v) || errno == ERANGE) {
        diag.error(pos, fmt::format("{} is not a finite number in the range of double", field));
        bad = true;
      }
      point.push_back(v);
      at = comma + 1;
    }
    if (bad) continue;
    if (point.size() != dimension) {
      diag.error({line_number, static_cast<int>(first) + 1},
                 fmt::format("this waypoint has {} numbers, not {} (one per output)", point.size(),
                             dimension));
      continue;
    }
    list.points.push_back(std::move(point));
    list.positions.push_back({line_number, static_cast<int>(first) + 1});
  }
  return list;
}

bool read_waypoint_file(const std::string& path, std::string& text, Diagnostics& diag) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    diag.error("is a directory, not a waypoint file");
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diag.error("cannot open the waypoint file");
    return false;
  }
  char chunk[1 << 16];
  while (text.size() <= kMaxWaypointFileSize && in.read(chunk, sizeof chunk).gcount() > 0)
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) {
    diag.error("cannot read the waypoint file");
    return false;
  }
  if (text.size() > kMaxWaypointFileSize) {
    diag.error(
        fmt::format("the waypoint file is larger than {} bytes (thin the path out: at most "
                    "10000 points are used)",
                    kMaxWaypointFileSize));
    return false;
  }
  return true;
}

}  // namespace pfgen
