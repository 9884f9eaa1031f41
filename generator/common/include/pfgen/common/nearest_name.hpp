// The known name a misspelt one was probably meant to be ("did you mean \"potential\"?").
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace pfgen {

// The candidate nearest to `word` by edit distance (insertions, deletions, substitutions and
// swaps of neighbours), if it is within max(1, |word| / 3) edits; the first of equals.
std::optional<std::string> nearest_name(const std::string& word,
                                        const std::vector<std::string>& candidates);

// " (did you mean \"NAME\"?)" for nearest_name, or "".
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace pfgen
