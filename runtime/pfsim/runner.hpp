// Runs one scenario of one model: load the scenario, simulate, stream the CSV and draw the
// PNG plots, print the summary (docs/pfsim.md). The template is instantiated once per model:
// in pfsim for its built-in models, in a plugin for any other model file (plugin.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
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
  int dof = 0, inputs = 0, outputs = 0, transversal = 0, tangential = 0;
  int set_dimension = 1;  // c (docs/sets.md): series.csv has c reference columns
  // Per parameter of a set: its period when closed (pi jumps by it at the seam; 0: open)
  // and the middle of the window pi.png shows it in (the field's centre, else the start's
  // parameter, else the box's middle).
  std::vector<double> period, window;
  bool tangential_law = false;  // the feedback linearizes the motion along the path (m >= p)
  // Per component of pi: the reference is eta2's (else eta1's).
  std::vector<bool> speed_reference = {true};
  bool has_curve = false;  // series.csv has the distance to the path
  // Points of the curve, for the plots; on a set, its grid lines, each ended by two empty
  // points (blank lines of path.csv).
  std::vector<std::vector<double>> path;
  std::string model;
  // Labels: the model's names and units (emitted from its [coordinates], [inputs], [units]).
  std::vector<std::string> coordinate_names, input_names, coordinate_units, input_units;
  std::string output_unit, projection_unit, constraint_unit;
};

// The distance of y to the curve sigma(theta): the nearest of `samples` points, refined by
// golden-section search between its neighbours (the curve is smooth there). On a set of
// dimension c > 1: the nearest point of a grid over the parameters' box, refined by
// Gauss-Newton steps on |sigma(theta) - y|^2 kept inside the box (wrapped across a closed
// parameter's seam).
template <class M>
class PathDistance {
 public:
  static constexpr int kC = M::kSetDimension;
  PathDistance(const typename M::Params& p, int samples = 400) : p_(p), samples_(samples) {
    valid_ = M::path_interval(p_, interval_);
  }
  double operator()(const double* y) const {
    if (!valid_) return NAN;
    if constexpr (kC > 1) {
      return set_distance(y);
    } else {
      return path_distance(y);
    }
  }

 private:
  double path_distance(const double* y) const {
    const double h = (interval_[1] - interval_[0]) / samples_;
    int best = 0;
    double best_d = INFINITY;
    for (int k = 0; k <= samples_; ++k) {
      const double d = squared(interval_[0] + h * k, y);
      if (d < best_d) {
        best_d = d;
        best = k;
      }
    }
    double a = interval_[0] + h * std::max(best - 1, 0);
    double b = interval_[0] + h * std::min(best + 1, samples_);
    const double ratio = 0.6180339887498949;
    for (int it = 0; it < 60 && b - a > 1e-15 * (1 + std::abs(a)); ++it) {
      const double c = b - ratio * (b - a), d = a + ratio * (b - a);
      if (squared(c, y) < squared(d, y)) {
        b = d;
      } else {
        a = c;
      }
    }
    return std::sqrt(std::min(best_d, squared(0.5 * (a + b), y)));
  }

  double squared(double theta, const double* y) const { return squared_at(&theta, y); }
  double squared_at(const double* theta, const double* y) const {
    double point[M::kOutputs];
    if (!M::path_point(p_, theta, point)) return INFINITY;
    double d = 0.0;
    for (int i = 0; i < M::kOutputs; ++i) d += (point[i] - y[i]) * (point[i] - y[i]);
    return d;
  }

  double set_distance(const double* y) const {
    // About 600 grid points whatever c, at least 4 per parameter.
    const int n = std::max(4, static_cast<int>(std::pow(600.0, 1.0 / kC)));
    std::array<double, kC> theta{}, best{};
    double best_d = INFINITY;
    long total = 1;
    for (int k = 0; k < kC; ++k) total *= n;
    for (long index = 0; index < total; ++index) {
      long rest = index;
      for (int k = 0; k < kC; ++k) {
        const double a = interval_[2 * k], b = interval_[2 * k + 1];
        // A closed parameter's end is its begin: n points over [a, b).
        const double spacing = (b - a) / (M::set_closed(k) ? n : n - 1);
        theta[static_cast<std::size_t>(k)] = a + spacing * static_cast<double>(rest % n);
        rest /= n;
      }
      const double d = squared_at(theta.data(), y);
      if (d < best_d) {
        best_d = d;
        best = theta;
      }
    }
    for (int it = 0; it < 20 && std::isfinite(best_d); ++it) {
      double point[M::kOutputs], jacobian[M::kOutputs * kC];
      if (!M::path_point(p_, best.data(), point) || !M::path_tangent(p_, best.data(), jacobian))
        break;
      const Eigen::MatrixXd j = runtime::row_major(jacobian, M::kOutputs, kC);
      Eigen::VectorXd r(M::kOutputs);
      for (int i = 0; i < M::kOutputs; ++i) r[i] = y[i] - point[i];
      const Eigen::VectorXd step = runtime::least_squares(j, r);
      std::array<double, kC> next = best;
      for (int k = 0; k < kC; ++k) {
        const double a = interval_[2 * k], b = interval_[2 * k + 1];
        double& t = next[static_cast<std::size_t>(k)];
        t = best[static_cast<std::size_t>(k)] + step[k];
        // Inside the box; across a closed parameter's seam, on to its other side.
        t = M::set_closed(k) ? a + (t - a) - (b - a) * std::floor((t - a) / (b - a))
                             : std::clamp(t, a, b);
      }
      const double d = squared_at(next.data(), y);
      if (!(d < best_d)) break;
      best_d = d;
      best = next;
    }
    return std::sqrt(best_d);
  }

  typename M::Params p_;
  int samples_;
  double interval_[2 * kC] = {};
  bool valid_ = false;
};

// Fills in each sample's distance to the path and hands it on.
template <class M>
class DistanceSink : public runtime::SampleSink {
 public:
  DistanceSink(const typename M::Params& p, runtime::SampleSink& next)
      : distance_(p), next_(next) {}
  void add(const runtime::Sample& sample) override {
    runtime::Sample s = sample;
    s.distance = distance_(s.y.data());
    next_.add(s);
  }

 private:
  PathDistance<M> distance_;
  runtime::SampleSink& next_;
};

template <class M>
SeriesInfo series_info(const typename M::Params& params, const runtime::Scenario& scenario) {
  SeriesInfo info;
  info.dof = M::kDof;
  info.inputs = M::kInputs;
  info.outputs = M::kOutputs;
  info.transversal = M::kTransversal;
  info.tangential = M::kTangential;
  info.set_dimension = M::kSetDimension;
  info.tangential_law = M::kTangential > 0 && M::kFeedbackRows == M::kOutputs;
  info.speed_reference.assign(static_cast<std::size_t>(M::kSetDimension), true);
  for (std::size_t k = 0; k < scenario.tangential.size() && k < info.speed_reference.size(); ++k) {
    info.speed_reference[k] =
        scenario.field.active() || scenario.tangential[k].mode == runtime::TangentialMode::kSpeed;
  }
  info.model = M::kName;
  info.coordinate_names.assign(M::kCoordinateNames, M::kCoordinateNames + M::kDof);
  info.coordinate_units.assign(M::kCoordinateUnits, M::kCoordinateUnits + M::kDof);
  info.input_names.assign(M::kInputNames, M::kInputNames + M::kInputs);
  info.input_units.assign(M::kInputUnits, M::kInputUnits + M::kInputs);
  info.output_unit = M::kOutputUnit;
  info.projection_unit = M::kProjectionUnit;
  info.constraint_unit = M::kConstraintUnit;
  double interval[2 * M::kSetDimension];
  const bool box = M::path_interval(params, interval);
  for (int k = 0; k < M::kSetDimension && M::kSetDimension > 1 && box; ++k) {
    const auto i = static_cast<std::size_t>(k);
    info.period.push_back(M::set_closed(k) ? interval[2 * k + 1] - interval[2 * k] : 0.0);
    info.window.push_back(k < 2 && scenario.field.active() ? scenario.field.centre[k]
                          : i < scenario.start_parameters.size()
                              ? scenario.start_parameters[i]
                              : 0.5 * (interval[2 * k] + interval[2 * k + 1]));
  }
  if (box) {
    info.has_curve = true;
    if constexpr (M::kSetDimension == 1) {
      for (int k = 0; k <= 400; ++k) {
        std::vector<double> y(M::kOutputs);
        const double theta = interval[0] + (interval[1] - interval[0]) * k / 400.0;
        M::path_point(params, &theta, y.data());
        info.path.push_back(y);
      }
    } else {
      // 13 lines along each of the first two parameters (the others at their middle).
      double theta[M::kSetDimension];
      for (int k = 0; k < M::kSetDimension; ++k)
        theta[k] = 0.5 * (interval[2 * k] + interval[2 * k + 1]);
      for (int along = 0; along < 2; ++along) {
        const int across = 1 - along;
        for (int line = 0; line <= 12; ++line) {
          theta[across] = interval[2 * across] +
                          (interval[2 * across + 1] - interval[2 * across]) * line / 12.0;
          for (int k = 0; k <= 120; ++k) {
            theta[along] =
                interval[2 * along] + (interval[2 * along + 1] - interval[2 * along]) * k / 120.0;
            std::vector<double> y(M::kOutputs);
            if (M::path_point(params, theta, y.data())) info.path.push_back(y);
          }
          // Two blank lines: a new data block (splot would join scans separated by one).
          info.path.emplace_back();
          info.path.emplace_back();
        }
        theta[across] = 0.5 * (interval[2 * across] + interval[2 * across + 1]);
      }
    }
  }
  return info;
}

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
// `simulate` gets the sink of series.csv and the folder being written (for more files, such
// as the animation's).
using Simulate = std::function<void(runtime::SampleSink&, const std::filesystem::path&)>;
void write_outputs(const std::string& dir, const SeriesInfo& info, const Simulate& simulate,
                   std::ostream& err);

// The mechanism's frames for animation.gif (the model's sketch, every `interval` seconds of
// the run): sketch.csv holds one gnuplot data set per frame, its polylines separated by a
// blank line; animation.gp draws them over the path with fixed axes.
void write_animation_script(const std::filesystem::path& folder, const SeriesInfo& info, int frames,
                            int dimension, const std::vector<double>& box);

template <class M>
class SketchSink : public runtime::SampleSink {
 public:
  SketchSink(const typename M::Params& p, const std::filesystem::path& folder,
             const SeriesInfo& info, double interval, runtime::SampleSink& next)
      : p_(p), folder_(folder), info_(info), interval_(interval), next_(next) {
    if (M::kSketchPoints > 0) csv_.open(folder / "sketch.csv", std::ios::binary);
  }
  void add(const runtime::Sample& s) override {
    next_.add(s);
    if (M::kSketchPoints == 0 || s.t + 1e-12 < next_time_) return;
    next_time_ = s.t + interval_;
    double points[M::kSketchPoints * M::kSketchDimension > 0
                      ? M::kSketchPoints * M::kSketchDimension
                      : 1];
    M::sketch(p_, s.q.data(), points);
    for (int k = 0; k < M::kSketchLineEntries; ++k) {
      const int i = M::kSketchLines[k];
      if (i < 0) {
        csv_ << "\n";
        continue;
      }
      for (int d = 0; d < M::kSketchDimension; ++d) {
        const double v = points[i * M::kSketchDimension + d];
        box_[static_cast<std::size_t>(2 * d)] = std::min(box_[static_cast<std::size_t>(2 * d)], v);
        box_[static_cast<std::size_t>(2 * d + 1)] =
            std::max(box_[static_cast<std::size_t>(2 * d + 1)], v);
        csv_ << (d ? "," : "") << v;
      }
      csv_ << "\n";
    }
    csv_ << "\n";  // with the polyline's blank line: a new data set
    ++frames_;
  }
  // Writes animation.gp once the run is over.
  void finish() {
    if (M::kSketchPoints == 0 || frames_ == 0) return;
    csv_.close();
    write_animation_script(folder_, info_, frames_, M::kSketchDimension, box_);
  }

 private:
  typename M::Params p_;
  std::filesystem::path folder_;
  const SeriesInfo& info_;
  double interval_, next_time_ = 0.0;
  runtime::SampleSink& next_;
  std::ofstream csv_;
  int frames_ = 0;
  std::vector<double> box_ = {INFINITY, -INFINITY, INFINITY, -INFINITY, INFINITY, -INFINITY};
};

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
  ModelShape shape{M::kDof,
                   M::kInputs,
                   M::kOutputs,
                   M::kTangential,
                   M::kFeedbackRows,
                   M::kSetDimension,
                   std::vector<double>(M::kInputLimit, M::kInputLimit + M::kInputs)};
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
    const SeriesInfo info = series_info<M>(params, scenario);
    const long every =
        sample_interval(o, info, static_cast<long>(scenario.duration / scenario.step) + 1);
    write_outputs(
        o.out, info,
        [&](runtime::SampleSink& sink, const std::filesystem::path& folder) {
          // A frame every max(0.04 s, duration / 120): about 120, 25 per second for short runs.
          SketchSink<M> sketch(params, folder, info, std::max(0.04, scenario.duration / 120.0),
                               sink);
          DistanceSink<M> with_distance(params, sketch);
          summary = simulation.run_from(start, &with_distance, every);
          sketch.finish();
        },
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
