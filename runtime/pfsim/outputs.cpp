#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pfgen/common/json_writer.hpp"
#include "runner.hpp"

namespace pfgen::pfsim {

std::string summary_json(const runtime::Summary& s) {
  JsonWriter w;
  w.begin_object();
  w.key("steps").integer(s.steps);
  w.key("finite").boolean(s.finite);
  w.key("max_abs_lambda").number(s.max_abs_lambda);
  w.key("max_abs_lambda_disturbed");
  if (s.max_abs_lambda_disturbed) {
    w.number(*s.max_abs_lambda_disturbed);
  } else {
    w.null();
  }
  w.key("final_tangential_error").number(s.final_tangential_error);
  w.key("max_abs_u").number(s.max_abs_u);
  w.key("wall_seconds").number(s.wall_seconds);
  w.key("fallback_steps").integer(s.fallback_steps);
  w.end_object();
  return w.str();
}

std::string summary_text(const runtime::Summary& s, const std::string& model,
                         const runtime::Scenario& sc) {
  std::string t = fmt::format("{} / {}: {}\n", model, sc.name, sc.description);
  t += fmt::format("  {} steps of {} s ({}), {:.3f} s wall time, all values finite: {}\n", s.steps,
                   sc.step, sc.integrator == runtime::Integrator::kRk4 ? "RK4" : "Dormand-Prince 5",
                   s.wall_seconds, s.finite ? "yes" : "NO");
  t += fmt::format("  max |lambda| after {} s: {:.3e}\n", sc.settle, s.max_abs_lambda);
  if (s.max_abs_lambda_disturbed)
    t += fmt::format("  max |lambda| while disturbed: {:.3e}\n", *s.max_abs_lambda_disturbed);
  t += fmt::format("  final tangential error: {:.3e}\n  max |u|: {:.4g}\n",
                   s.final_tangential_error, s.max_abs_u);
  if (s.fallback_steps)
    t += fmt::format("  transversal-only fallback used at {} evaluations\n", s.fallback_steps);
  return t;
}

void write_outputs(const std::string& dir, const SeriesInfo& info,
                   const std::vector<runtime::Sample>& samples, std::ostream& err) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  {
    std::ofstream csv(fs::path(dir) / "series.csv");
    csv << "t";
    for (int i = 0; i < info.dof; ++i) csv << ",q" << i + 1;
    for (int i = 0; i < info.dof; ++i) csv << ",dq" << i + 1;
    for (int i = 0; i < info.inputs; ++i) csv << ",u" << i + 1;
    for (int i = 0; i < info.transversal; ++i) csv << ",xi" << i + 1;
    for (int i = 0; i < info.tangential; ++i) csv << ",eta" << i + 1;
    for (int i = 0; i < info.outputs; ++i) csv << ",y" << i + 1;
    csv << ",reference,observer_error,status\n";
    for (const auto& s : samples) {
      csv << fmt::format("{:.6f}", s.t);
      for (const auto* v : {&s.q, &s.dq, &s.u, &s.xi, &s.eta, &s.y}) {
        for (double x : *v) csv << fmt::format(",{:.12g}", x);
      }
      csv << fmt::format(",{:.12g},{:.6g},{}\n", s.reference, s.observer_error, s.status);
    }
  }
  {
    std::ofstream path(fs::path(dir) / "path.csv");
    for (const auto& p : info.path) {
      for (std::size_t i = 0; i < p.size(); ++i)
        path << (i ? "," : "") << fmt::format("{:.12g}", p[i]);
      path << "\n";
    }
  }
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
  if (info.tangential) {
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
  std::ofstream(fs::path(dir) / "plots.gp") << gp;
  const std::string command = fmt::format("cd '{}' && gnuplot plots.gp 2> gnuplot.log", dir);
  if (std::system(command.c_str()) != 0) {
    err << "pfsim: warning: gnuplot failed (see " << dir
        << "/gnuplot.log); the CSV files are written\n";
  }
}

}  // namespace pfgen::pfsim
