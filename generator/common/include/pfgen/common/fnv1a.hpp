// FNV-1a, 64 bits: the content hash of model files and the short names of temporary folders.
#pragma once

#include <cstdint>
#include <string>

namespace pfgen {

inline std::uint64_t fnv1a(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace pfgen
