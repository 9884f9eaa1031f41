#include "pfgen/folder_output.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>  // renameat2 (glibc, _GNU_SOURCE)
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace pfgen {

namespace fs = std::filesystem;

void refuse_foreign_files(const fs::path& target, bool force,
                          const std::function<bool(const fs::path&)>& ours,
                          const std::string& what) {
  if (!fs::exists(target) || force) return;
  if (!fs::is_directory(target)) throw std::runtime_error("it exists and is not a folder");
  for (const auto& entry : fs::directory_iterator(target)) {
    if (!ours(entry.path())) {
      throw std::runtime_error("it holds " + entry.path().filename().string() + ", " + what +
                               " (use --force to replace the folder)");
    }
  }
}

void replace_folder(const fs::path& target_dir, const NamedTexts& files,
                    const std::function<void(const fs::path&)>& finish) {
  const fs::path target = fs::absolute(target_dir).lexically_normal();
  const fs::path parent = target.parent_path();
  fs::create_directories(parent);
  std::string pattern = (parent / ("." + target.filename().string() + ".pfgen-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr)
    throw std::runtime_error("cannot create a folder next to " + target.string());
  const fs::path temp(pattern);
  try {
    for (const auto& [name, text] : files) {
      std::ofstream out(temp / name, std::ios::binary);
      out << text;
      out.close();
      if (!out) throw std::runtime_error("cannot write " + (temp / name).string());
    }
    if (finish) finish(temp);
    fs::permissions(temp, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
    if (!fs::exists(target)) {
      fs::rename(temp, target);
      return;
    }
    // One atomic swap where the file system supports it: there is no moment at which the
    // target is missing. Otherwise two renames, the earlier output kept until the second.
    if (renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(temp);
      return;
    }
    const fs::path old = parent / ("." + target.filename().string() + ".pfgen-old");
    fs::remove_all(old);
    fs::rename(target, old);
    fs::rename(temp, target);
    fs::remove_all(old);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temp, ignored);
    throw;
  }
}

}  // namespace pfgen
