#include "pfgen/app/pipeline.hpp"

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <optional>

#include "pfgen/analysis/along_path.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/app/emission_check.hpp"
#include "pfgen/common/child_process.hpp"
#include "pfgen/control/control.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/mechanics/model_validation.hpp"
#include "pfgen/model/model_loader.hpp"

namespace pfgen {
namespace {

using Clock = std::chrono::steady_clock;

// Fills one StageTimes slot per call with the time since the previous call.
class StageClock {
 public:
  explicit StageClock(const ProgressFn& progress) : progress_(progress) {}
  void stage(const char* name, double& slot) {
    const auto now = Clock::now();
    slot = std::chrono::duration<double>(now - mark_).count();
    mark_ = now;
    if (progress_) progress_(name, std::chrono::duration<double>(now - start_).count());
  }

 private:
  const ProgressFn& progress_;
  Clock::time_point start_ = Clock::now(), mark_ = start_;
};

}  // namespace

Derivation derive_from_file(const std::string& path, const DerivationBudget& budget,
                            StageTimes& times, const ProgressFn& progress) {
  StageClock clock(progress);
  announce_stage("reading the model file");
  Derivation d{load_model(path), {}, {}};
  const GiNaC::matrix kinetic_mass = validate_model(d.model);
  clock.stage("load", times.load);
  announce_stage("deriving the mechanics (M, C, G, B)");
  d.mechanics =
      derive_mechanics(d.model, d.model.form == ModelForm::kLagrangian ? &kinetic_mass : nullptr);
  clock.stage("mechanics", times.mechanics);
  announce_stage("deriving the control quantities (lambda, pi, Lie derivatives)");
  try {
    d.control = derive_control(d.model);
  } catch (const RangeError& e) {
    throw range_input_error(d.model, e);
  }
  clock.stage("control", times.control);
  enforce_size_budget(path, d.mechanics, d.control, budget);
  return d;
}

std::vector<std::string> model_input_files(const std::string& path, const Model& model) {
  std::vector<std::string> files{path};
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (model.robot) files.push_back((folder / model.robot->urdf).string());
  if (model.waypoints && !model.waypoints->csv.empty()) {
    files.push_back((folder / model.waypoints->csv).string());
  }
  return files;
}

GeneratedFiles generate_from_file(const std::string& path, const EmitOptions& options,
                                  StageTimes& times, const ProgressFn& progress,
                                  const DerivationBudget& budget, std::vector<Diagnostic>* warnings,
                                  std::vector<std::string>* inputs) {
  const auto start = Clock::now();
  const Derivation d = derive_from_file(path, budget, times, progress);
  if (inputs) *inputs = model_input_files(path, d.model);
  if (warnings) warnings->insert(warnings->end(), d.model.warnings.begin(), d.model.warnings.end());
  announce_stage("preparing the numeric evaluation");
  std::optional<Evaluator> built;
  try {
    built.emplace(d.model, d.mechanics, d.control);
  } catch (const RangeError& e) {
    throw range_input_error(d.model, e);
  }
  const Evaluator& evaluator = *built;
  if (warnings && !d.model.seed.empty() && d.model.has_curve()) {
    announce_stage("looking for the path from [check].seed");
    if (!find_path_start(d.model, evaluator)) {
      warnings->push_back(Diagnostic{
          d.model.check_pos,
          "inverse kinematics reaches no point of the path from [check].seed: the controller "
          "is written, but the path may be out of reach (pfgen check lists where)"});
    }
  }
  const auto emit_start = Clock::now();
  EmitStats stats;
  EmitOptions with_stats = options;
  with_stats.stats = &stats;
  with_stats.verify = emission_check(d.model, evaluator);
  GeneratedFiles files;
  announce_stage("emitting the controller code");
  try {
    files = emit_controller(d.model, d.mechanics, d.control, with_stats);
  } catch (const RangeError& e) {
    throw range_input_error(d.model, e);  // a coefficient double (or float) cannot hold
  }
  const auto end = Clock::now();
  times.lowering = stats.lowering_seconds;
  times.printing = std::chrono::duration<double>(end - emit_start).count() - stats.lowering_seconds;
  if (progress) progress("emit", std::chrono::duration<double>(end - start).count());
  return files;
}

}  // namespace pfgen
