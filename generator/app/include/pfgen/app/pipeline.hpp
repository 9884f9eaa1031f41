// The generation pipeline with per-stage wall times: load -> mechanics -> control ->
// emit (IR lowering with CSE, then printing). Used by `pfgen` (progress on stderr past
// one second) and by bench/.
#pragma once

#include <functional>
#include <string>

#include "pfgen/app/derivation_budget.hpp"
#include "pfgen/control/derivation.hpp"
#include "pfgen/emit/emit.hpp"

namespace pfgen {

struct StageTimes {
  double load = 0, mechanics = 0, control = 0, lowering = 0, printing = 0;
  double total() const { return load + mechanics + control + lowering + printing; }
};

// Called after each stage with its name and the time since the start.
using ProgressFn = std::function<void(const std::string& stage, double elapsed)>;

// Loads a model file and derives its mechanics and control quantities; throws InputError
// when the file is bad or the derived expressions exceed budget.size. (Time and memory are
// the caller's to limit: see child_process.hpp.)
Derivation derive_from_file(const std::string& path, const DerivationBudget& budget,
                            StageTimes& times, const ProgressFn& progress = nullptr);

// `warnings` (when given) receives what the user should hear before flashing the code: the
// model's own (Model::warnings) and a path no point of which check's inverse kinematics
// reaches from [check].seed.
GeneratedFiles generate_from_file(const std::string& path, const EmitOptions& options,
                                  StageTimes& times, const ProgressFn& progress = nullptr,
                                  const DerivationBudget& budget = {},
                                  std::vector<Diagnostic>* warnings = nullptr,
                                  std::vector<std::string>* inputs = nullptr);

// The files a model was read from: the model file, its [robot].urdf and its [path].waypoints
// CSV (paths as the model's folder resolves them).
std::vector<std::string> model_input_files(const std::string& path, const Model& model);

}  // namespace pfgen
