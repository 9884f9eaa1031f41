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

// The folder `given` names as an output folder: absolute and normal (`dir/` and `dir/.` are
// `dir`), a symbolic link followed to the folder it points at (whose contents are then
// replaced; the link stays). Throws std::runtime_error with the reason when it cannot be
// one: it exists and is not a folder (a file, a device: --force replaces folders only), a
// link to nothing, the root, or the current folder or one that contains it.
std::filesystem::path output_folder(const std::filesystem::path& given);

// Creates a temporary sibling of `target` (an output_folder), writes `files` into it, calls
// `finish` on it (more work in the folder, e.g. drawing a plot), and swaps it into place:
// one atomic renameat2(RENAME_EXCHANGE) where the file system supports it, otherwise two
// renames that keep the earlier folder until the second. On any failure before the swap the
// temporary folder is removed and the exception rethrown (std::runtime_error for pfgen's own
// failures). The temporary sibling is `.NAME.pfgen-XXXXXX` (`.pfgen-HASH-XXXXXX` when NAME
// is too long for that) with a lock file beside it for as long as the run lives; siblings of
// earlier runs that were killed (their lock is free) are removed first. Returns a warning,
// or "": the earlier output could not be removed after the swap (the new one is in place).
std::string replace_folder(
    const std::filesystem::path& target, const NamedTexts& files,
    const std::function<void(const std::filesystem::path&)>& finish = nullptr);

// Throws std::runtime_error("it holds NAME, which ...") when `target` exists (and `force`
// is false) and holds an entry for which `ours` is false; `what` completes the message.
void refuse_foreign_files(const std::filesystem::path& target, bool force,
                          const std::function<bool(const std::filesystem::path&)>& ours,
                          const std::string& what);

}  // namespace pfgen
