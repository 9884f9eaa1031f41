// Where a toml++ node or key stands in its file, as a diagnostic position.
#pragma once

#include <toml++/toml.h>

#include "pfgen/common/diagnostics.hpp"

namespace pfgen {

inline SourcePos pos_of(const toml::source_region& r) {
  return SourcePos{static_cast<int>(r.begin.line), static_cast<int>(r.begin.column)};
}
inline SourcePos pos_of(const toml::node& n) {
  return pos_of(n.source());
}

}  // namespace pfgen
