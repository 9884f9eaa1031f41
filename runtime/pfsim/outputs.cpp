#include <fmt/format.h>

#include <algorithm>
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

// Columns of series.csv: t, q, dq, u, xi, eta, y, [reference (one per component of pi),]
// observer_error, status.
int reference_columns(const SeriesInfo& info) {
  return info.tangential_law ? info.set_dimension : 0;
}
int csv_columns(const SeriesInfo& info) {
  return 1 + 2 * info.dof + info.inputs + info.transversal + info.tangential + info.outputs +
         reference_columns(info) + 2;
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
    if (info.set_dimension == 1) {
      csv_ << (info.tangential_law ? ",reference" : "");
    } else {
      names("reference", reference_columns(info));
    }
    csv_ << ",observer_error,status" << (info.has_curve ? ",distance\n" : "\n");
  }
  void add(const runtime::Sample& s) override {
    csv_ << fmt::format("{:.12g}", s.t);
    for (const auto* v : {&s.q, &s.dq, &s.u, &s.xi, &s.eta, &s.y}) {
      for (double x : *v) csv_ << fmt::format(",{:.12g}", x);
    }
    for (int k = 0; k < reference_columns(info_); ++k) {
      csv_ << fmt::format(",{:.12g}", k < static_cast<int>(s.reference.size())
                                          ? s.reference[static_cast<std::size_t>(k)]
                                          : 0.0);
    }
    csv_ << fmt::format(",{:.6g},{}", s.observer_error, s.status);
    csv_ << (info_.has_curve ? fmt::format(",{:.6g}\n", s.distance) : std::string("\n"));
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
// "name [unit]", or the name alone without a unit.
std::string label(const std::string& name, const std::string& unit) {
  return unit.empty() ? name : name + " [" + unit + "]";
}

// One plot of several columns of series.csv over time.
std::string time_plot(const std::string& file, const std::string& title, const std::string& ylabel,
                      const std::vector<std::pair<int, std::string>>& columns) {
  std::string gp =
      fmt::format("set output '{}'\nset title '{}'\nset ylabel '{}'\nplot ", file, title, ylabel);
  for (std::size_t i = 0; i < columns.size(); ++i) {
    gp += fmt::format("{}'series.csv' using 1:{} every ::1 with lines lw 1.5 title '{}'",
                      i ? ", " : "", columns[i].first, columns[i].second);
  }
  return gp + "\n";
}

// eta's plots, one per component of pi (eta.png on a path, eta1.png ... on a set), and on a
// set pi2 against pi1; c_eta and c_ref are the columns of eta1 and of the first reference.
std::string tangential_plots(const SeriesInfo& info, int c_eta, int c_ref) {
  const std::string on = info.set_dimension == 1 ? "path" : "set";
  std::string gp;
  const std::string speed_unit = info.projection_unit.empty() ? "" : info.projection_unit + "/s";
  // One figure per component of pi: eta.png on a path, eta1.png, eta2.png ... on a set.
  for (int k = 0; k < info.set_dimension; ++k) {
    const bool one = info.set_dimension == 1;
    const std::string n = one ? "" : std::to_string(k + 1);
    const int c_pi = c_eta + 2 * k, c_r = c_ref + k;
    const bool speed = k < static_cast<int>(info.speed_reference.size()) &&
                       info.speed_reference[static_cast<std::size_t>(k)];
    const std::string reference =
        fmt::format(", 'series.csv' using 1:{} every ::1 with lines dt 2 title 'reference'", c_r);
    gp += fmt::format("set output 'eta{}.png'\nset terminal pngcairo noenhanced size 900,700\n", n);
    gp += fmt::format(
        "set multiplot layout 2,1 title 'Motion along the {}: eta = (pi{}, d/dt pi{})'\nunset "
        "title\n",
        on, n, n);
    gp += fmt::format(
        "set ylabel '{}'\nplot 'series.csv' using 1:{} every ::1 with lines lw 1.5 title "
        "'eta{} = pi{}'{}\n",
        label("position", info.projection_unit), c_pi, std::to_string(2 * k + 1), n,
        speed ? std::string() : reference);
    gp += fmt::format(
        "set ylabel '{}'\nplot 'series.csv' using 1:{} every ::1 with lines lw 1.5 title "
        "'eta{} = d/dt pi{}'{}\n",
        label("speed", speed_unit), c_pi + 1, std::to_string(2 * k + 2), n,
        speed ? reference : std::string());
    gp += "unset multiplot\n";
  }
  if (info.set_dimension > 1) {
    // The motion in the set's own coordinates: pi2 against pi1 (a raster, a spiral). A
    // closed parameter's pi is shown in one period around the window's middle, so that its
    // jump at the seam draws no line across the figure.
    const auto axis = [&](int k) {
      const auto i = static_cast<std::size_t>(k);
      const int column = c_eta + 2 * k;
      if (i >= info.period.size() || info.period[i] <= 0) return fmt::format("{}", column);
      return fmt::format("(${0} - {1} * floor((${0} - {2}) / {1} + 0.5))", column, info.period[i],
                         info.window[i]);
    };
    gp += fmt::format(
        "set output 'pi.png'\nset terminal pngcairo noenhanced size 900,700\nset title "
        "'Motion on the set: pi2 against pi1'\nset size ratio -1\nset xlabel '{}'\nset "
        "ylabel '{}'\nplot 'series.csv' using {}:{} every ::1 with lines lw 1.5 title "
        "'(pi1, pi2)'\nset size noratio\n",
        label("pi1", info.projection_unit), label("pi2", info.projection_unit), axis(0), axis(1));
  }
  return gp;
}

// The gnuplot script that draws the PNG plots from series.csv and path.csv: the output on
// the path, q, dq, u with the model's names and units, lambda and the distance to the path,
// eta's position and speed in two panels.
std::string plot_script(const SeriesInfo& info) {
  // Column numbers in series.csv (1-based for gnuplot).
  const int c_q = 2, c_dq = c_q + info.dof, c_u = c_dq + info.dof, c_xi = c_u + info.inputs,
            c_eta = c_xi + info.transversal, c_y = c_eta + info.tangential,
            c_ref = c_y + info.outputs, c_obs = c_ref + reference_columns(info),
            c_distance = c_obs + 2;
  const auto unit_of = [](const std::vector<std::string>& units, int i) {
    return i < static_cast<int>(units.size()) ? units[static_cast<std::size_t>(i)] : "";
  };
  const auto name_of = [](const std::vector<std::string>& names, const char* fallback, int i) {
    return i < static_cast<int>(names.size()) ? names[static_cast<std::size_t>(i)]
                                              : fallback + std::to_string(i + 1);
  };
  std::string gp =
      "set datafile separator ','\nset terminal pngcairo noenhanced size 900,600\nset grid\nset "
      "key "
      "outside\n";
  // The path under the trajectory: wide and light, the trajectory narrow on top of it.
  const std::string on = info.set_dimension == 1 ? "path" : "set";
  gp += fmt::format("set output 'trajectory.png'\nset title 'Output trajectory on the {}'\n", on);
  const std::string y1 = label("y1", info.output_unit), y2 = label("y2", info.output_unit);
  if (info.outputs == 2) {
    gp += fmt::format("set size ratio -1\nset xlabel '{}'\nset ylabel '{}'\n", y1, y2);
    gp += fmt::format(
        "plot 'path.csv' using 1:2 with lines lw 8 lc rgb '#c8c8c8' title '{}', "
        "'series.csv' using {}:{} every ::1 with lines lw 1.5 lc rgb '#1f77b4' title 'y(t)'\n",
        on, c_y, c_y + 1);
    gp += "set size noratio\n";
  } else {
    gp += fmt::format(
        "set xlabel '{}'\nset ylabel '{}'\nset zlabel '{}'\nset view 65, 35\nset ticslevel 0\n", y1,
        y2, label("y3", info.output_unit));
    if (info.set_dimension > 1) gp += "set view equal xyz\n";  // a sphere looks round
    // A set's grid lines are thin: the trajectory stays visible through them.
    gp += fmt::format(
        "splot 'path.csv' using 1:2:3 with lines lw {} lc rgb '#c8c8c8' title '{}', "
        "'series.csv' using {}:{}:{} every ::1 with lines lw 1.5 lc rgb '#1f77b4' title "
        "'y(t)'\n",
        info.set_dimension == 1 ? 8 : 1, on, c_y, c_y + 1, c_y + 2);
    gp += info.set_dimension > 1 ? "unset zlabel\nset view noequal\n" : "unset zlabel\n";
  }
  gp += "set xlabel 't [s]'\n";
  // q and dq: one unit on the axis when all coordinates share it, else in the legend.
  const auto shared = [](const std::vector<std::string>& units) {
    return !units.empty() && std::all_of(units.begin(), units.end(),
                                         [&](const std::string& u) { return u == units[0]; })
               ? units[0]
               : std::string();
  };
  std::vector<std::pair<int, std::string>> q, dq, u;
  const std::string q_unit = shared(info.coordinate_units), u_unit = shared(info.input_units);
  for (int i = 0; i < info.dof; ++i) {
    const std::string name = name_of(info.coordinate_names, "q", i);
    const std::string unit = unit_of(info.coordinate_units, i);
    q.emplace_back(c_q + i, q_unit.empty() ? label(name, unit) : name);
    dq.emplace_back(
        c_dq + i, q_unit.empty() ? label("d" + name, unit.empty() ? "" : unit + "/s") : "d" + name);
  }
  for (int i = 0; i < info.inputs; ++i) {
    const std::string name = name_of(info.input_names, "u", i);
    u.emplace_back(c_u + i, u_unit.empty() ? label(name, unit_of(info.input_units, i)) : name);
  }
  gp += time_plot("q.png", "Coordinates q", label("q", q_unit), q);
  gp += time_plot("dq.png", "Coordinate speeds dq/dt",
                  label("dq/dt", q_unit.empty() ? "" : q_unit + "/s"), dq);
  gp += time_plot("u.png", "Inputs", label("u", u_unit), u);
  std::vector<std::pair<int, std::string>> lambda;
  for (int i = 0; 2 * i < info.transversal; ++i) {
    lambda.emplace_back(c_xi + 2 * i, "lambda" + std::to_string(i + 1));
  }
  gp += time_plot("xi.png", "Transversal coordinates: lambda = s(y)",
                  label("lambda", info.constraint_unit), lambda);
  if (info.has_curve) {
    // Log scale: from the start offset down to the integrator's round-off.
    gp += "set logscale y\nset format y '%.0e'\n";
    gp += fmt::format(
        "set output 'distance.png'\nset title 'Distance of the output to the {}'\nset ylabel "
        "'{}'\nplot 'series.csv' using 1:(${} > 1e-16 ? ${} : 1e-16) every ::1 with lines lw 1.5 "
        "title 'distance'\n",
        on, label("distance", info.output_unit), c_distance, c_distance);
    gp += "unset logscale y\nset format y '%g'\n";
  }
  if (info.tangential_law) gp += tangential_plots(info, c_eta, c_ref);
  return gp;
}

bool ours(const std::filesystem::path& entry) {
  // Regular files only: a folder of the user's named figs.png is not pfsim's to delete.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(entry, ec))) return false;
  const std::string name = entry.filename().string();
  const std::string ext = entry.extension().string();
  return name == "series.csv" || name == "path.csv" || name == "plots.gp" ||
         name == "gnuplot.log" || name == "sketch.csv" || name == "animation.gp" || ext == ".png" ||
         ext == ".gif";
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

void write_animation_script(const std::filesystem::path& folder, const SeriesInfo& info, int frames,
                            int dimension, const std::vector<double>& box) {
  // Axes fixed over the run: the sketch's box and the path's, with a margin.
  std::vector<double> range = box;
  for (const auto& point : info.path) {
    for (int d = 0; d < dimension && d < static_cast<int>(point.size()); ++d) {
      range[static_cast<std::size_t>(2 * d)] =
          std::min(range[static_cast<std::size_t>(2 * d)], point[static_cast<std::size_t>(d)]);
      range[static_cast<std::size_t>(2 * d + 1)] =
          std::max(range[static_cast<std::size_t>(2 * d + 1)], point[static_cast<std::size_t>(d)]);
    }
  }
  double span = 0.0;
  for (int d = 0; d < dimension; ++d)
    span = std::max(
        span, range[static_cast<std::size_t>(2 * d + 1)] - range[static_cast<std::size_t>(2 * d)]);
  const double margin = 0.08 * (span > 0 ? span : 1.0);
  const char* axes[] = {"x", "y", "z"};
  std::string gp =
      "set datafile separator ','\nset terminal gif animate delay 4 size 640,640 optimize\nset "
      "termoption noenhanced\n"
      "set output 'animation.gif'\nset grid\nset key off\n";
  for (int d = 0; d < dimension; ++d) {
    gp += fmt::format("set {}range [{:.9g}:{:.9g}]\nset {}label '{}'\n", axes[d],
                      range[static_cast<std::size_t>(2 * d)] - margin,
                      range[static_cast<std::size_t>(2 * d + 1)] + margin, axes[d],
                      label(fmt::format("y{}", d + 1), info.output_unit));
  }
  const bool path = info.has_curve && info.outputs == dimension;
  if (dimension == 2) {
    gp += "set size ratio -1\n";
    gp += fmt::format(
        "do for [i=0:{}] {{\n  set title sprintf('{} (frame %d of {})', i + 1)\n  plot {}"
        "'sketch.csv' index i using 1:2 with linespoints lw 3 pt 7 ps 1 lc rgb '#1f77b4'\n}}\n",
        frames - 1, info.model, frames,
        path ? "'path.csv' using 1:2 with lines lw 6 lc rgb '#c8c8c8', " : "");
  } else {
    gp += "set view 65, 35\nset ticslevel 0\nset view equal xyz\n";
    gp += fmt::format(
        "do for [i=0:{}] {{\n  set title sprintf('{} (frame %d of {})', i + 1)\n  splot {}"
        "'sketch.csv' index i using 1:2:3 with linespoints lw 3 pt 7 ps 1 lc rgb '#1f77b4'\n}}\n",
        frames - 1, info.model, frames,
        path ? "'path.csv' using 1:2:3 with lines lw 6 lc rgb '#c8c8c8', " : "");
  }
  std::ofstream(folder / "animation.gp") << gp;
}

void write_outputs(const std::string& dir, const SeriesInfo& info, const Simulate& simulate,
                   std::ostream& err) {
  namespace fs = std::filesystem;
  const fs::path target = checked_output_folder(dir, ours);
  std::string path_csv;
  for (const auto& p : info.path) {  // an empty point: a blank line between a set's grid lines
    for (std::size_t i = 0; i < p.size(); ++i)
      path_csv += (i ? "," : "") + fmt::format("{:.12g}", p[i]);
    path_csv += "\n";
  }
  const std::string gp = plot_script(info);
  const std::string warning =
      replace_folder(target, {{"path.csv", path_csv}, {"plots.gp", gp}}, [&](const fs::path& temp) {
        CsvSink sink(temp / "series.csv", info);
        simulate(sink, temp);
        sink.close();
        const bool animated = fs::exists(temp / "animation.gp");
        if (!run_program({"gnuplot", "plots.gp"}, temp.string()) ||
            (animated && !run_program({"gnuplot", "animation.gp"}, temp.string()))) {
          err << "pfsim: warning: gnuplot failed (run `gnuplot plots.gp` in " << target.string()
              << " to see why); the CSV files are written\n";
        }
      });
  if (!warning.empty()) err << "pfsim: warning: " << warning << "\n";
}

}  // namespace pfgen::pfsim
