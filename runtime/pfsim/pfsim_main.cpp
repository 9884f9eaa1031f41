// pfsim MODEL --scenario NAME [--scenarios FILE] [--out DIR] [--json] [--list] [-q]
// (docs/pfsim.md).
#include <toml++/toml.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "runner.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  using namespace pfgen::pfsim;
  CLI::App app{"pfsim: closed-loop path-following simulation of a model built into pfsim"};
  std::string model;
  Options o;
  bool list = false;
  app.add_option("MODEL", model, "Model file (models/NAME.toml) or model name")->required();
  app.add_option("--scenario", o.scenario, "Scenario (a table of the scenario file)");
  app.add_option("--scenarios", o.scenarios,
                 "Scenario file (default: scenarios/NAME.toml next to the model)");
  app.add_option("--out", o.out, "Write series.csv, path.csv and PNG plots into this folder");
  app.add_flag("--json", o.json, "Print the summary as one JSON object");
  app.add_flag("--list", list, "List the scenarios of the model and the built-in models");
  bool quiet = false;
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
  std::string name = model;
  fs::path dir = "models";
  if (model.size() > 5 && model.substr(model.size() - 5) == ".toml") {
    dir = fs::path(model).parent_path();
    name = fs::path(model).stem().string();
    try {
      const toml::table t = toml::parse_file(model);
      if (auto n = t["name"].value<std::string>()) name = *n;
    } catch (const std::exception&) {
      std::cerr << model << ": error: cannot read the model's name\n";
      return 2;
    }
  }
  const auto& models = builtin_models();
  auto it = models.find(name);
  if (it == models.end()) {
    std::cerr << "pfsim: error: model \"" << name << "\" is not built into pfsim; built in:";
    for (const auto& m : models) std::cerr << " " << m.first;
    std::cerr << "\n(add it with the CMake function pfgen_add_simulator)\n";
    return 2;
  }
  if (o.scenarios.empty()) o.scenarios = (dir / "scenarios" / (name + ".toml")).string();
  try {
    if (list || o.scenario.empty()) {
      for (const auto& s : scenario_names(o.scenarios)) std::cout << s << "\n";
      if (!list) {
        std::cerr << "pfsim: error: --scenario is required\n";
        return 2;
      }
      return 0;
    }
    std::ostream discard(nullptr);  // writes to a stream without a buffer are dropped
    return it->second(o, std::cout, quiet ? discard : std::cerr);
  } catch (const ScenarioError& e) {
    std::cerr << e.message;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pfsim: error: " << e.what() << "\n";
    return 2;
  }
}
