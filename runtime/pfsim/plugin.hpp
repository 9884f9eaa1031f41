// Any model file, no rebuild: pfsim generates the model's controller with pfgen, compiles it
// with the simulation into a shared object (a plugin) and runs it through dlopen. Plugins are
// cached by the model's content hash (with its URDF's), pfgen's version, the compiler, the
// flags and the pfsim executable itself; concurrent runs build each one once (a lock) and
// publish it by an atomic rename, so a run never loads a half-written plugin.
#pragma once

#include <string>
#include <vector>

#include "runner.hpp"

namespace pfgen::pfsim {

// The plugin's entry points (extern "C", found by dlsym).
using PluginRun = int (*)(const Options*, std::ostream*, std::ostream*);
// Upper case: no model can clash with them (pfgen's names are lower-case identifiers).
inline constexpr const char* kPluginRunSymbol = "PfsimPluginRun";
inline constexpr const char* kPluginAbiSymbol = "PfsimPluginAbi";
inline constexpr int kPluginAbi = 2;  // bumped when Options or the entry points change

// How plugins are built: by the pfgen and the C++ compiler pfsim was configured with, against
// the runtime headers of its build tree or of the installed package (whichever pfsim runs
// from). PFSIM_CXX in the environment names another compiler.
struct Toolchain {
  std::string pfgen, compiler;
  std::vector<std::string> flags;  // -std=c++17 -O2 ... -I...
  std::string identity;            // what else goes into the cache key
};
Toolchain toolchain();

// The model's content hash, as pfgen computes it (model_hash of the file, with the URDF of a
// [robot] table); throws ScenarioError when the file cannot be read.
std::string model_file_hash(const std::string& model_path);

// The model's `name` (its file stem without one).
std::string model_file_name(const std::string& model_path);

// The plugin of the model file in `cache` (built there first if needed); `progress` gets a
// line when it is built. Throws ScenarioError (exit 2) when pfgen rejects the model, and
// std::runtime_error naming the command that failed when the build does.
std::string plugin_for(const std::string& model_path, const std::string& cache,
                       std::ostream& progress);

// Loads the plugin and runs it: its exit status.
int run_plugin(const std::string& plugin, const Options& o, std::ostream& out, std::ostream& err);

// The plugin cache folder: $PFGEN_CACHE, else $XDG_CACHE_HOME/pfgen, else ~/.cache/pfgen.
std::string default_cache();

}  // namespace pfgen::pfsim
