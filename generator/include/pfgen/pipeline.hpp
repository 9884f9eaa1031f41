// The generation pipeline with per-stage wall times: load -> mechanics -> control ->
// emit (IR lowering with CSE, then printing). Used by `pfgen generate` (progress on
// stderr past one second) and by bench/.
#pragma once

#include <functional>
#include <string>

#include "pfgen/emit.hpp"

namespace pfgen {

struct StageTimes {
  double load = 0, mechanics = 0, control = 0, lowering = 0, printing = 0;
  double total() const { return load + mechanics + control + lowering + printing; }
};

// Called after each stage with its name and the time since the start.
using ProgressFn = std::function<void(const std::string& stage, double elapsed)>;

GeneratedFiles generate_from_file(const std::string& path, const EmitOptions& options,
                                  StageTimes& times, const ProgressFn& progress = nullptr);

}  // namespace pfgen
