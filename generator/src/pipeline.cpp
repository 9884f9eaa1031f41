#include "pfgen/pipeline.hpp"

#include <chrono>

#include "pfgen/control.hpp"
#include "pfgen/mechanics.hpp"
#include "pfgen/model_loader.hpp"

namespace pfgen {

GeneratedFiles generate_from_file(const std::string& path, const EmitOptions& options,
                                  StageTimes& times, const ProgressFn& progress) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto mark = Clock::now();
  auto stage = [&](const char* name, double& slot) {
    const auto now = Clock::now();
    slot = std::chrono::duration<double>(now - mark).count();
    mark = now;
    if (progress) progress(name, std::chrono::duration<double>(now - start).count());
  };
  const Model model = load_model(path);
  stage("load", times.load);
  const Mechanics mechanics = derive_mechanics(model);
  stage("mechanics", times.mechanics);
  const ControlQuantities control = derive_control(model);
  stage("control", times.control);
  EmitStats stats;
  EmitOptions with_stats = options;
  with_stats.stats = &stats;
  GeneratedFiles files = emit_controller(model, mechanics, control, with_stats);
  times.lowering = stats.lowering_seconds;
  times.printing =
      std::chrono::duration<double>(Clock::now() - mark).count() - stats.lowering_seconds;
  mark = Clock::now();
  if (progress) progress("emit", std::chrono::duration<double>(mark - start).count());
  return files;
}

}  // namespace pfgen
