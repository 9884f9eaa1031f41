#include "pfgen/model/parameter_plausibility.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>

namespace pfgen {

std::optional<std::string> physical_kind(const std::string& name) {
  const std::string stem = name.substr(0, name.find_first_of("0123456789_"));
  std::string lower = stem;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (stem == "m" || stem == "M" || lower == "mass") return "mass";
  if (lower == "l" || lower == "lc" || lower == "len" || lower == "length") return "length";
  if (stem == "I" || stem == "J" || lower == "inertia") return "inertia";
  // Ixx, Iyy, Izz: the moments of an inertia tensor (its products Ixy, ... may be negative).
  if (stem == "Ixx" || stem == "Iyy" || stem == "Izz") return "inertia";
  return std::nullopt;
}

void warn_implausible_parameters(Model& model) {
  for (const Parameter& p : model.parameters) {
    if (p.pos.line == 0 || !(p.value < 0)) continue;  // a URDF's numbers are checked there
    const auto kind = physical_kind(p.name);
    if (!kind) continue;
    model.warnings.push_back(Diagnostic{
        p.pos, fmt::format("parameter {} = {:.6g} is negative, but named like {} {}, which is "
                           "positive (the model is used as written)",
                           p.name, p.value, *kind == "inertia" ? "an" : "a", *kind)});
  }
}

}  // namespace pfgen
