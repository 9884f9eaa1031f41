// `pfgen report`: a Markdown account of a model's derivation, with LaTeX math (the model,
// M, C, G, B, f and g, lambda and pi with their Lie derivatives, the decoupling matrix, the
// conditions (3.15)/(3.22)/(3.26) symbolically and along the path) and the singularity map.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pfgen/analysis/check.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/analysis/singularity_map.hpp"
#include "pfgen/common/folder_output.hpp"
#include "pfgen/control/derivation.hpp"

namespace pfgen {

// Expressions larger than this are shown by their size only.
inline constexpr std::size_t kReportMaxNodes = 400;

std::string report_markdown(const Derivation& d, const Evaluator& evaluator,
                            const CheckReport& report, const std::optional<SingularityMap>& map,
                            const std::string& generator_version);

// Writes `files` (name, text) into DIR through a temporary sibling folder, draws the
// singularity map there with gnuplot when its script is among the files, and renames the
// folder into place. An existing DIR is replaced only when it holds nothing but files of
// an earlier report, or with `force` (folder_output.hpp says which DIR can be one). Says
// whether gnuplot drew the map (the report is written all the same) and what
// replace_folder warned about. Throws std::runtime_error on failure.
struct ReportWritten {
  bool drawn = true;
  std::string warning;
};
ReportWritten write_report(const NamedTexts& files, const std::string& dir, bool force);

}  // namespace pfgen
