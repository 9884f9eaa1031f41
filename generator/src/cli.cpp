#include "pfgen/cli.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstring>
#include <sstream>

#include "pfgen/beam_modes.hpp"
#include "pfgen/child_process.hpp"
#include "pfgen/conditions.hpp"
#include "pfgen/control.hpp"
#include "pfgen/emit.hpp"
#include "pfgen/evaluation.hpp"
#include "pfgen/expression_parser.hpp"
#include "pfgen/json_writer.hpp"
#include "pfgen/mechanics.hpp"
#include "pfgen/model_loader.hpp"
#include "pfgen/pipeline.hpp"
#include "pfgen/report.hpp"
#include "pfgen/singularity_map.hpp"
#include "pfgen/text_safety.hpp"

#ifndef PFGEN_VERSION
#define PFGEN_VERSION "unknown"
#endif

namespace pfgen {
namespace {

// Largest --first-index of `pfgen beam`: the indices of 20 modes stay far from INT_MAX.
constexpr int kMaxBeamIndex = 1000000;

// An option error: reported as "pfgen: error: ..." with exit status 2.
struct OptionError {
  std::string message;
};

// A number given on the command line: a constant expression such as 1.5708 or Pi/2.
double parse_number(const std::string& text, const std::string& what) {
  Diagnostics diag(what);
  Scope empty;
  auto value = parse_expression({text, {}, false}, empty, {what, 0, "numbers and Pi"}, diag);
  if (!value) {
    std::string message = diag.format();
    const std::string prefix = what + ": error: ";
    if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
    while (!message.empty() && message.back() == '\n') message.pop_back();
    throw OptionError{fmt::format("{}: {}", what, message)};
  }
  const GiNaC::ex v = GiNaC::evalf(*value);
  if (!GiNaC::is_a<GiNaC::numeric>(v) || !GiNaC::ex_to<GiNaC::numeric>(v).is_real() ||
      !std::isfinite(GiNaC::ex_to<GiNaC::numeric>(v).to_double())) {
    throw OptionError{fmt::format("{}: \"{}\" is not a finite real number", what, text)};
  }
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

Eigen::VectorXd parse_vector(const std::vector<std::string>& parts, std::size_t expected,
                             const std::string& option) {
  if (parts.size() != expected) {
    throw OptionError{
        fmt::format("{} needs {} comma-separated values, got {}", option, expected, parts.size())};
  }
  Eigen::VectorXd v(static_cast<long>(expected));
  for (std::size_t i = 0; i < expected; ++i) {
    v[static_cast<long>(i)] = parse_number(parts[i], fmt::format("{}[{}]", option, i));
  }
  return v;
}

std::vector<std::pair<std::string, double>> parse_overrides(const std::vector<std::string>& params,
                                                            const Model& model) {
  std::vector<std::pair<std::string, double>> overrides;
  for (const auto& p : params) {
    const auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw OptionError{fmt::format("--param \"{}\" must have the form NAME=VALUE", p)};
    }
    const std::string name = p.substr(0, eq);
    const bool known = std::any_of(model.parameters.begin(), model.parameters.end(),
                                   [&](const Parameter& x) { return x.name == name; });
    if (!known) {
      throw OptionError{fmt::format("--param: the model has no parameter \"{}\"", name)};
    }
    overrides.emplace_back(name, parse_number(p.substr(eq + 1), "--param " + name));
  }
  return overrides;
}

bool all_finite(const Evaluation& e) {
  auto ok = [](const Eigen::MatrixXd& m) { return m.allFinite(); };
  bool finite = ok(e.M) && ok(e.C) && ok(e.G) && ok(e.dissipation) && ok(e.B) && ok(e.y) &&
                ok(e.dh) && ok(e.f) && ok(e.g) && ok(e.lambda) && ok(e.Lf_lambda) &&
                ok(e.Lf2_lambda) && ok(e.LgLf_lambda);
  if (e.has_pi) {
    finite = finite && std::isfinite(e.pi) && std::isfinite(e.Lf_pi) && std::isfinite(e.Lf2_pi) &&
             e.LgLf_pi.allFinite();
  }
  return finite;
}

std::string eval_json(const Evaluation& e) {
  JsonWriter w;
  w.begin_object();
  w.key("q").vector(e.q);
  w.key("dq").vector(e.dq);
  w.key("M").matrix(e.M);
  w.key("C").matrix(e.C);
  w.key("G").vector(e.G);
  w.key("dissipation").vector(e.dissipation);
  w.key("B").matrix(e.B);
  w.key("y").vector(e.y);
  w.key("dh").matrix(e.dh);
  w.key("f").vector(e.f);
  w.key("g").matrix(e.g);
  w.key("lambda").vector(e.lambda);
  w.key("Lf_lambda").vector(e.Lf_lambda);
  w.key("Lf2_lambda").vector(e.Lf2_lambda);
  w.key("LgLf_lambda").matrix(e.LgLf_lambda);
  w.key("xi").vector(e.xi);
  if (e.has_pi) {
    w.key("pi").number(e.pi);
    w.key("Lf_pi").number(e.Lf_pi);
    w.key("Lf2_pi").number(e.Lf2_pi);
    w.key("LgLf_pi").vector(e.LgLf_pi);
    w.key("eta").vector(Eigen::VectorXd(e.eta));
  }
  w.end_object();
  return w.str();
}

void condition_json(JsonWriter& w, const SymbolicCondition& c) {
  w.begin_object();
  w.key("applies").boolean(c.applies);
  w.key("symbolic").boolean(c.expression.has_value());
  w.key("expression");
  if (c.expression) {
    w.string(*c.expression);
  } else {
    w.null();
  }
  w.key("form").string(c.form);
  w.key("holds_where").string(c.expression ? c.form + " != 0" : "");
  w.key("identically_zero").boolean(c.identically_zero);
  w.key("sufficient_only").boolean(c.sufficient_only);
  w.key("note").string(c.note);
  w.end_object();
}

std::string check_json(const CheckReport& r) {
  JsonWriter w;
  w.begin_object();
  w.key("dof").integer(static_cast<long>(r.dof));
  w.key("inputs").integer(static_cast<long>(r.inputs));
  w.key("outputs").integer(static_cast<long>(r.outputs));
  w.key("states").integer(static_cast<long>(r.states));
  w.key("manifold_dim").integer(static_cast<long>(r.manifold_dim));
  w.key("relative_degree").boolean(r.relative_degree);
  w.key("transversal_feasible").boolean(r.transversal_feasible);
  w.key("tangential_feasible").boolean(r.tangential_feasible);
  w.key("condition_3_15");
  condition_json(w, r.condition_3_15);
  w.key("condition_3_26");
  condition_json(w, r.condition_3_26);
  w.key("along_path");
  if (!r.along_path) {
    w.null();
    w.key("along_path_note").string(r.along_path_note);
  } else {
    const AlongPathResult& a = *r.along_path;
    w.begin_object();
    w.key("samples").integer(a.samples);
    w.key("checked").string(
        "numerically, at the samples (sign changes of square determinants "
        "located by bisection)");
    w.key("transversal_ok").boolean(a.transversal_ok);
    w.key("tangential_ok").boolean(a.tangential_ok);
    w.key("min_margin_3_15").number(a.min_margin_3_15);
    w.key("min_margin_3_26");
    if (a.min_margin_3_26) {
      w.number(*a.min_margin_3_26);
    } else {
      w.null();
    }
    w.key("failures").begin_array();
    for (const auto& f : a.failures) {
      w.begin_object();
      w.key("theta").number(f.theta);
      w.key("y").vector(f.y);
      w.key("q").vector(f.q);
      w.key("condition").string(f.condition);
      w.key("margin").number(f.margin);
      w.key("sample");
      if (f.sample >= 0) {
        w.integer(f.sample);
      } else {
        w.null();
      }
      w.end_object();
    }
    w.end_array();
    w.key("inverse_kinematics_failures").begin_array();
    for (double t : a.ik_failures) w.number(t);
    w.end_array();
    w.key("max_constraint_residual").number(a.max_constraint_residual);
    w.end_object();
  }
  w.end_object();
  return w.str();
}

std::string yes_no(bool b) {
  return b ? "yes" : "no";
}

std::string condition_text(const char* label, const SymbolicCondition& c) {
  std::string s = fmt::format("condition {}: ", label);
  if (!c.applies) return s + "cannot hold (" + c.note + ")\n";
  if (c.expression) {
    s += fmt::format("holds where {} != 0{}, {} = {}\n", c.form,
                     c.sufficient_only ? " (sufficient)" : "", c.form, *c.expression);
    if (!c.note.empty()) s += "  note: " + c.note + "\n";
    return s;
  }
  return s + c.note + "\n";
}

std::string check_text(const Model& model, const CheckReport& r) {
  std::string s = fmt::format("model {} ({})\n", model.name, model.file);
  s += fmt::format("N = {} coordinates, m = {} inputs, p = {} outputs, n = {} states\n", r.dof,
                   r.inputs, r.outputs, r.states);
  s += fmt::format("path following manifold: dimension n* = {}\n", r.manifold_dim);
  s += fmt::format("vector relative degree {{2,...,2}} of lambda (Lg lambda = 0): {}\n",
                   yes_no(r.relative_degree));
  s += fmt::format("transverse feedback linearization feasible (m >= p-1): {}\n",
                   yes_no(r.transversal_feasible));
  s += fmt::format("tangential linearization feasible (m > p-1): {}\n",
                   yes_no(r.tangential_feasible));
  s += condition_text("(3.15)", r.condition_3_15);
  s += condition_text("(3.26)", r.condition_3_26);
  if (!r.along_path) return s + r.along_path_note + "\n";
  const AlongPathResult& a = *r.along_path;
  s += fmt::format("along the path ({} samples, checked numerically):\n", a.samples);
  s += fmt::format("  (3.15) transversal: {}, smallest margin {:.6g}\n",
                   a.transversal_ok ? "holds" : "FAILS", a.min_margin_3_15);
  if (a.min_margin_3_26) {
    s += fmt::format("  (3.26) tangential: {}, smallest margin {:.6g}\n",
                     a.tangential_ok ? "holds" : "FAILS", *a.min_margin_3_26);
  }
  constexpr std::size_t kMaxListed = 10;
  for (std::size_t k = 0; k < a.failures.size(); ++k) {
    const PathFailure& f = a.failures[k];
    if (k == kMaxListed) {
      s += fmt::format("  ... and {} more failing samples (all listed by --json)\n",
                       a.failures.size() - kMaxListed);
      break;
    }
    std::string y, q;
    for (long i = 0; i < f.y.size(); ++i) y += fmt::format("{}{:.6g}", i ? ", " : "", f.y[i]);
    for (long i = 0; i < f.q.size(); ++i) q += fmt::format("{}{:.6g}", i ? ", " : "", f.q[i]);
    s += fmt::format("  fails ({}) at {} = {:.9g}: y = ({}), q = ({})\n", f.condition,
                     model.theta_name, f.theta, y, q);
  }
  if (!a.ik_failures.empty()) {
    s += fmt::format(
        "  inverse kinematics failed to reach the path at {} sample(s), first at {} = "
        "{:.9g}\n",
        a.ik_failures.size(), model.theta_name, a.ik_failures.front());
  }
  if (a.max_constraint_residual > 1e-8) {
    s += fmt::format("  warning: the curve leaves s(y) = 0 (max |s(sigma(theta))| = {:.3g})\n",
                     a.max_constraint_residual);
  }
  return s;
}

// The namespace of emitted code: the word after "namespace " in the header.
std::string model_name_of(const GeneratedFiles& files) {
  const std::size_t at = files.header.find("\nnamespace ");
  const std::size_t start = at + 11;
  return files.header.substr(start, files.header.find(' ', start) - start);
}

// The result of a child that derived: its exit status and standard output, and for
// `generate` the emitted files, which the parent writes (see write_files).
struct DerivedOutput {
  int status = kExitOk;
  std::string out;
  GeneratedFiles files;
  std::vector<std::pair<std::string, std::string>> report;  // `report`: file name, text
};

std::string frame(const std::string& text) {
  return std::to_string(text.size()) + "\n" + text;
}

bool unframe(const std::string& data, std::size_t& at, std::string& text) {
  const std::size_t newline = data.find('\n', at);
  if (newline == std::string::npos) return false;
  const std::size_t size = std::stoul(data.substr(at, newline - at));
  if (newline + 1 + size > data.size()) return false;
  text = data.substr(newline + 1, size);
  at = newline + 1 + size;
  return true;
}

std::string serialize(const DerivedOutput& d) {
  std::string s = frame(std::to_string(d.status)) + frame(d.out) + frame(d.files.header) +
                  frame(d.files.source) + frame(d.files.test) +
                  frame(std::to_string(d.report.size()));
  for (const auto& [name, text] : d.report) s += frame(name) + frame(text);
  return s;
}

bool deserialize(const std::string& data, DerivedOutput& d) {
  std::size_t at = 0;
  std::string status;
  if (!unframe(data, at, status) || !unframe(data, at, d.out) ||
      !unframe(data, at, d.files.header) || !unframe(data, at, d.files.source) ||
      !unframe(data, at, d.files.test)) {
    return false;
  }
  std::string count;
  if (!unframe(data, at, count)) return false;
  d.report.resize(std::stoul(count));
  for (auto& [name, text] : d.report) {
    if (!unframe(data, at, name) || !unframe(data, at, text)) return false;
  }
  d.status = std::stoi(status);
  return true;
}

// Writes the emitted files with SIGINT and SIGTERM held back: an interrupt arrives either
// before anything is written (the derivation runs in a child) or after the rename.
std::string write_files(const GeneratedFiles& files, const std::string& dir, bool force) {
  sigset_t interrupts, previous;
  sigemptyset(&interrupts);
  sigaddset(&interrupts, SIGINT);
  sigaddset(&interrupts, SIGTERM);
  sigaddset(&interrupts, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &interrupts, &previous);
  std::string failure, warning;
  try {
    warning = write_generated(files, dir, model_name_of(files), force);
  } catch (const std::exception& e) {
    failure = e.what();
  }
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  if (!failure.empty()) throw OptionError{fmt::format("cannot write {}: {}", dir, failure)};
  return warning;
}

// What a child that ran out of its budget (or died) tells the user.
std::string budget_failure(const std::string& model_path, const ChildResult& r,
                           const DerivationBudget& budget) {
  const std::string stage = r.stage.empty() ? "starting" : r.stage;
  switch (r.outcome) {
    case ChildOutcome::timed_out:
      return fmt::format(
          "{}: error: pfgen ran out of its time budget of {:g} s while {} (raise it with "
          "--budget-seconds)\n",
          model_path, budget.seconds, stage);
    case ChildOutcome::out_of_memory:
      return fmt::format(
          "{}: error: pfgen ran out of its memory budget of {} MiB while {} (raise it with "
          "--budget-memory)\n",
          model_path, budget.memory_mib, stage);
    case ChildOutcome::failed:
      return fmt::format("{}: error: the model's expressions cannot be derived: {}\n", model_path,
                         r.output);
    default:
      return fmt::format(
          "{}: error: internal error, please report: pfgen stopped while {}{}\n", model_path, stage,
          r.signal != 0 ? fmt::format(" with signal {} ({})", r.signal, strsignal(r.signal))
                        : std::string());
  }
}

}  // namespace

int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{
      "pfgen: path-following controller generator for mechanical systems "
      "(transverse feedback linearization)"};
  app.set_version_flag("--version", std::string("pfgen ") + PFGEN_VERSION);
  app.require_subcommand(1);

  std::string model_path;
  std::vector<std::string> q_text, dq_text, params;
  auto* eval = app.add_subcommand("eval", "Evaluate every derived quantity at one state (JSON)");
  eval->add_option("MODEL", model_path, "Model file (TOML)")->required();
  eval->add_option("--q", q_text, "Coordinates q, comma-separated (N values; Pi/2 allowed)")
      ->delimiter(',')
      ->required()
      ->allow_extra_args(false);
  eval->add_option("--dq", dq_text, "Velocities dq, comma-separated (N values; default 0)")
      ->delimiter(',')
      ->allow_extra_args(false);
  eval->add_option("--param", params, "Override a parameter: NAME=VALUE (repeatable)")
      ->allow_extra_args(false);

  bool json = false;
  std::string require;
  double symbolic_timeout = 10.0;
  auto* check = app.add_subcommand("check",
                                   "Check the conditions of transverse feedback "
                                   "linearization, symbolically and along the path");
  check->add_option("MODEL", model_path, "Model file (TOML)")->required();
  check->add_flag("--json", json, "Print one JSON object instead of text");
  check
      ->add_option("--require", require,
                   "Exit with status 1 unless the property holds: transversal or tangential")
      ->check(CLI::IsMember({"transversal", "tangential"}));
  check
      ->add_option("--symbolic-timeout", symbolic_timeout,
                   "Seconds allowed for the symbolic forms of the conditions (default 10)")
      ->check(CLI::PositiveNumber);

  std::string output_dir, scalar = "double";
  auto* generate = app.add_subcommand("generate",
                                      "Emit the controller code NAME.hpp and NAME.cpp "
                                      "(C++17, allocation-free, dependency-free)");
  generate->add_option("MODEL", model_path, "Model file (TOML)")->required();
  generate->add_option("-o,--output", output_dir, "Output folder (replaced only when complete)")
      ->required();
  bool force = false;
  generate->add_flag("--force", force,
                     "Replace the output folder even if it holds files pfgen did not generate");
  generate
      ->add_option("--scalar", scalar, "Scalar type of the emitted code: double (default) or float")
      ->check(CLI::IsMember({"double", "float"}));
  std::string tests;
  generate
      ->add_flag("--tests{gtest}", tests,
                 "Also write NAME_test.cpp, a self-test of the emitted code: --tests (or "
                 "--tests=gtest) for GoogleTest, --tests=plain for a main() without it")
      ->check(CLI::IsMember({"gtest", "plain"}));

  int grid = 81;
  auto* report_command =
      app.add_subcommand("report",
                         "Write a Markdown report of the derivation (LaTeX math) and "
                         "the singularity map (PNG) into a folder");
  report_command->add_option("MODEL", model_path, "Model file (TOML)")->required();
  report_command
      ->add_option("-o,--output", output_dir, "Output folder (replaced only when complete)")
      ->required();
  report_command->add_option("--grid", grid, "Points per side of the singularity map (default 81)")
      ->check(CLI::Range(5, 1001));
  report_command->add_flag("--force", force,
                           "Replace the output folder even if it holds other files");
  report_command
      ->add_option("--symbolic-timeout", symbolic_timeout,
                   "Seconds allowed for the symbolic forms of the conditions (default 10)")
      ->check(CLI::PositiveNumber);

  // The derivation budget (derivation_budget.hpp) of every subcommand that derives.
  DerivationBudget budget;
  for (CLI::App* sub : {eval, check, generate, report_command}) {
    sub->add_option("--budget-seconds", budget.seconds,
                    "Seconds the derivation may take before pfgen gives up (default 120)")
        ->check(CLI::PositiveNumber);
    sub->add_option("--budget-memory", budget.memory_mib,
                    "MiB of memory the derivation may use (default 4096)")
        ->check(CLI::PositiveNumber);
    sub->add_option("--budget-size", budget.size,
                    "Nodes the derived expressions may have together (default 20000000)")
        ->check(CLI::PositiveNumber);
  }

  std::string beam_length_text;
  int beam_modes = 3;
  int first_index = 4;
  auto* beam = app.add_subcommand("beam",
                                  "Print the assumed-modes constants of a clamped-free beam "
                                  "((5.3), (5.8)) as model parameters");
  beam->add_option("--length", beam_length_text,
                   "Beam length l in metres (a number or an expression such as 0.5 or 1/3)")
      ->required();
  beam->add_option("--modes", beam_modes, "Number of modes (default 3)")->check(CLI::Range(1, 20));
  beam->add_option("--first-index", first_index,
                   "Index of the first mode's coordinate (default 4, as in q4)")
      ->check(CLI::Range(0, kMaxBeamIndex));

  // One meaning everywhere: stdout keeps the command's result; errors are always printed.
  bool quiet = false;
  for (CLI::App* sub : {eval, check, generate, report_command, beam}) {
    sub->add_flag("-q,--quiet", quiet,
                  "No progress, notes, warnings or closing summary on stderr (errors still "
                  "are)");
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    out << (app.get_subcommands().empty() ? app.help() : app.get_subcommands().front()->help());
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::CallForVersion&) {
    out << app.version() << "\n";
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    err << "pfgen: error: " << display_text(e.what()) << "\n";
    err << "Run 'pfgen --help' for usage.\n";
    return kExitBadInput;
  }

  // The user's paths as messages show them (text_safety.hpp).
  const std::string shown_model = display_text(model_path);
  const std::string shown_output = display_text(output_dir);

  if (beam->parsed()) {
    double beam_length = 0.0;
    std::vector<BeamMode> modes;
    try {
      beam_length = parse_number(beam_length_text, "--length");
      if (!(beam_length > 0.0)) throw OptionError{"--length must be positive"};
      modes = clamped_free_modes(beam_length, beam_modes);
      for (const BeamMode& m : modes) {
        if (!std::isfinite(m.tip) || !std::isfinite(m.integral) || !std::isfinite(m.moment) ||
            !std::isfinite(m.k * beam_length)) {
          throw OptionError{fmt::format(
              "--length {} gives mode constants beyond the range of double", beam_length_text)};
        }
      }
    } catch (const OptionError& e) {
      err << "pfgen: error: " << display_text(e.message) << "\n";
      return kExitBadInput;
    }
    out << fmt::format(
        "# Clamped-free beam, l = {} m, normalized so that int_0^l phi_j^2 da = 1 "
        "(pfgen beam)\n",
        beam_length);
    int j = first_index;
    for (const BeamMode& m : modes) {
      out << fmt::format("phi{0}l = {1:.15g}   # phi_{0}(l), k l = {2:.12g}\n", j, m.tip,
                         m.k * beam_length);
      out << fmt::format("Phi{0} = {1:.15g}\n", j, m.integral);
      out << fmt::format("Phi{0}a = {1:.15g}\n", j, m.moment);
      ++j;
    }
    return kExitOk;
  }

  // eval, check and generate: the work that derives. It runs in a child process (below).
  auto derive_command = [&](std::ostream& cout, std::ostream& cerr, DerivedOutput& result) {
    GeneratedFiles& files = result.files;
    StageTimes times;
    // Progress of a generation once it has taken a second (stage and elapsed time); eval
    // and check print nothing that depends on timing.
    bool reporting = false;
    const ProgressFn progress = [&](const std::string& stage, double elapsed) {
      if (!generate->parsed() || quiet || (!reporting && elapsed < 1.0)) return;
      reporting = true;
      cerr << fmt::format("pfgen: {} done, {:.2f} s\n", stage, elapsed);
    };
    try {
      if (generate->parsed()) {
        EmitOptions options;
        options.use_float = scalar == "float";
        options.generator_version = PFGEN_VERSION;
        if (generate->count("--tests") > 0) {
          options.tests = tests == "plain" ? SelfTest::plain : SelfTest::gtest;
        }
        files = generate_from_file(model_path, options, times, progress, budget);
        return kExitOk;
      }
      const Derivation d = derive_from_file(model_path, budget, times, progress);
      // Lowering for evaluation may meet a number double cannot hold: the model's error.
      try {
        announce_stage("preparing the numeric evaluation");
        Evaluator evaluator(d.model, d.mechanics, d.control);
        if (eval->parsed()) {
          evaluator.set_parameters(d.model.parameter_values(parse_overrides(params, d.model)));
          const Eigen::VectorXd q = parse_vector(q_text, d.model.dof(), "--q");
          const Eigen::VectorXd dq = dq_text.empty()
                                         ? Eigen::VectorXd::Zero(static_cast<long>(d.model.dof()))
                                         : parse_vector(dq_text, d.model.dof(), "--dq");
          const Evaluation e = evaluator.evaluate(q, dq);
          cout << eval_json(e);
          if (!all_finite(e)) {
            if (!quiet)
              cerr << shown_model << ": warning: some quantities are not finite at this state"
                   << (e.mass_singular ? " (the mass matrix is singular)" : "")
                   << "; printed as null\n";
            return kExitPropertyFails;
          }
          return kExitOk;
        }
        CheckOptions options;
        options.symbolic_timeout_seconds = symbolic_timeout;
        options.memory_mib = budget.memory_mib;
        if (report_command->parsed()) {
          const CheckReport checked =
              check_model(d.model, d.mechanics, d.control, evaluator, options);
          std::optional<SingularityMap> map;
          if (d.model.has_curve() && !d.model.seed.empty()) {
            announce_stage("computing the singularity map");
            map = compute_singularity_map(d.model, evaluator, grid);
            result.report.emplace_back("map.dat", map_data(*map));
            result.report.emplace_back("path.dat", map_path_data(*map));
            result.report.emplace_back("singularity_map.gp",
                                       map_script(*map, d.model.name, "singularity_map.png"));
          }
          result.report.emplace_back(d.model.name + ".md",
                                     report_markdown(d, evaluator, checked, map, PFGEN_VERSION));
          return kExitOk;
        }
        const CheckReport report = check_model(d.model, d.mechanics, d.control, evaluator, options);
        cout << (json ? check_json(report) : check_text(d.model, report));
        if (require == "transversal" || require == "tangential") {
          const bool tangential = require == "tangential";
          bool holds = report.relative_degree &&
                       (tangential ? report.tangential_feasible && report.inputs >= report.outputs
                                   : report.transversal_feasible);
          const SymbolicCondition& c = tangential ? report.condition_3_26 : report.condition_3_15;
          if (report.along_path) {
            holds = holds && (tangential ? report.along_path->tangential_ok
                                         : report.along_path->transversal_ok);
          } else {
            holds = holds && c.applies && !c.identically_zero;
            if (!quiet)
              cerr << shown_model << ": note: " << report.along_path_note
                   << "; --require decided from the counts and the symbolic condition only\n";
          }
          if (!holds) {
            cerr << shown_model << ": error: required property '" << require << "' does not hold\n";
            return kExitPropertyFails;
          }
        }
        return kExitOk;
      } catch (const RangeError& e) {
        throw range_input_error(d.model, e);
      }
    } catch (const std::bad_alloc&) {
      throw;  // the memory budget: reported by the parent
    } catch (const InputError& e) {
      cerr << e.what();
    } catch (const OptionError& e) {
      cerr << "pfgen: error: " << display_text(e.message) << "\n";
    } catch (const InternalError& e) {
      cerr << shown_model << ": " << e.what() << "\n";
    } catch (const std::exception& e) {
      // GiNaC or CLN refusing an operation on this model's expressions.
      cerr << shown_model << ": error: the model's expressions cannot be derived: " << e.what()
           << "\n";
    }
    return kExitBadInput;
  };

  // The child keeps a hostile model from hanging pfgen or taking the machine's memory, and
  // keeps an interrupted generation from writing anything: the parent writes the files.
  DerivedOutput derived;
  const ChildResult child = run_in_child(
      {budget.seconds, budget.memory_mib},
      [&](std::ostream& live) {
        DerivedOutput d;
        std::ostringstream child_out;
        d.status = derive_command(child_out, live, d);
        d.out = child_out.str();
        return serialize(d);
      },
      err);
  if (child.outcome != ChildOutcome::finished || !deserialize(child.output, derived)) {
    err << budget_failure(shown_model, child, budget);
    return kExitBadInput;
  }
  out << derived.out;
  if (report_command->parsed() && derived.status == kExitOk) {
    try {
      const ReportWritten written = write_report(derived.report, output_dir, force);
      const bool drawn = written.drawn;
      if (!written.warning.empty())
        err << "pfgen: warning: " << display_text(written.warning) << "\n";
      if (!quiet || !drawn)
        err << "pfgen: wrote " << shown_output << "/" << derived.report.back().first
            << (derived.report.size() > 1
                    ? drawn
                          ? " and singularity_map.png"
                          : " (gnuplot could not draw singularity_map.png; run singularity_map.gp)"
                    : "")
            << "\n";
    } catch (const std::exception& e) {
      err << "pfgen: error: cannot write " << shown_output << ": " << display_text(e.what())
          << "\n";
      return kExitBadInput;
    }
    return kExitOk;
  }
  if (!generate->parsed() || derived.status != kExitOk) return derived.status;
  try {
    const std::string warning = write_files(derived.files, output_dir, force);
    if (!warning.empty()) err << "pfgen: warning: " << display_text(warning) << "\n";
  } catch (const OptionError& e) {
    err << "pfgen: error: " << display_text(e.message) << "\n";
    return kExitBadInput;
  }
  if (!quiet) {
    const std::string name = model_name_of(derived.files);
    err << "pfgen: wrote " << shown_output << "/" << name << ".hpp"
        << (derived.files.test.empty() ? " and " + name + ".cpp"
                                       : ", " + name + ".cpp and " + name + "_test.cpp")
        << "\n";
  }
  return kExitOk;
}

}  // namespace pfgen
