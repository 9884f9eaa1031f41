#include "pfgen/app/cli.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "pfgen/analysis/check.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/analysis/singularity_map.hpp"
#include "pfgen/app/cli_output.hpp"
#include "pfgen/app/init_model.hpp"
#include "pfgen/app/pipeline.hpp"
#include "pfgen/common/child_process.hpp"
#include "pfgen/common/json_writer.hpp"
#include "pfgen/common/text_safety.hpp"
#include "pfgen/control/control.hpp"
#include "pfgen/emit/emit.hpp"
#include "pfgen/mechanics/beam_modes.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/expression_parser.hpp"
#include "pfgen/model/model_loader.hpp"
#include "pfgen/report/report.hpp"

#ifndef PFGEN_VERSION
#define PFGEN_VERSION "unknown"
#endif

namespace pfgen {
namespace {

// Longest --budget-seconds and --symbolic-timeout: a week (the child's deadline in
// milliseconds stays far from overflow).
constexpr double kMaxSeconds = 7 * 24 * 3600.0;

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
  auto value = parse_expression({text, {}, false, {}}, empty, {what, 0, "numbers and Pi"}, diag);
  if (!value) {
    std::string message = diag.format();
    const std::string prefix = what + ": error: ";
    if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
    while (!message.empty() && message.back() == '\n') message.pop_back();
    throw OptionError{fmt::format("{}: {}", what, message)};
  }
  try {
    return precise_to_double(*value);
  } catch (const std::exception&) {
    throw OptionError{fmt::format("{}: \"{}\" is not a finite real number", what, text)};
  }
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
  std::vector<std::string> inputs;  // `generate`: the files the controller was derived from
  std::vector<std::pair<std::string, std::string>> report;  // `report`: file name, text
};

std::string serialize(const DerivedOutput& d) {
  std::string s;
  for (const std::string* text : {&d.out, &d.files.header, &d.files.source, &d.files.test}) {
    append_record(s, *text);
  }
  append_record(s, std::to_string(d.status));
  append_record(s, std::to_string(d.report.size()));
  for (const auto& [name, text] : d.report) {
    append_record(s, name);
    append_record(s, text);
  }
  append_record(s, std::to_string(d.inputs.size()));
  for (const std::string& file : d.inputs) append_record(s, file);
  return s;
}

bool deserialize(const std::string& data, DerivedOutput& d) {
  std::size_t at = 0;
  std::string status, count;
  for (std::string* text :
       {&d.out, &d.files.header, &d.files.source, &d.files.test, &status, &count}) {
    if (!read_record(data, at, *text)) return false;
  }
  d.report.resize(std::stoul(count));
  for (auto& [name, text] : d.report) {
    if (!read_record(data, at, name) || !read_record(data, at, text)) return false;
  }
  std::string inputs;
  if (!read_record(data, at, inputs)) return false;
  d.inputs.resize(std::stoul(inputs));
  for (std::string& file : d.inputs) {
    if (!read_record(data, at, file)) return false;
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
  const std::string stage = r.stage.empty() ? "starting the derivation" : r.stage;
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

// A finite number in (0, max]: CLI11's own range checks let NaN through.
CLI::Validator positive_up_to(double max) {
  return CLI::Validator(
      [max](std::string& text) -> std::string {
        double v = 0.0;
        try {
          std::size_t used = 0;
          v = std::stod(text, &used);
          if (used != text.size()) return "not a number: " + text;
        } catch (const std::exception&) {
          return "not a number: " + text;
        }
        if (!(v > 0.0 && v <= max)) return fmt::format("{} is not in (0, {:.0f}]", text, max);
        return "";
      },
      fmt::format("POSITIVE <= {:.0f}", max));
}

// Everything the command line says; one subcommand is given.
struct Options {
  enum class Command { eval, check, generate, report, beam, init } command = Command::eval;
  InitRequest init;
  std::string model_path, output_dir, scalar = "double", tests, require, beam_length, depfile;
  std::vector<std::string> q_text, dq_text, params;
  bool json = false, force = false, quiet = false, tests_given = false;
  double symbolic_timeout = 10.0;
  int grid = 81, beam_modes = 3, first_index = 4;
  DerivationBudget budget;
  // The user's paths as messages show them (text_safety.hpp).
  std::string shown_model() const { return display_text(model_path); }
  std::string shown_output() const { return display_text(output_dir); }
};

CLI::App* add_model_command(CLI::App& app, const char* name, const char* what, Options& o) {
  CLI::App* sub = app.add_subcommand(name, what);
  sub->add_option("MODEL", o.model_path, "Model file (TOML)")->required();
  return sub;
}

void add_output_options(CLI::App* sub, Options& o, const char* force_text) {
  sub->add_option("-o,--output", o.output_dir, "Output folder (replaced only when complete)")
      ->required();
  sub->add_flag("--force", o.force, force_text);
}

void add_symbolic_timeout(CLI::App* sub, Options& o) {
  sub->add_option("--symbolic-timeout", o.symbolic_timeout,
                  "Seconds allowed for the symbolic forms of the conditions (default 10)")
      ->check(positive_up_to(kMaxSeconds));
}

// The derivation budget (derivation_budget.hpp) of a subcommand that derives.
void add_budget_options(CLI::App* sub, DerivationBudget& budget) {
  sub->add_option("--budget-seconds", budget.seconds,
                  "Seconds the derivation may take before pfgen gives up (default 120, at most "
                  "one week)")
      ->check(positive_up_to(kMaxSeconds));
  sub->add_option("--budget-memory", budget.memory_mib,
                  "MiB of memory the derivation may use (default 4096)")
      ->check(positive_up_to(1 << 30));
  sub->add_option("--budget-size", budget.size,
                  "Nodes the derived expressions may have together (default 20000000)")
      ->check(CLI::PositiveNumber);
}

CLI::App* add_eval(CLI::App& app, Options& o) {
  CLI::App* eval =
      add_model_command(app, "eval", "Evaluate every derived quantity at one state (JSON)", o);
  eval->add_option("--q", o.q_text, "Coordinates q, comma-separated (N values; Pi/2 allowed)")
      ->delimiter(',')
      ->required()
      ->allow_extra_args(false);
  eval->add_option("--dq", o.dq_text, "Velocities dq, comma-separated (N values; default 0)")
      ->delimiter(',')
      ->allow_extra_args(false);
  eval->add_option("--param", o.params, "Override a parameter: NAME=VALUE (repeatable)")
      ->allow_extra_args(false);
  return eval;
}

CLI::App* add_check(CLI::App& app, Options& o) {
  CLI::App* check = add_model_command(app, "check",
                                      "Check the conditions of transverse feedback "
                                      "linearization, symbolically and along the path",
                                      o);
  check->add_flag("--json", o.json, "Print one JSON object instead of text");
  check
      ->add_option("--require", o.require,
                   "Exit with status 1 unless the property holds: transversal or tangential")
      ->check(CLI::IsMember({"transversal", "tangential"}));
  add_symbolic_timeout(check, o);
  return check;
}

CLI::App* add_generate(CLI::App& app, Options& o) {
  CLI::App* generate = add_model_command(app, "generate",
                                         "Emit the controller code NAME.hpp and NAME.cpp "
                                         "(C++17, allocation-free, dependency-free)",
                                         o);
  add_output_options(generate, o,
                     "Replace the output folder even if it holds files pfgen did not generate");
  generate
      ->add_option("--scalar", o.scalar,
                   "Scalar type of the emitted code: double (default) or float")
      ->check(CLI::IsMember({"double", "float"}));
  generate
      ->add_flag("--tests{gtest}", o.tests,
                 "Also write NAME_test.cpp, a self-test of the emitted code: --tests (or "
                 "--tests=gtest) for GoogleTest, --tests=plain for a main() without it")
      ->check(CLI::IsMember({"gtest", "plain"}))
      ->option_text("[=gtest|plain]");
  generate->add_option("--depfile", o.depfile,
                       "Also write FILE, a Make-format list of every file the controller was "
                       "generated from (the model, its URDF, its waypoint CSV), for build "
                       "systems (CMake's DEPFILE)");
  return generate;
}

CLI::App* add_report(CLI::App& app, Options& o) {
  CLI::App* report = add_model_command(app, "report",
                                       "Write a Markdown report of the derivation (LaTeX math) "
                                       "and the singularity map (PNG) into a folder",
                                       o);
  add_output_options(report, o, "Replace the output folder even if it holds other files");
  report->add_option("--grid", o.grid, "Points per side of the singularity map (default 81)")
      ->check(CLI::Range(5, 1001));
  add_symbolic_timeout(report, o);
  return report;
}

CLI::App* add_beam(CLI::App& app, Options& o) {
  CLI::App* beam = app.add_subcommand("beam",
                                      "Print the assumed-modes constants of a clamped-free beam "
                                      "((5.3), (5.8)) as model parameters");
  beam->add_option("--length", o.beam_length,
                   "Beam length l in metres (a number or an expression such as 0.5 or 1/3)")
      ->required();
  beam->add_option("--modes", o.beam_modes, "Number of modes (default 3)")
      ->check(CLI::Range(1, 20));
  beam->add_option("--first-index", o.first_index,
                   "Index of the first mode's coordinate (default 4, as in q4)")
      ->check(CLI::Range(0, kMaxBeamIndex));
  return beam;
}

CLI::App* add_init(CLI::App& app, Options& o) {
  CLI::App* init = app.add_subcommand(
      "init",
      "Write a starter model for a robot from its URDF: the tip on a circle, from a "
      "configuration inside the joint limits, that passes `pfgen check` as written");
  init->add_option("--urdf", o.init.urdf, "The robot's URDF file")->required();
  init->add_option("--tip", o.init.tip, "The chain's last link (its origin is the output)")
      ->required();
  init->add_option("--base", o.init.base, "The chain's first link (default: the URDF's root)");
  init->add_option("-o,--output", o.init.output, "The model file to write")->required();
  init->add_flag("--force", o.init.force, "Replace the model file if it exists");
  return init;
}

// CLI11's help, with flag defaults ("--tests{gtest}") left out of option names: the option's
// text says what it takes.
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_option_name(const CLI::Option* opt, bool is_positional) const override {
    std::string name = CLI::Formatter::make_option_name(opt, is_positional);
    for (std::size_t open = name.find('{'); open != std::string::npos; open = name.find('{')) {
      const std::size_t close = name.find('}', open);
      if (close == std::string::npos) break;
      name.erase(open, close - open + 1);
    }
    return name;
  }
};

// Parses the command line into `o`; an exit status when that is all (help, version, an
// option error), otherwise nullopt.
std::optional<int> parse_command_line(int argc, const char* const* argv, Options& o,
                                      std::ostream& out, std::ostream& err) {
  CLI::App app{
      "pfgen: path-following controller generator for mechanical systems "
      "(transverse feedback linearization)",
      "pfgen"};
  app.set_version_flag("--version", std::string("pfgen ") + PFGEN_VERSION);
  app.formatter(std::make_shared<HelpFormatter>());
  app.require_subcommand(1);
  const std::vector<std::pair<Options::Command, CLI::App*>> commands = {
      {Options::Command::eval, add_eval(app, o)},
      {Options::Command::check, add_check(app, o)},
      {Options::Command::generate, add_generate(app, o)},
      {Options::Command::report, add_report(app, o)},
      {Options::Command::beam, add_beam(app, o)},
      {Options::Command::init, add_init(app, o)}};
  for (const auto& [command, sub] : commands) {
    if (command != Options::Command::beam && command != Options::Command::init)
      add_budget_options(sub, o.budget);
    // One meaning everywhere: stdout keeps the command's result; errors are always printed.
    sub->add_flag("-q,--quiet", o.quiet,
                  "No progress, notes, warnings or closing summary on stderr (errors still "
                  "are)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    // "Usage: pfgen check ...", the command as it is typed.
    out << (app.get_subcommands().empty() ? app.help()
                                          : app.get_subcommands().front()->help("pfgen"));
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
  for (const auto& [command, sub] : commands) {
    if (sub->parsed()) o.command = command;
  }
  o.tests_given = o.command == Options::Command::generate &&
                  app.get_subcommand("generate")->count("--tests") > 0;
  return std::nullopt;
}

int run_beam(const Options& o, std::ostream& out, std::ostream& err) {
  double length = 0.0;
  std::vector<BeamMode> modes;
  try {
    length = parse_number(o.beam_length, "--length");
    if (!(length > 0.0)) throw OptionError{"--length must be positive"};
    modes = clamped_free_modes(length, o.beam_modes);
    for (const BeamMode& m : modes) {
      // None of them is 0 for a real beam: 0, a subnormal or inf means double ran out.
      if (!std::isnormal(m.tip) || !std::isnormal(m.integral) || !std::isnormal(m.moment) ||
          !std::isnormal(m.k * length)) {
        throw OptionError{fmt::format("--length {} gives mode constants beyond the range of double",
                                      o.beam_length)};
      }
    }
  } catch (const OptionError& e) {
    err << "pfgen: error: " << display_text(e.message) << "\n";
    return kExitBadInput;
  }
  out << fmt::format(
      "# Clamped-free beam, l = {} m, normalized so that int_0^l phi_j^2 da = 1 (pfgen beam)\n",
      length);
  int j = o.first_index;
  for (const BeamMode& m : modes) {
    out << fmt::format("phi{0}l = {1:.15g}   # phi_{0}(l), k l = {2:.12g}\n", j, m.tip,
                       m.k * length);
    out << fmt::format("Phi{0} = {1:.15g}\n", j, m.integral);
    out << fmt::format("Phi{0}a = {1:.15g}\n", j, m.moment);
    ++j;
  }
  return kExitOk;
}

// ---- in the child: the work that derives ---------------------------------------------------

int derived_eval(const Options& o, const Derivation& d, Evaluator& evaluator, std::ostream& cout,
                 std::ostream& cerr) {
  const auto overrides = parse_overrides(o.params, d.model);
  try {
    evaluator.set_parameters(d.model.parameter_values(overrides));
  } catch (const std::exception& e) {
    // A parameter defined from an overridden one overflows (--param M=1e308).
    throw OptionError{
        fmt::format("--param: the parameters defined from the given values cannot "
                    "be evaluated: {}",
                    e.what())};
  }
  const Eigen::VectorXd q = parse_vector(o.q_text, d.model.dof(), "--q");
  const Eigen::VectorXd dq = o.dq_text.empty()
                                 ? Eigen::VectorXd::Zero(static_cast<long>(d.model.dof()))
                                 : parse_vector(o.dq_text, d.model.dof(), "--dq");
  const Evaluation e = evaluator.evaluate(q, dq);
  cout << eval_json(e);
  if (all_finite(e)) return kExitOk;
  if (!o.quiet) {
    cerr << o.shown_model() << ": warning: some quantities are not finite at this state"
         << (e.mass_singular ? " (the mass matrix is singular)" : "") << "; printed as null\n";
  }
  return kExitPropertyFails;
}

CheckOptions check_options(const Options& o) {
  CheckOptions options;
  options.symbolic_timeout_seconds = o.symbolic_timeout;
  options.memory_mib = o.budget.memory_mib;
  return options;
}

// Whether the property `check --require` names holds.
bool required_property_holds(const Options& o, const CheckReport& report, std::ostream& cerr) {
  const bool tangential = o.require == "tangential";
  bool holds = report.relative_degree &&
               (tangential ? report.tangential_feasible && report.inputs >= report.outputs
                           : report.transversal_feasible);
  const SymbolicCondition& c = tangential ? report.condition_3_26 : report.condition_3_15;
  if (report.along_path) {
    // A path the robot can only follow beyond its joint limits is not followed; a model
    // whose damping adds energy is not a robot.
    return holds && report.along_path->joint_limits_ok && report.along_path->dissipation_ok &&
           (tangential ? report.along_path->tangential_ok : report.along_path->transversal_ok);
  }
  if (!o.quiet) {
    cerr << o.shown_model() << ": note: " << report.along_path_note
         << "; --require decided from the counts and the symbolic condition only\n";
  }
  return holds && c.applies && !c.identically_zero;
}

int derived_check(const Options& o, const Derivation& d, const Evaluator& evaluator,
                  std::ostream& cout, std::ostream& cerr) {
  const CheckReport report =
      check_model(d.model, d.mechanics, d.control, evaluator, check_options(o));
  cout << (o.json ? check_json(report) : check_text(d.model, report));
  if (o.require.empty() || required_property_holds(o, report, cerr)) return kExitOk;
  cerr << o.shown_model() << ": error: required property '" << o.require << "' does not hold\n";
  return kExitPropertyFails;
}

int derived_report(const Options& o, const Derivation& d, const Evaluator& evaluator,
                   DerivedOutput& result) {
  const CheckReport checked =
      check_model(d.model, d.mechanics, d.control, evaluator, check_options(o));
  std::optional<SingularityMap> map;
  if (d.model.set_dimension() == 2 && checked.along_path) {
    map = set_singularity_map(d.model, *checked.along_path);  // over the set's parameters
  } else if (d.model.set_dimension() == 1 && d.model.has_curve() && !d.model.seed.empty()) {
    announce_stage("computing the singularity map");
    map = compute_singularity_map(d.model, evaluator, o.grid);
  }
  if (map) {
    result.report.emplace_back("map.dat", map_data(*map));
    result.report.emplace_back("path.dat", map_path_data(*map));
    result.report.emplace_back("singularity_map.gp",
                               map_script(*map, d.model.name, "singularity_map.png"));
  }
  result.report.emplace_back(d.model.name + ".md",
                             report_markdown(d, evaluator, checked, map, PFGEN_VERSION));
  return kExitOk;
}

void print_warnings(const Options& o, const std::vector<Diagnostic>& warnings, std::ostream& cerr) {
  if (o.quiet) return;
  for (const Diagnostic& w : warnings) cerr << format_diagnostic(o.model_path, w, "warning");
}

// The subcommand's work, in the child; its exit status. Errors are reported on `cerr`.
int derive(const Options& o, std::ostream& cout, std::ostream& cerr, DerivedOutput& result) {
  StageTimes times;
  // Progress of a generation once it has taken a second (stage and elapsed time); eval and
  // check print nothing that depends on timing.
  bool reporting = false;
  const ProgressFn progress = [&](const std::string& stage, double elapsed) {
    if (o.command != Options::Command::generate || o.quiet || (!reporting && elapsed < 1.0)) {
      return;
    }
    reporting = true;
    cerr << fmt::format("pfgen: {} done, {:.2f} s\n", stage, elapsed);
  };
  try {
    if (o.command == Options::Command::generate) {
      EmitOptions options;
      options.use_float = o.scalar == "float";
      options.generator_version = PFGEN_VERSION;
      if (o.tests_given) options.tests = o.tests == "plain" ? SelfTest::plain : SelfTest::gtest;
      std::vector<Diagnostic> warnings;
      result.files = generate_from_file(o.model_path, options, times, progress, o.budget, &warnings,
                                        &result.inputs);
      print_warnings(o, warnings, cerr);
      return kExitOk;
    }
    const Derivation d = derive_from_file(o.model_path, o.budget, times, progress);
    print_warnings(o, d.model.warnings, cerr);
    // Lowering for evaluation may meet a number double cannot hold: the model's error.
    try {
      announce_stage("preparing the numeric evaluation");
      Evaluator evaluator(d.model, d.mechanics, d.control);
      switch (o.command) {
        case Options::Command::eval:
          return derived_eval(o, d, evaluator, cout, cerr);
        case Options::Command::report:
          return derived_report(o, d, evaluator, result);
        default:
          return derived_check(o, d, evaluator, cout, cerr);
      }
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
    cerr << o.shown_model() << ": " << e.what() << "\n";
    return kExitInternal;
  } catch (const std::exception& e) {
    // GiNaC or CLN refusing an operation on this model's expressions.
    cerr << o.shown_model() << ": error: the model's expressions cannot be derived: " << e.what()
         << "\n";
  }
  return kExitBadInput;
}

// ---- in the parent: writing what the child derived --------------------------------------

int write_report_folder(const Options& o, const DerivedOutput& derived, std::ostream& err) {
  try {
    const ReportWritten written = write_report(derived.report, o.output_dir, o.force);
    if (!written.warning.empty()) {
      err << "pfgen: warning: " << display_text(written.warning) << "\n";
    }
    if (!o.quiet || !written.drawn) {
      const char* map =
          derived.report.size() == 1 ? ""
          : written.drawn            ? " and singularity_map.png"
                          : " (gnuplot could not draw singularity_map.png; run singularity_map.gp)";
      err << "pfgen: wrote " << o.shown_output() << "/" << derived.report.back().first << map
          << "\n";
    }
  } catch (const std::exception& e) {
    err << "pfgen: error: cannot write " << o.shown_output() << ": " << display_text(e.what())
        << "\n";
    return kExitBadInput;
  }
  return kExitOk;
}

// A path in a Make rule: spaces, '#' and '$' escaped as GNU Make and Ninja read them.
std::string make_path(const std::string& path) {
  std::string out;
  for (const char c : path) {
    if (c == ' ' || c == '#') out += '\\';
    if (c == '$') out += '$';
    out += c;
  }
  return out;
}

// OUTPUTS: INPUTS into FILE.tmp, before the folder is written: a depfile that cannot be
// written stops the run with nothing written. It is renamed into place after the folder.
bool prepare_depfile(const Options& o, const DerivedOutput& derived, std::ostream& err) {
  const std::string name = model_name_of(derived.files);
  const std::filesystem::path dir = std::filesystem::absolute(o.output_dir);
  std::string rule;
  for (const char* suffix : {".hpp", ".cpp", "_test.cpp"}) {
    if (std::string(suffix) == "_test.cpp" && derived.files.test.empty()) continue;
    rule += (rule.empty() ? "" : " ") + make_path((dir / (name + suffix)).string());
  }
  rule += ":";
  for (const std::string& file : derived.inputs) {
    rule += " " + make_path(std::filesystem::absolute(file).lexically_normal().string());
  }
  rule += "\n";
  std::ofstream out(o.depfile + ".tmp", std::ios::binary | std::ios::trunc);
  out << rule;
  if (!out) {
    std::error_code ec;
    std::filesystem::remove(o.depfile + ".tmp", ec);
    err << "pfgen: error: cannot write the depfile " << display_text(o.depfile) << "\n";
    return false;
  }
  return true;
}

bool commit_depfile(const Options& o, std::ostream& err) {
  std::error_code ec;
  std::filesystem::rename(o.depfile + ".tmp", o.depfile, ec);
  if (!ec) return true;
  std::filesystem::remove(o.depfile + ".tmp", ec);
  err << "pfgen: error: cannot write the depfile " << display_text(o.depfile) << "\n";
  return false;
}

int write_generated_folder(const Options& o, const DerivedOutput& derived, std::ostream& err) {
  if (!o.depfile.empty() && !prepare_depfile(o, derived, err)) return kExitBadInput;
  try {
    const std::string warning = write_files(derived.files, o.output_dir, o.force);
    if (!warning.empty()) err << "pfgen: warning: " << display_text(warning) << "\n";
  } catch (const OptionError& e) {
    err << "pfgen: error: " << display_text(e.message) << "\n";
    std::error_code ec;
    if (!o.depfile.empty()) std::filesystem::remove(o.depfile + ".tmp", ec);
    return kExitBadInput;
  }
  if (!o.depfile.empty() && !commit_depfile(o, err)) return kExitBadInput;
  if (!o.quiet) {
    const std::string name = model_name_of(derived.files);
    err << "pfgen: wrote " << o.shown_output() << "/" << name << ".hpp"
        << (derived.files.test.empty() ? " and " + name + ".cpp"
                                       : ", " + name + ".cpp and " + name + "_test.cpp")
        << "\n";
  }
  return kExitOk;
}

}  // namespace

int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  Options o;
  if (const auto status = parse_command_line(argc, argv, o, out, err)) return *status;
  if (o.command == Options::Command::beam) return run_beam(o, out, err);
  if (o.command == Options::Command::init) {
    o.init.quiet = o.quiet;
    return run_init(o.init, out, err);
  }

  // The child keeps a hostile model from hanging pfgen or taking the machine's memory, and
  // keeps an interrupted generation from writing anything: the parent writes the files.
  DerivedOutput derived;
  const ChildResult child = run_in_child(
      {o.budget.seconds, o.budget.memory_mib},
      [&](std::ostream& live) {
        DerivedOutput d;
        std::ostringstream child_out;
        d.status = derive(o, child_out, live, d);
        d.out = child_out.str();
        return serialize(d);
      },
      err);
  if (child.outcome != ChildOutcome::finished || !deserialize(child.output, derived)) {
    err << budget_failure(o.shown_model(), child, o.budget);
    // A child that died (a signal) or answered nothing readable is pfgen's own fault.
    const bool ours =
        child.outcome == ChildOutcome::died || child.outcome == ChildOutcome::finished;
    return ours ? kExitInternal : kExitBadInput;
  }
  out << derived.out;
  if (derived.status != kExitOk) return derived.status;
  if (o.command == Options::Command::report) return write_report_folder(o, derived, err);
  if (o.command == Options::Command::generate) return write_generated_folder(o, derived, err);
  return kExitOk;
}

}  // namespace pfgen
