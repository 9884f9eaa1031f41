#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pfgen/common/child_process.hpp"
#include "pfgen/common/folder_output.hpp"
#include "pfgen/common/json_writer.hpp"
#include "runner.hpp"

namespace pfgen::pfsim {

namespace {

// Columns of series.csv: t, q, dq, u, xi, eta, y, [reference,] observer_error, status.
int csv_columns(const SeriesInfo& info) {
  return 1 + 2 * info.dof + info.inputs + info.transversal + info.tangential + info.outputs +
         (info.tangential_law ? 1 : 0) + 2;
}
constexpr double kBytesPerValue = 20.0;  // ",%.12g" of a typical value

// Streams the samples into series.csv as they come.
class CsvSink : public runtime::SampleSink {
 public:
  CsvSink(const std::filesystem::path& file, const SeriesInfo& info)
      : csv_(file, std::ios::binary), info_(info) {
    csv_ << "t";
    const auto names = [&](const char* name, int n) {
      for (int i = 0; i < n; ++i) csv_ << ',' << name << i + 1;
    };
    names("q", info.dof);
    names("dq", info.dof);
    names("u", info.inputs);
    names("xi", info.transversal);
    names("eta", info.tangential);
    names("y", info.outputs);
    csv_ << (info.tangential_law ? ",reference" : "") << ",observer_error,status\n";
  }
  void add(const runtime::Sample& s) override {
    csv_ << fmt::format("{:.12g}", s.t);
    for (const auto* v : {&s.q, &s.dq, &s.u, &s.xi, &s.eta, &s.y}) {
      for (double x : *v) csv_ << fmt::format(",{:.12g}", x);
    }
    if (info_.tangential_law) csv_ << fmt::format(",{:.12g}", s.reference);
    csv_ << fmt::format(",{:.6g},{}\n", s.observer_error, s.status);
  }
  void close() {
    csv_.close();
    if (!csv_) throw std::runtime_error("cannot write series.csv");
  }

 private:
  std::ofstream csv_;
  const SeriesInfo& info_;
};

// The gnuplot script that draws the PNG plots from series.csv and path.csv.
std::string plot_script(const SeriesInfo& info) {
  // Column numbers in series.csv (1-based for gnuplot).
  const int c_u = 2 + 2 * info.dof, c_xi = c_u + info.inputs, c_eta = c_xi + info.transversal,
            c_y = c_eta + info.tangential, c_ref = c_y + info.outputs;
  std::string gp =
      "set datafile separator ','\nset terminal pngcairo size 900,600\nset grid\nset key outside\n";
  gp += "set output 'trajectory.png'\nset title 'Output trajectory and the path'\n";
  if (info.outputs == 2) {
    gp += "set size ratio -1\nset xlabel 'y1'\nset ylabel 'y2'\n";
    gp += fmt::format(
        "plot 'path.csv' using 1:2 with lines lw 2 lc rgb '#999999' title 'path', "
        "'series.csv' using {}:{} every ::1 with lines lc rgb '#1f77b4' title 'y(t)'\n",
        c_y, c_y + 1);
    gp += "set size noratio\n";
  } else {
    gp +=
        "set xlabel 'y1'\nset ylabel 'y2'\nset zlabel 'y3'\nset view 65, 35\nset ticslevel 0\nset "
        "xtics 0.005\n";
    gp += fmt::format(
        "splot 'path.csv' using 1:2:3 with lines lw 2 lc rgb '#999999' title 'path', "
        "'series.csv' using {}:{}:{} every ::1 with lines lc rgb '#1f77b4' title 'y(t)'\n",
        c_y, c_y + 1, c_y + 2);
  }
  gp += "set xlabel 't [s]'\nunset zlabel\n";
  gp += "set output 'xi.png'\nset title 'Transversal coordinates xi'\nset ylabel 'xi'\nplot ";
  for (int i = 0; i < info.transversal; ++i) {
    gp += fmt::format("{}'series.csv' using 1:{} every ::1 with lines title 'xi{}'", i ? ", " : "",
                      c_xi + i, i + 1);
  }
  gp += "\n";
  if (info.tangential_law) {
    gp +=
        "set output 'eta.png'\nset title 'Tangential coordinates eta and the reference'\nset "
        "ylabel 'eta'\n";
    gp += fmt::format(
        "plot 'series.csv' using 1:{} every ::1 with lines title 'eta1 (position)', "
        "'series.csv' using 1:{} every ::1 with lines title 'eta2 (speed)', "
        "'series.csv' using 1:{} every ::1 with lines dt 2 title 'reference'\n",
        c_eta, c_eta + 1, c_ref);
  }
  gp += "set output 'u.png'\nset title 'Inputs u'\nset ylabel 'u'\nplot ";
  for (int i = 0; i < info.inputs; ++i) {
    gp += fmt::format("{}'series.csv' using 1:{} every ::1 with lines title 'u{}'", i ? ", " : "",
                      c_u + i, i + 1);
  }
  gp += "\n";
  return gp;
}

bool ours(const std::filesystem::path& entry) {
  // Regular files only: a folder of the user's named figs.png is not pfsim's to delete.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(entry, ec))) return false;
  const std::string name = entry.filename().string();
  const std::string ext = entry.extension().string();
  return name == "series.csv" || name == "path.csv" || name == "plots.gp" ||
         name == "gnuplot.log" || ext == ".png" || ext == ".gif";
}

}  // namespace

std::string summary_json(const runtime::Summary& s) {
  JsonWriter w;
  w.begin_object();
  w.key("ok").boolean(s.ok());
  w.key("failure");
  if (s.failure) {
    w.begin_object();
    w.key("time").number(s.failure->time);
    w.key("reason").string(s.failure->reason);
    w.end_object();
  } else {
    w.null();
  }
  w.key("steps").integer(s.steps);
  w.key("finite").boolean(s.finite);
  w.key("max_abs_lambda").number(s.max_abs_lambda);
  w.key("max_abs_lambda_disturbed");
  if (s.max_abs_lambda_disturbed) {
    w.number(*s.max_abs_lambda_disturbed);
  } else {
    w.null();
  }
  w.key("final_tangential_error");
  if (s.final_tangential_error) {
    w.number(*s.final_tangential_error);
  } else {
    w.null();
  }
  w.key("max_abs_u").number(s.max_abs_u);
  w.key("max_abs_dq").number(s.max_abs_dq);
  w.key("wall_seconds").number(s.wall_seconds);
  w.key("fallback_steps").integer(s.fallback_steps);
  w.key("saturated_steps").integer(s.saturated_steps);
  w.end_object();
  return w.str();
}

std::string summary_text(const runtime::Summary& s, const std::string& model,
                         const runtime::Scenario& sc) {
  std::string t = fmt::format("{} / {}: {}\n", model, sc.name, sc.description);
  if (s.failure)
    t += fmt::format("  FAILED at t = {:.6g} s: {}\n", s.failure->time, s.failure->reason);
  t += fmt::format("  {} steps of {} s ({}), {:.3f} s wall time, all values finite: {}\n", s.steps,
                   sc.step, sc.integrator == runtime::Integrator::kRk4 ? "RK4" : "Dormand-Prince 5",
                   s.wall_seconds, s.finite ? "yes" : "NO");
  t += fmt::format("  max |lambda| after {} s: {:.3e}\n", sc.settle, s.max_abs_lambda);
  if (s.max_abs_lambda_disturbed)
    t += fmt::format("  max |lambda| while disturbed: {:.3e}\n", *s.max_abs_lambda_disturbed);
  if (s.final_tangential_error)
    t += fmt::format("  final tangential error: {:.3e}\n", *s.final_tangential_error);
  t += fmt::format("  max |u|: {:.4g}, max |dq|: {:.4g}\n", s.max_abs_u, s.max_abs_dq);
  if (s.fallback_steps)
    t += fmt::format("  transversal-only fallback used at {} samples\n", s.fallback_steps);
  if (s.saturated_steps)
    t += fmt::format("  an input saturated at {} samples\n", s.saturated_steps);
  return t;
}

std::string fmt_start_error(const runtime::Scenario& s, const std::string& why) {
  return fmt::format("{}: error: [{}].start: {}\n",
                     s.start_source.empty() ? "pfsim" : s.start_source, s.name, why);
}

long sample_interval(const Options& o, const SeriesInfo& info, long steps) {
  const double row = kBytesPerValue * csv_columns(info);
  const long every =
      o.every > 0
          ? o.every
          : std::max(1L,
                     static_cast<long>(std::ceil(row * static_cast<double>(steps) / kCsvTarget)));
  const double bytes = row * std::ceil(static_cast<double>(steps) / static_cast<double>(every));
  if (bytes > kCsvBudget) {
    throw ScenarioError{fmt::format(
        "pfsim: error: series.csv would hold about {:.0f} MB ({} samples, every {}), beyond the "
        "budget of {:.0f} MB: use --every {} or more\n",
        bytes / 1e6, steps, every, kCsvBudget / 1e6,
        static_cast<long>(std::ceil(row * static_cast<double>(steps) / kCsvBudget)))};
  }
  return every;
}

std::filesystem::path checked_output_folder(
    const std::string& dir, const std::function<bool(const std::filesystem::path&)>& ours) {
  try {
    const std::filesystem::path target = output_folder(dir);
    refuse_foreign_files(target, false, ours, "pfsim replaces only its own output files");
    return target;
  } catch (const std::runtime_error& e) {
    // folder_output's messages end with advice for pfgen's --force, which pfsim does not have.
    std::string why = e.what();
    for (const char* hint :
         {" (use --force to replace the folder)", " (--force replaces only folders)"}) {
      const std::size_t at = why.find(hint);
      if (at != std::string::npos) why.erase(at, std::string(hint).size());
    }
    throw ScenarioError{fmt::format("pfsim: error: --out {}: {}\n", dir, why)};
  }
}

void write_outputs(const std::string& dir, const SeriesInfo& info,
                   const std::function<void(runtime::SampleSink&)>& simulate, std::ostream& err) {
  namespace fs = std::filesystem;
  const fs::path target = checked_output_folder(dir, ours);
  std::string path_csv;
  for (const auto& p : info.path) {
    for (std::size_t i = 0; i < p.size(); ++i)
      path_csv += (i ? "," : "") + fmt::format("{:.12g}", p[i]);
    path_csv += "\n";
  }
  const std::string gp = plot_script(info);
  const std::string warning =
      replace_folder(target, {{"path.csv", path_csv}, {"plots.gp", gp}}, [&](const fs::path& temp) {
        CsvSink sink(temp / "series.csv", info);
        simulate(sink);
        sink.close();
        if (!run_program({"gnuplot", "plots.gp"}, temp.string())) {
          err << "pfsim: warning: gnuplot failed (run `gnuplot plots.gp` in " << target.string()
              << " to see why); the CSV files are written\n";
        }
      });
  if (!warning.empty()) err << "pfsim: warning: " << warning << "\n";
}

}  // namespace pfgen::pfsim
