// Runs one scenario of one model: load the scenario, simulate, stream the CSV and draw the
// PNG plots, print the summary (docs/pfsim.md). The template is instantiated once per model:
// in pfsim for its built-in models, in a plugin for any other model file (plugin.hpp).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "pfgen/runtime/closed_loop.hpp"
#include "scenario_loader.hpp"

namespace pfgen::pfsim {

struct Options {
  std::string scenarios;  // scenario file
  std::string scenario;   // its table name
  std::string out;        // output folder, or empty
  bool json = false;
  long every = 0;  // series.csv keeps every K-th sample; 0: K chosen for kCsvTarget
  // Parametric uncertainty: the plant's parameters are the nominal ones times (1 + change)
  // (the controller keeps the nominal ones); with monte_carlo > 0, that many runs draw each
  // change uniformly from [-change, change] (seeded).
  std::vector<std::pair<std::string, double>> perturb;
  long monte_carlo = 0;
  unsigned seed = 1;
};

// One run of a Monte-Carlo study: the relative changes drawn and the run's summary.
struct MonteCarloRun {
  std::vector<double> changes;
  runtime::Summary summary;
};

// series.csv is decimated to stay under about kCsvTarget bytes unless --every says
// otherwise; a run whose CSV would exceed kCsvBudget is refused before it starts.
inline constexpr double kCsvTarget = 50e6, kCsvBudget = 1e9;

struct SeriesInfo {
  int dof, inputs, outputs, transversal, tangential;
  bool tangential_law;  // the feedback linearizes the motion along the path (m >= p)
  std::vector<std::vector<double>> path;  // points of the curve, for the plots
  std::string model;
};

// Everything that is not a template lives in pfsim (a plugin calls it there).
std::string summary_json(const runtime::Summary& s);
std::string summary_text(const runtime::Summary& s, const std::string& model,
                         const runtime::Scenario& sc);
// The K of --every for `steps` samples (o.every, or the one that keeps series.csv under
// kCsvTarget); throws ScenarioError when the CSV would exceed kCsvBudget.
long sample_interval(const Options& o, const SeriesInfo& info, long steps);
// The output folder `dir` names, when pfsim may replace it (it holds only files `ours`
// accepts); throws ScenarioError (exit 2) with the reason otherwise.
std::filesystem::path checked_output_folder(
    const std::string& dir, const std::function<bool(const std::filesystem::path&)>& ours);
// Replaces the folder o.out, atomically, with series.csv (streamed from the samples that
// `simulate` gives its sink), path.csv and the PNG plots (through gnuplot).
void write_outputs(const std::string& dir, const SeriesInfo& info,
                   const std::function<void(runtime::SampleSink&)>& simulate, std::ostream& err);

// "FILE:LINE:COL: error: the start ...: WHY" at the scenario's start table.
std::string fmt_start_error(const runtime::Scenario& s, const std::string& why);
// The indices of the perturbed parameters among `names`; throws ScenarioError for a name
// that is not one of them.
std::vector<int> parameter_indices(const Options& o, const std::vector<std::string>& names);
// Writes the Monte-Carlo table (monte_carlo.csv and, through gnuplot, monte_carlo.png in
// o.out, or the CSV on `out`) and a summary; the exit status (1 when a run failed).
int report_monte_carlo(const Options& o, const std::vector<MonteCarloRun>& runs, std::ostream& out,
                       std::ostream& err);

template <class M>
int run_model(const Options& o, std::ostream& out, std::ostream& err) {
  ModelShape shape{
      M::kDof,          M::kInputs,
      M::kOutputs,      M::kTangential,
      M::kFeedbackRows, std::vector<double>(M::kInputLimit, M::kInputLimit + M::kInputs)};
  const runtime::Scenario scenario = load_scenario(o.scenarios, o.scenario, shape);
  const typename M::Params params{};
  std::vector<std::string> names;
  for (int i = 0; i < M::kParameters; ++i) names.emplace_back(M::parameter_name(i));
  const std::vector<int> index = parameter_indices(o, names);
  std::vector<double> nominal(names.size() + 1);
  M::params_to_array(params, nominal.data());
  const auto perturbed = [&](const std::vector<double>& changes) {
    std::vector<double> v = nominal;
    for (std::size_t k = 0; k < index.size(); ++k)
      v[static_cast<std::size_t>(index[k])] *= 1.0 + changes[k];
    return M::params_from_array(v.data());
  };
  std::vector<double> changes;
  for (const auto& p : o.perturb) changes.push_back(p.second);
  if (o.monte_carlo > 0) {
    std::mt19937 random(o.seed);
    std::vector<MonteCarloRun> runs;
    for (long r = 0; r < o.monte_carlo; ++r) {
      MonteCarloRun run;
      for (double c : changes)
        run.changes.push_back(std::uniform_real_distribution<double>(-c, c)(random));
      run.summary = runtime::Simulation<M>(scenario, params, perturbed(run.changes)).run();
      runs.push_back(run);
    }
    return report_monte_carlo(o, runs, out, err);
  }
  runtime::Simulation<M> simulation(scenario, params, perturbed(changes));
  typename runtime::Simulation<M>::State start{};
  try {
    start = simulation.initial_state();  // inverse kinematics for start = {theta, ...}
  } catch (const std::exception& e) {
    throw ScenarioError{fmt_start_error(scenario, e.what())};
  }
  runtime::Summary summary;
  if (o.out.empty()) {
    summary = simulation.run_from(start);
  } else {
    SeriesInfo info{M::kDof,
                    M::kInputs,
                    M::kOutputs,
                    M::kTransversal,
                    M::kTangential,
                    M::kTangential > 0 && M::kFeedbackRows == M::kOutputs,
                    {},
                    M::kName};
    double interval[2];
    if (M::path_interval(params, interval)) {
      for (int k = 0; k <= 400; ++k) {
        std::vector<double> y(M::kOutputs);
        M::path_point(params, interval[0] + (interval[1] - interval[0]) * k / 400.0, y.data());
        info.path.push_back(y);
      }
    }
    const long every =
        sample_interval(o, info, static_cast<long>(scenario.duration / scenario.step) + 1);
    write_outputs(
        o.out, info,
        [&](runtime::SampleSink& sink) { summary = simulation.run_from(start, &sink, every); },
        err);
  }
  out << (o.json ? summary_json(summary) : summary_text(summary, M::kName, scenario));
  return summary.ok() ? 0 : 1;
}

using Runner = std::function<int(const Options&, std::ostream&, std::ostream&)>;
struct BuiltinModel {
  Runner run;
  const char* content_hash;  // of the model file its code was generated from
};
// The built-in models (generated by pfgen_add_simulator).
const std::map<std::string, BuiltinModel>& builtin_models();

}  // namespace pfgen::pfsim
