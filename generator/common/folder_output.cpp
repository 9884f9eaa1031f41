#include "pfgen/common/folder_output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>  // renameat2 (glibc, _GNU_SOURCE)
#include <cstdlib>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <vector>

#include "pfgen/common/fnv1a.hpp"

namespace pfgen {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kNameMax = 255;  // bytes of one file name (NAME_MAX)
constexpr const char* kLockSuffix = ".lock";
constexpr std::size_t kRandomLength = 6;  // the XXXXXX of mkstemps
// A lock file that nobody holds is taken as a killed run's only after this long: a run
// creates its lock file an instant before it locks it.
constexpr auto kStaleAfter = std::chrono::seconds(10);

// What every temporary sibling of a target named `name` starts with: `.NAME.pfgen-`, or
// `.pfgen-HASH-` when that would make the lock file's name longer than a file name may be.
std::string temporary_prefix(const std::string& name) {
  const std::string readable = "." + name + ".pfgen-";
  if (readable.size() + kRandomLength + std::string(kLockSuffix).size() <= kNameMax) {
    return readable;
  }
  return fmt::format(".pfgen-{:016x}-", fnv1a(name));
}

bool is_temporary(const std::string& entry, const std::string& prefix) {
  if (entry.size() != prefix.size() + kRandomLength || entry.rfind(prefix, 0) != 0) return false;
  for (std::size_t i = prefix.size(); i < entry.size(); ++i) {
    if (!std::isalnum(static_cast<unsigned char>(entry[i]))) return false;
  }
  return true;
}

bool older_than_stale_age(const fs::path& p) {
  std::error_code ec;
  const auto written = fs::last_write_time(p, ec);
  return !ec && fs::file_time_type::clock::now() - written > kStaleAfter;
}

// Removes temporary siblings of earlier runs that died (SIGKILL, power loss): a folder
// named like one whose lock file exists and is free. A folder without its lock file is not
// known to be pfgen's (it may be a user's `.out.pfgen-backup`) and is left alone. Best
// effort: what cannot be removed stays for a later run.
void remove_stale_temporaries(const fs::path& parent, const std::string& prefix) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const std::string name = entry.path().filename().string();
    if (!is_temporary(name, prefix)) continue;
    const fs::path lock = parent / (name + kLockSuffix);
    const int fd = ::open(lock.c_str(), O_RDWR | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && older_than_stale_age(lock)) {
      fs::remove_all(entry.path(), ec);
      ::unlink(lock.c_str());
    }
    ::close(fd);  // releases the lock
  }
}

// The temporary sibling and its lock, held until the object goes (or the process dies).
// With `create` false only the name is reserved (for the earlier output in the fallback of
// two renames).
class Temporary {
 public:
  Temporary(const fs::path& parent, const std::string& prefix, bool create = true) {
    for (int attempt = 0; attempt < 16 && folder_.empty(); ++attempt) {
      std::string pattern = (parent / (prefix + "XXXXXX" + kLockSuffix)).string();
      fd_ =
          ::mkostemps(pattern.data(), static_cast<int>(std::string(kLockSuffix).size()), O_CLOEXEC);
      if (fd_ < 0) break;
      ::flock(fd_, LOCK_EX);
      lock_ = pattern;
      const fs::path folder = pattern.substr(0, pattern.size() - std::string(kLockSuffix).size());
      std::error_code ec;
      if (create ? ::mkdir(folder.c_str(), 0700) == 0
                 : !fs::exists(fs::symlink_status(folder, ec))) {
        folder_ = folder;
      } else {
        release();
      }
    }
    if (folder_.empty()) {
      throw std::runtime_error("cannot create a temporary folder in " + parent.string());
    }
  }
  Temporary(const Temporary&) = delete;
  Temporary& operator=(const Temporary&) = delete;
  ~Temporary() { release(); }

  const fs::path& folder() const { return folder_; }

 private:
  void release() {
    if (fd_ < 0) return;
    ::unlink(lock_.c_str());
    ::close(fd_);
    fd_ = -1;
  }

  int fd_ = -1;
  fs::path lock_, folder_;
};

}  // namespace

fs::path output_folder(const fs::path& given) {
  if (given.empty()) throw std::runtime_error("no folder given");
  fs::path p = fs::absolute(given).lexically_normal();
  while (p.has_relative_path() && p.filename().empty()) p = p.parent_path();  // "dir/" is dir
  if (!p.has_relative_path()) throw std::runtime_error("it is the root folder");
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(p, ec))) {
    const fs::path link = fs::read_symlink(p, ec);
    const fs::path resolved = fs::canonical(p, ec);
    if (ec) {
      throw std::runtime_error("it is a symbolic link to " + link.string() +
                               ", which does not exist");
    }
    p = resolved;
  }
  const fs::file_status status = fs::status(p, ec);
  if (fs::exists(status) && !fs::is_directory(status)) {
    throw std::runtime_error("it exists and is not a folder (--force replaces only folders)");
  }
  const fs::path here = fs::weakly_canonical(fs::current_path(), ec);
  const fs::path real = fs::weakly_canonical(p, ec);
  const auto mismatch = std::mismatch(real.begin(), real.end(), here.begin(), here.end());
  if (mismatch.first == real.end()) {
    throw std::runtime_error(
        "it is the current folder or contains it; give a folder beside or below it");
  }
  return p;
}

void refuse_foreign_files(const fs::path& target, bool force,
                          const std::function<bool(const fs::path&)>& ours,
                          const std::string& what) {
  if (!fs::exists(target) || force) return;
  for (const auto& entry : fs::directory_iterator(target)) {
    if (!ours(entry.path())) {
      throw std::runtime_error("it holds " + entry.path().filename().string() + ", " + what +
                               " (use --force to replace the folder)");
    }
  }
}

// The permissions the new folder gets: those of the folder it replaces, or what mkdir would
// give under the process's umask.
fs::perms folder_permissions(const fs::path& target) {
  std::error_code ec;
  const fs::file_status status = fs::status(target, ec);
  if (!ec && fs::is_directory(status)) return status.permissions();
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return static_cast<fs::perms>(0777 & ~mask);
}

// Creates the missing ancestors of `folder`, removing them again unless `keep()` is called.
class CreatedParents {
 public:
  explicit CreatedParents(const fs::path& folder) {
    for (fs::path p = folder; !p.empty() && !fs::exists(p); p = p.parent_path()) {
      created_.push_back(p);
      if (p == p.parent_path()) break;
    }
    fs::create_directories(folder);
  }
  CreatedParents(const CreatedParents&) = delete;
  CreatedParents& operator=(const CreatedParents&) = delete;
  ~CreatedParents() {
    std::error_code ec;
    for (const fs::path& p : created_) fs::remove(p, ec);  // innermost first; only if empty
  }
  void keep() { created_.clear(); }

 private:
  std::vector<fs::path> created_;
};

std::string replace_folder(const fs::path& target, const NamedTexts& files,
                           const std::function<void(const fs::path&)>& finish) {
  const fs::path parent = target.parent_path();
  CreatedParents parents(parent);
  const fs::perms permissions = folder_permissions(target);
  const std::string prefix = temporary_prefix(target.filename().string());
  remove_stale_temporaries(parent, prefix);
  const Temporary temporary(parent, prefix);
  const fs::path& temp = temporary.folder();
  std::error_code ignored;
  try {
    for (const auto& [name, text] : files) {
      std::ofstream out(temp / name, std::ios::binary);
      out << text;
      out.close();
      if (!out) throw std::runtime_error("cannot write " + (temp / name).string());
    }
    if (finish) finish(temp);
    fs::permissions(temp, permissions);
    if (!fs::exists(target)) {
      fs::rename(temp, target);
      parents.keep();
      return "";
    }
    // One atomic swap where the file system supports it: there is no moment at which the
    // target is missing. Otherwise two renames, the earlier output kept until the second
    // under a name of its own that the lock protocol covers.
    fs::path earlier = temp;
    std::optional<Temporary> slot;
    if (renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
      slot.emplace(parent, prefix, false);
      earlier = slot->folder();
      fs::rename(target, earlier);
      try {
        fs::rename(temp, target);
      } catch (...) {
        fs::rename(earlier, target, ignored);  // the earlier output back where it was
        throw;
      }
    }
    // The new output is in place: failing to delete the old one is not a failed run.
    if (fs::remove_all(earlier, ignored) == static_cast<std::uintmax_t>(-1) || ignored) {
      return fmt::format("the earlier output could not be removed ({}); it was left in {}",
                         ignored.message(), earlier.string());
    }
    return "";
  } catch (...) {
    fs::remove_all(temp, ignored);
    throw;
  }
}

}  // namespace pfgen
