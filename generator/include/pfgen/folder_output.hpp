// Output folders that are never half-written: the files go into a temporary sibling folder,
// which replaces the target only once it is complete. Shared by `generate` and `report`.
#pragma once

#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace pfgen {

using NamedTexts = std::vector<std::pair<std::string, std::string>>;  // file name, content

// Creates a temporary sibling of `target`, writes `files` into it, calls `finish` on it
// (more work in the folder, e.g. drawing a plot), and swaps it into place: one atomic
// renameat2(RENAME_EXCHANGE) where the file system supports it, otherwise two renames that
// keep the earlier folder until the second. On any failure the temporary folder is removed
// and the exception rethrown (std::runtime_error for pfgen's own failures).
void replace_folder(const std::filesystem::path& target, const NamedTexts& files,
                    const std::function<void(const std::filesystem::path&)>& finish = nullptr);

// Throws std::runtime_error("it holds NAME, which ...") when `target` exists (and `force`
// is false) and holds an entry for which `ours` is false; `what` completes the message.
void refuse_foreign_files(const std::filesystem::path& target, bool force,
                          const std::function<bool(const std::filesystem::path&)>& ours,
                          const std::string& what);

}  // namespace pfgen
