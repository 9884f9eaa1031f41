#include "test_support.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "pfgen/app/cli.hpp"
#include "pfgen/mechanics/model_validation.hpp"
#include "pfgen/model/model_loader.hpp"

namespace pfgen::testing {

std::string source_path(const std::string& relative) {
  return std::string(PFGEN_SOURCE_DIR) + "/" + relative;
}

Derived derive(const std::string& relative_path) {
  Derived d;
  d.model = load_valid_model(source_path(relative_path));
  d.mechanics = derive_mechanics(d.model);
  d.control = derive_control(d.model);
  d.evaluator = std::make_unique<Evaluator>(d.model, d.mechanics, d.control);
  return d;
}

Eigen::VectorXd RandomStates::vector(long n, double lo, double hi) {
  Eigen::VectorXd v(n);
  for (long i = 0; i < n; ++i) v[i] = uniform(lo, hi);
  return v;
}

namespace {

// A waypoint model's own copy with its evaluator: how far from the seed configurations may
// go (seed_spread) and whether an output projects onto the path.
struct WaypointSampling {
  Model model;
  Mechanics mechanics;
  ControlQuantities control;
  std::unique_ptr<Evaluator> evaluator;
  double spread = 0.3;

  bool projects(const Eigen::VectorXd& q) const {
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    evaluator->kinematics(q, y, dh);
    return !std::isnan(evaluator->constraint(y)[0]);  // NaN: no projection
  }
};

const WaypointSampling& waypoint_sampling(const Model& model) {
  static std::map<std::string, std::unique_ptr<WaypointSampling>> cache;
  auto& entry = cache[model.content_hash];
  if (!entry) {
    entry = std::make_unique<WaypointSampling>();
    entry->model = model;
    entry->mechanics = derive_mechanics(entry->model);
    entry->control = derive_control(entry->model);
    entry->evaluator =
        std::make_unique<Evaluator>(entry->model, entry->mechanics, entry->control);
    entry->spread = seed_spread(entry->model, *entry->evaluator, 0.3);
  }
  return *entry;
}

}  // namespace

Eigen::VectorXd RandomStates::configuration(const Model& model) {
  const long n = static_cast<long>(model.dof());
  // A waypoint path's outputs stay within its tube (seed_spread), and the configuration is
  // drawn again (up to 50 times) where the output has no projection: beyond an open path's
  // ends, where a seed at the start puts half the draws.
  const WaypointSampling* waypoints = model.has_waypoints() ? &waypoint_sampling(model) : nullptr;
  const double spread = waypoints ? waypoints->spread : 0.3;
  Eigen::VectorXd q(n);
  for (int attempt = 0; attempt < 50; ++attempt) {
    for (long i = 0; i < n; ++i) {
      q[i] = model.seed.empty() ? uniform(-1.5, 1.5)
                                : model.seed[static_cast<std::size_t>(i)] + uniform(-spread, spread);
    }
    if (!waypoints || waypoints->projects(q)) break;
  }
  return q;
}

ScalarFunction::ScalarFunction(const Model& model, const GiNaC::ex& e) : model_(model) {
  std::vector<GiNaC::ex> inputs;
  for (const auto& p : model.parameters) inputs.push_back(p.symbol);
  for (const auto& s : model.q) inputs.push_back(s);
  for (const auto& s : model.dq) inputs.push_back(s);
  for (const auto& s : model.u) inputs.push_back(s);
  f_ = NumericFunction({e}, inputs);
}

double ScalarFunction::operator()(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                  const Eigen::VectorXd& u) const {
  std::vector<double> in = model_.parameter_values();
  in.insert(in.end(), q.data(), q.data() + q.size());
  in.insert(in.end(), dq.data(), dq.data() + dq.size());
  for (std::size_t i = 0; i < model_.u.size(); ++i) {
    in.push_back(u.size() > 0 ? u[static_cast<long>(i)] : 0.0);
  }
  return f_(in)[0];
}

namespace {

::testing::AssertionResult entries_near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                        double rel, double abs, bool row_scale) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "shapes differ: " << a.rows() << "x" << a.cols()
                                         << " vs " << b.rows() << "x" << b.cols();
  }
  // Entry by entry: a small entry beside large ones (w6^2 = 62500 beside O(1) entries of the
  // flexible G) is held to its own size, not to the matrix's largest.
  for (long i = 0; i < a.rows(); ++i) {
    for (long j = 0; j < a.cols(); ++j) {
      double scale = std::max(std::abs(a(i, j)), std::abs(b(i, j)));
      if (row_scale) {
        scale = std::max({scale, a.row(i).cwiseAbs().maxCoeff(), b.row(i).cwiseAbs().maxCoeff()});
      }
      const double tol = abs + rel * scale;
      if (!(std::abs(a(i, j) - b(i, j)) <= tol)) {
        std::ostringstream s;
        s.precision(17);
        s << "entry (" << i << ", " << j << "): " << a(i, j) << " vs " << b(i, j) << " (tolerance "
          << tol << ")\nfirst:\n"
          << a << "\nsecond:\n"
          << b;
        return ::testing::AssertionFailure() << s.str();
      }
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace

::testing::AssertionResult matrices_near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                         double rel, double abs) {
  return entries_near(a, b, rel, abs, false);
}

::testing::AssertionResult rows_near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double rel,
                                     double abs) {
  return entries_near(a, b, rel, abs, true);
}

int run_pfgen(const std::vector<std::string>& args, std::string& out, std::string& err) {
  std::vector<const char*> argv{"pfgen"};
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream o, e;
  const int status = run_cli(static_cast<int>(argv.size()), argv.data(), o, e);
  out = o.str();
  err = e.str();
  return status;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

int run_command(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::string text;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
  const int status = pclose(pipe);
  if (output != nullptr) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string scratch_folder(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "pfgen" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace pfgen::testing
