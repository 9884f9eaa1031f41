// Parametric uncertainty (--perturb, --monte-carlo): the perturbed parameters and the table
// and plot of a Monte-Carlo study.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "pfgen/common/child_process.hpp"
#include "pfgen/common/folder_output.hpp"
#include "pfgen/common/json_writer.hpp"
#include "runner.hpp"

namespace pfgen::pfsim {

std::vector<int> parameter_indices(const Options& o, const std::vector<std::string>& names) {
  std::vector<int> index;
  for (const auto& [name, change] : o.perturb) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw ScenarioError{
          fmt::format("pfsim: error: --perturb: the model has no parameter \"{}\" (it has: {})\n",
                      name, known.empty() ? "none" : known)};
    }
    index.push_back(static_cast<int>(it - names.begin()));
  }
  return index;
}

namespace {

std::string table(const Options& o, const std::vector<MonteCarloRun>& runs) {
  std::string csv = "run";
  for (const auto& p : o.perturb) csv += ",d_" + p.first;
  csv += ",ok,max_abs_lambda,final_tangential_error,max_abs_u\n";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    csv += std::to_string(r + 1);
    for (double c : runs[r].changes) csv += fmt::format(",{:.6g}", c);
    const runtime::Summary& s = runs[r].summary;
    csv += fmt::format(",{},{:.6g},{:.6g},{:.6g}\n", s.ok() ? 1 : 0, s.max_abs_lambda,
                       s.final_tangential_error.value_or(NAN), s.max_abs_u);
  }
  return csv;
}

// max |lambda| and the final tangential error against each perturbed parameter's change.
std::string plot(const Options& o, bool tangential) {
  const int n = static_cast<int>(o.perturb.size());
  const int columns = tangential ? 2 : 1;
  std::string gp = fmt::format(
      "set datafile separator ','\nset terminal pngcairo noenhanced size {},{}\nset output "
      "'monte_carlo.png'\nset grid\nset key off\nset logscale y\nset format y '%.0e'\n"
      "set multiplot layout {},{} title 'Monte Carlo: {} runs of {} (seed {})'\n",
      450 * columns, 300 * n, n, columns, o.monte_carlo, o.scenario, o.seed);
  for (int k = 0; k < n; ++k) {
    const std::string& name = o.perturb[static_cast<std::size_t>(k)].first;
    gp += fmt::format(
        "set xlabel 'relative change of {0}'\nset ylabel 'max |lambda|'\n"
        "plot 'monte_carlo.csv' using {1}:{2} every ::1 with points pt 7 ps 0.6\n",
        name, k + 2, n + 3);
    if (tangential) {
      gp += fmt::format(
          "set ylabel 'final tangential error'\n"
          "plot 'monte_carlo.csv' using {}:{} every ::1 with points pt 7 ps 0.6\n",
          k + 2, n + 4);
    }
  }
  return gp + "unset multiplot\n";
}

}  // namespace

int report_monte_carlo(const Options& o, const std::vector<MonteCarloRun>& runs, std::ostream& out,
                       std::ostream& err) {
  long failed = 0;
  double worst_lambda = 0.0, worst_tangential = 0.0;
  bool tangential = false;
  for (const auto& r : runs) {
    failed += r.summary.ok() ? 0 : 1;
    worst_lambda = std::max(worst_lambda, r.summary.max_abs_lambda);
    if (r.summary.final_tangential_error) {
      tangential = true;
      worst_tangential = std::max(worst_tangential, *r.summary.final_tangential_error);
    }
  }
  const std::string csv = table(o, runs);
  if (!o.out.empty()) {
    const std::filesystem::path target =
        checked_output_folder(o.out, [](const std::filesystem::path& p) {
          const std::string name = p.filename().string();
          std::error_code ec;
          return std::filesystem::is_regular_file(std::filesystem::symlink_status(p, ec)) &&
                 (name == "monte_carlo.csv" || name == "monte_carlo.gp" ||
                  name == "monte_carlo.png");
        });
    const std::string warning = replace_folder(
        target, {{"monte_carlo.csv", csv}, {"monte_carlo.gp", plot(o, tangential)}},
        [&](const std::filesystem::path& temp) {
          if (!o.perturb.empty() && !run_program({"gnuplot", "monte_carlo.gp"}, temp.string()))
            err << "pfsim: warning: gnuplot failed; monte_carlo.csv is written\n";
        });
    if (!warning.empty()) err << "pfsim: warning: " << warning << "\n";
  }
  if (o.json) {
    JsonWriter w;
    w.begin_object();
    w.key("runs").integer(static_cast<long>(runs.size()));
    w.key("failed").integer(failed);
    w.key("seed").integer(o.seed);
    w.key("worst_max_abs_lambda").number(worst_lambda);
    w.key("worst_final_tangential_error");
    if (tangential) {
      w.number(worst_tangential);
    } else {
      w.null();
    }
    w.end_object();
    out << w.str();
  } else {
    if (o.out.empty()) out << csv;
    out << fmt::format("{} runs (seed {}): {} failed, worst max |lambda| {:.3e}", runs.size(),
                       o.seed, failed, worst_lambda);
    if (tangential) out << fmt::format(", worst final tangential error {:.3e}", worst_tangential);
    out << "\n";
  }
  return failed == 0 ? 0 : 1;
}

}  // namespace pfgen::pfsim
