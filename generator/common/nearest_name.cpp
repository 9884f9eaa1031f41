#include "pfgen/common/nearest_name.hpp"

#include <algorithm>

namespace pfgen {

namespace {

// Optimal string alignment distance (Damerau-Levenshtein without repeated edits of one
// substring): "nmae" is one swap from "name".
std::size_t edit_distance(const std::string& a, const std::string& b) {
  // One table in one allocation, (|a| + 1) x (|b| + 1), row-major.
  const std::size_t w = b.size() + 1;
  std::vector<std::size_t> d((a.size() + 1) * w);
  for (std::size_t i = 0; i <= a.size(); ++i) d[i * w] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      std::size_t v =
          std::min({d[(i - 1) * w + j] + 1, d[i * w + j - 1] + 1, d[(i - 1) * w + j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        v = std::min(v, d[(i - 2) * w + j - 2] + 1);
      }
      d[i * w + j] = v;
    }
  }
  return d[a.size() * w + b.size()];
}

}  // namespace

std::optional<std::string> nearest_name(const std::string& word,
                                        const std::vector<std::string>& candidates) {
  // Long keys (a pasted line) are not words anyone misspelt; measuring them costs |a| |b|.
  if (word.size() > 64) return std::nullopt;
  const std::size_t allowed = std::max<std::size_t>(1, word.size() / 3);
  std::optional<std::string> best;
  std::size_t best_distance = allowed + 1;
  for (const auto& c : candidates) {
    // More edits than allowed just to match the lengths: not a candidate (and no table to
    // fill, which keeps a file of 200000 unknown keys fast).
    const std::size_t length_gap =
        word.size() > c.size() ? word.size() - c.size() : c.size() - word.size();
    if (length_gap >= best_distance) continue;
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const auto name = nearest_name(word, candidates);
  return name ? " (did you mean \"" + *name + "\"?)" : "";
}

}  // namespace pfgen
