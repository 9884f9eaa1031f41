// pfsim MODEL --scenario NAME [--scenarios FILE] [--out DIR] [--json] [--list] [--every K]
// [--cache DIR] [-q] (docs/pfsim.md).
#include <toml++/toml.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "plugin.hpp"
#include "runner.hpp"

namespace {

// Where the scenarios of a built-in model named on the command line are: models/ of the
// current folder, else the installed package's share/pfgen/models/, else the source tree's.
std::filesystem::path builtin_models_folder(const std::string& name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::canonical("/proc/self/exe", ec);
  for (const fs::path& dir :
       {fs::path("models"), self.parent_path().parent_path() / "share" / "pfgen" / "models",
        fs::path(PFSIM_SOURCE_MODELS)}) {
    if (fs::exists(dir / "scenarios" / (name + ".toml"))) return dir;
  }
  return "models";
}

// --perturb NAME=F,NAME=F: F finite, > -1 (a parameter keeps its sign), in [0, 1) for a
// Monte-Carlo study (the range of the draws).
bool parse_perturbation(const std::string& text, pfgen::pfsim::Options& o) {
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    const std::size_t eq = item.find('=');
    double value = NAN;
    std::size_t used = 0;
    try {
      if (eq != std::string::npos) value = std::stod(item.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    const bool ok = eq != std::string::npos && eq > 0 && used > 0 && used == item.size() - eq - 1 &&
                    std::isfinite(value) && value > -1.0 &&
                    (o.monte_carlo == 0 || (value >= 0.0 && value < 1.0));
    if (!ok) {
      std::cerr << "pfsim: error: --perturb: \"" << item << "\" is not NAME=FRACTION with the "
                << "fraction " << (o.monte_carlo ? "in [0, 1) for --monte-carlo" : "> -1")
                << " (m2=0.1 makes the plant's m2 10% larger)\n";
      return false;
    }
    o.perturb.emplace_back(item.substr(0, eq), value);
  }
  if (o.monte_carlo > 0 && o.perturb.empty()) {
    std::cerr << "pfsim: error: --monte-carlo needs --perturb NAME=FRACTION,...\n";
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  using namespace pfgen::pfsim;
  CLI::App app{"pfsim: closed-loop path-following simulation of any model file"};
  std::string model;
  Options o;
  bool list = false;
  app.add_option("MODEL", model,
                 "Model file (any; built once into a cached plugin) or the name "
                 "of a built-in model")
      ->required();
  app.add_option("--scenario", o.scenario, "Scenario (a table of the scenario file)");
  app.add_option("--scenarios", o.scenarios,
                 "Scenario file (default: scenarios/NAME.toml next to the model)");
  app.add_option(
      "--out", o.out,
      "Write series.csv, path.csv, PNG plots and animation.gif into this folder (replaced whole)");
  app.add_flag("--json", o.json, "Print the summary as one JSON object");
  app.add_flag("--list", list, "List the scenarios of the model's scenario file");
  bool quiet = false;
  std::string cache = default_cache();
  app.add_option("--every", o.every,
                 "Keep every K-th sample in series.csv (default: the K that keeps it under 50 MB)")
      ->check(CLI::Range(1L, 1000000000L));
  std::string perturb;
  app.add_option("--perturb", perturb,
                 "Plant parameters changed by a fraction, the controller's kept: m2=0.1,l1=-0.02");
  app.add_option("--monte-carlo", o.monte_carlo,
                 "N runs, each with changes drawn from [-f, f] for every --perturb NAME=f")
      ->check(CLI::Range(1L, 1000000L));
  app.add_option("--seed", o.seed, "Seed of the Monte-Carlo draws (default 1)");
  app.add_option("--cache", cache,
                 "Folder of the plugins built for model files (default: $PFGEN_CACHE, else "
                 "$XDG_CACHE_HOME/pfgen, else ~/.cache/pfgen)");
  app.add_flag("-q,--quiet", quiet, "No warnings on stderr (errors still are)");
  app.set_version_flag("--version", std::string("pfsim ") + PFGEN_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::CallForVersion&) {
    std::cout << app.version() << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "pfsim: error: " << e.what() << "\n";
    return 2;
  }
  if (!parse_perturbation(perturb, o)) return 2;
  if (app.count("--out") > 0 && o.out.empty()) {
    std::cerr << "pfsim: error: --out needs a folder\n";
    return 2;
  }
  // A model file: its built-in code when that was generated from the same bytes, else a
  // plugin built from the file (plugin.hpp). A model name: the built-in model.
  const auto& models = builtin_models();
  std::string name = model, plugin_model;
  fs::path dir;
  const bool is_file =
      (model.size() > 5 && model.substr(model.size() - 5) == ".toml") || fs::is_regular_file(model);
  const BuiltinModel* builtin = nullptr;
  try {
    if (is_file) {
      const std::string hash = model_file_hash(model);  // throws when it cannot be read
      name = model_file_name(model);
      dir = fs::path(model).parent_path();
      auto it = models.find(name);
      if (it != models.end() && hash == it->second.content_hash) {
        builtin = &it->second;
      } else {
        plugin_model = model;
      }
    } else {
      auto it = models.find(name);
      if (it == models.end()) {
        std::cerr << "pfsim: error: \"" << name << "\" is neither a model file nor a model built "
                  << "into pfsim; built in:";
        for (const auto& m : models) std::cerr << " " << m.first;
        std::cerr << "\n";
        return 2;
      }
      builtin = &it->second;
      dir = builtin_models_folder(name);
    }
  } catch (const ScenarioError& e) {
    std::cerr << e.message;
    return 2;
  }
  if (o.scenarios.empty()) o.scenarios = (dir / "scenarios" / (name + ".toml")).string();
  std::ostream discard(nullptr);  // writes to a stream without a buffer are dropped
  std::ostream& warnings = quiet ? discard : std::cerr;
  if (o.every > 0 && o.out.empty())
    warnings << "pfsim: warning: --every has no use without --out (no series.csv is written)\n";
  try {
    if (list || o.scenario.empty()) {
      for (const auto& s : scenario_names(o.scenarios)) std::cout << s << "\n";
      if (!list) {
        std::cerr << "pfsim: error: --scenario is required\n";
        return 2;
      }
      return 0;
    }
    if (builtin != nullptr) return builtin->run(o, std::cout, warnings);
    return run_plugin(plugin_for(plugin_model, cache, warnings), o, std::cout, warnings);
  } catch (const ScenarioError& e) {
    std::cerr << e.message;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pfsim: error: " << e.what() << "\n";
    return 2;
  }
}
