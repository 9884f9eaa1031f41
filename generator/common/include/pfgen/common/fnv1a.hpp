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

// A model's content hash, 16 hex digits: of its file's bytes, then chained with a robot's
// URDF (model_hash_with(hash, urdf_bytes)). pfsim computes it the same way to tell whether
// a built-in model's code is that of the file it is given.
inline std::string model_hash(const std::string& bytes) {
  static const char kHex[] = "0123456789abcdef";
  std::uint64_t h = fnv1a(bytes);
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) out[static_cast<std::size_t>(i)] = kHex[h & 15];
  return out;
}
inline std::string model_hash_with(const std::string& hash, const std::string& more_bytes) {
  return model_hash(hash + ":" + more_bytes);
}

}  // namespace pfgen
