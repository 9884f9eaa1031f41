#include "scenario_loader.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "pfgen/common/text_safety.hpp"
#include "pfgen/runtime/lqr.hpp"

namespace pfgen::pfsim {
namespace {

constexpr double kMaxSteps = 1e8;

struct Context {
  std::string file;
  std::vector<std::string> errors;
  void error(const toml::source_region& r, const std::string& message) {
    errors.push_back(
        fmt::format("{}:{}:{}: error: {}", file, r.begin.line, r.begin.column, message));
  }
  void error(const std::string& message) {
    errors.push_back(fmt::format("{}: error: {}", file, message));
  }
};

toml::table parse(const std::string& path, Context& ctx) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError{fmt::format("{}: error: cannot open scenario file\n", path)};
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return toml::parse(text.str(), path);
  } catch (const toml::parse_error& e) {
    ctx.error(e.source(), std::string(e.description()));
    throw ScenarioError{ctx.errors.front() + "\n"};
  }
}

void check_keys(Context& ctx, const toml::table& t, const std::string& where,
                std::initializer_list<const char*> allowed) {
  for (auto&& entry : t) {
    const toml::key& k = entry.first;  // a lambda may not capture a structured binding (C++17)
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k.str() == a; })) {
      ctx.error(k.source(), fmt::format("unknown key \"{}\" in {}", display_text(k.str()), where));
    }
  }
}

double number(Context& ctx, const toml::table& t, const char* key, const std::string& where,
              double fallback, bool required = false) {
  const toml::node* n = t.get(key);
  if (n == nullptr) {
    if (required) ctx.error(t.source(), fmt::format("missing {}.{}", where, key));
    return fallback;
  }
  if (n->is_integer()) return static_cast<double>(n->as_integer()->get());
  if (n->is_floating_point() && std::isfinite(n->as_floating_point()->get()))
    return n->as_floating_point()->get();
  ctx.error(n->source(), fmt::format("{}.{} must be a finite number", where, key));
  return fallback;
}

std::vector<double> numbers(Context& ctx, const toml::node* n, const std::string& where,
                            long expected) {
  std::vector<double> v;
  if (n == nullptr) return v;
  if (!n->is_array()) {
    ctx.error(n->source(), fmt::format("{} must be an array of numbers", where));
    return v;
  }
  bool bad = false;  // an entry's error is the one to report, not the count
  for (auto&& e : *n->as_array()) {
    if (e.is_integer()) {
      v.push_back(static_cast<double>(e.as_integer()->get()));
    } else if (e.is_floating_point() && std::isfinite(e.as_floating_point()->get())) {
      v.push_back(e.as_floating_point()->get());
    } else {
      ctx.error(e.source(), fmt::format("{} must contain finite numbers", where));
      bad = true;
    }
  }
  if (!bad && expected >= 0 && static_cast<long>(v.size()) != expected) {
    ctx.error(n->source(), fmt::format("{} needs {} values, has {}", where, expected, v.size()));
  }
  return v;
}

// A number that must satisfy `ok` (described by `rule`, "> 0"), positioned at its key.
double checked(Context& ctx, const toml::table& t, const char* key, const std::string& where,
               double fallback, bool required, bool (*ok)(double), const char* rule) {
  const double v = number(ctx, t, key, where, fallback, required);
  const toml::node* n = t.get(key);
  if (n != nullptr && (n->is_integer() || n->is_floating_point()) && std::isfinite(v) && !ok(v))
    ctx.error(n->source(), fmt::format("{}.{} must be {} (is {})", where, key, rule, v));
  return v;
}
bool positive(double v) {
  return v > 0;
}
bool non_negative(double v) {
  return v >= 0;
}

double positive_number(Context& ctx, const toml::table& t, const char* key,
                       const std::string& where, double fallback, bool required = false) {
  return checked(ctx, t, key, where, fallback, required, positive, "> 0");
}
double non_negative_number(Context& ctx, const toml::table& t, const char* key,
                           const std::string& where, double fallback, bool required = false) {
  return checked(ctx, t, key, where, fallback, required, non_negative, ">= 0");
}

std::vector<int> indices(Context& ctx, const toml::node* n, const std::string& where, int dof) {
  std::vector<int> out;
  for (double d : numbers(ctx, n, where, -1)) {
    if (d != std::floor(d) || d < 0 || d >= dof) {
      ctx.error(n->source(),
                fmt::format("{} holds coordinate indices from 0 to {}", where, dof - 1));
      break;
    }
    out.push_back(static_cast<int>(d));
  }
  return out;
}

const toml::table* subtable(Context& ctx, const toml::table& t, const char* key,
                            const std::string& where) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return nullptr;
  if (!n->is_table()) {
    ctx.error(n->source(), fmt::format("{}.{} must be a table", where, key));
    return nullptr;
  }
  return n->as_table();
}

}  // namespace

std::vector<std::string> scenario_names(const std::string& path) {
  Context ctx{path, {}};
  const toml::table root = parse(path, ctx);
  std::vector<std::pair<toml::source_position, std::string>> names;
  for (auto&& [k, v] : root) {
    if (v.is_table()) names.emplace_back(k.source().begin, display_text(k.str()));
  }
  std::sort(names.begin(), names.end(), [](const auto& a, const auto& b) {
    return a.first.line != b.first.line ? a.first.line < b.first.line
                                        : a.first.column < b.first.column;
  });
  std::vector<std::string> out;
  for (const auto& n : names) out.push_back(n.second);
  return out;
}

namespace {

// duration, step, settle, integrator
void load_timing(Context& ctx, const toml::table& t, const std::string& where,
                 const ModelShape& shape, runtime::Scenario& s) {
  (void)shape;
  s.duration = positive_number(ctx, t, "duration", where, 1.0, true);
  s.step = positive_number(ctx, t, "step", where, 0.002);
  s.settle = non_negative_number(ctx, t, "settle", where, 0.0);
  const toml::node* step = t.get("step");
  const toml::source_region at = step != nullptr ? step->source() : t.source();
  if (s.step > 0 && s.duration > 0 && s.step > s.duration) {
    ctx.error(at, fmt::format("{}.step = {} s is longer than the duration {} s: not one step "
                              "would be taken",
                              where, s.step, s.duration));
  } else if (s.step > 0 && s.duration / s.step > kMaxSteps) {
    ctx.error(at, fmt::format("{} would take {:.3g} steps; at most {:.0e} are allowed", where,
                              s.duration / s.step, kMaxSteps));
  } else if (s.step > 0 && s.duration > 0 &&
             std::abs(s.duration / s.step - std::round(s.duration / s.step)) >
                 1e-9 * (s.duration / s.step)) {
    // A fixed step: the run ends at the duration only when the steps fill it.
    ctx.error(at, fmt::format("{}.step = {} s does not divide the duration {} s ({:.6g} steps)",
                              where, s.step, s.duration, s.duration / s.step));
  }
  if (s.settle > s.duration && s.duration > 0) {
    ctx.error(t.get("settle")->source(),
              fmt::format("{}.settle = {} s is beyond the duration {} s: nothing would be measured",
                          where, s.settle, s.duration));
  }
  const toml::node* kind = t.get("integrator");
  const std::string integrator =
      kind == nullptr ? "rk4" : (kind->is_string() ? kind->as_string()->get() : "?");
  if (integrator == "rk4") {
    s.integrator = runtime::Integrator::kRk4;
  } else if (integrator == "dopri5") {
    s.integrator = runtime::Integrator::kDormandPrince;
  } else {
    ctx.error(t["integrator"].node()->source(),
              fmt::format("{}.integrator must be \"rk4\" or \"dopri5\"", where));
  }
}

// Where the run starts: on the path (start) or at q0, dq0.
void load_start(Context& ctx, const toml::table& t, const std::string& where,
                const ModelShape& shape, runtime::Scenario& s) {
  if (const toml::table* start = subtable(ctx, t, "start", where)) {
    check_keys(ctx, *start, where + ".start", {"theta", "speed", "offset", "seed", "hold"});
    s.start_source =
        fmt::format("{}:{}:{}", ctx.file, start->source().begin.line, start->source().begin.column);
    for (const char* explicit_state : {"q0", "dq0"}) {
      if (const toml::node* n = t.get(explicit_state)) {
        ctx.error(n->source(), fmt::format("{}.{} and {}.start exclude each other (start places "
                                           "the run on the path)",
                                           where, explicit_state, where));
      }
    }
    if (shape.set_dimension == 1) {
      s.start_theta = number(ctx, *start, "theta", where + ".start", 0.0, true);
      s.start_speed = number(ctx, *start, "speed", where + ".start", 0.0);
    } else {
      // A set (docs/sets.md): its c parameters and their rates.
      const toml::node* theta = start->get("theta");
      if (theta == nullptr)
        ctx.error(start->source(), fmt::format("missing {}.start.theta", where));
      s.start_parameters = numbers(ctx, theta, where + ".start.theta (one value per set parameter)",
                                   shape.set_dimension);
      s.start_theta = s.start_parameters.empty() ? 0.0 : s.start_parameters[0];
      s.start_rates =
          numbers(ctx, start->get("speed"), where + ".start.speed (one rate per set parameter)",
                  shape.set_dimension);
    }
    s.start_offset = numbers(ctx, start->get("offset"), where + ".start.offset", shape.outputs);
    s.ik_seed = numbers(ctx, start->get("seed"), where + ".start.seed", shape.dof);
    s.hold = indices(ctx, start->get("hold"), where + ".start.hold", shape.dof);
  } else {
    s.q0 = numbers(ctx, t.get("q0"), where + ".q0", shape.dof);
    s.dq0 = numbers(ctx, t.get("dq0"), where + ".dq0", shape.dof);
    if (s.q0.empty())
      ctx.error(t.source(), fmt::format("{} needs start = {{theta = ...}} or q0 and dq0", where));
    if (s.dq0.empty()) s.dq0.assign(static_cast<std::size_t>(shape.dof), 0.0);
  }
}

// The transversal law (4.16).
void load_transversal(Context& ctx, const toml::table& t, const std::string& where,
                      const ModelShape& shape, runtime::Scenario& s) {
  // Transversal law (4.16): explicit PID gains, or LQR weights (section 4.3.3).
  const int rows = shape.outputs - shape.set_dimension;  // lambda's components, p - c
  if (const toml::table* tr = subtable(ctx, t, "transversal", where)) {
    check_keys(ctx, *tr, where + ".transversal", {"kp", "kd", "ki", "lqr", "integral_limit"});
    const double limit =
        positive_number(ctx, *tr, "integral_limit", where + ".transversal", INFINITY);
    if (const toml::table* lqr = subtable(ctx, *tr, "lqr", where + ".transversal")) {
      check_keys(ctx, *lqr, where + ".transversal.lqr",
                 {"position", "velocity", "integral", "effort"});
      const std::string w = where + ".transversal.lqr";
      // Q = diag(position, velocity, integral) >= 0 with the position and the integral
      // weighted (else their modes are undetectable and no gain stabilizes), R = effort > 0.
      const double qp = positive_number(ctx, *lqr, "position", w, 1, true);
      const double qv = non_negative_number(ctx, *lqr, "velocity", w, 1, true);
      const double qi = positive_number(ctx, *lqr, "integral", w, 1, true);
      const double r = positive_number(ctx, *lqr, "effort", w, 1, true);
      if (qp > 0 && qv >= 0 && qi > 0 && r > 0) {
        try {
          const auto g = runtime::pid_lqr(qp, qv, qi, r);
          s.transversal.assign(static_cast<std::size_t>(rows),
                               runtime::PidGains{g.kp, g.kd, g.ki, limit});
        } catch (const std::exception& e) {
          ctx.error(lqr->source(), fmt::format("{}: no gains for these weights ({})", w, e.what()));
        }
      }
    } else {
      const std::string w = where + ".transversal";
      const auto kp = numbers(ctx, tr->get("kp"), w + ".kp", rows);
      const auto kd = numbers(ctx, tr->get("kd"), w + ".kd", rows);
      const auto ki = numbers(ctx, tr->get("ki"), w + ".ki", rows);
      if (rows > 0 && (kp.empty() || kd.empty()))
        ctx.error(tr->source(), fmt::format("{} needs kp and kd (and ki), or lqr", w));
      for (int i = 0; i < rows && i < static_cast<int>(std::min(kp.size(), kd.size())); ++i) {
        const auto k = static_cast<std::size_t>(i);
        const runtime::PidGains g{kp[k], kd[k], ki.size() > k ? ki[k] : 0.0, limit};
        // The loop of lambda_i under (4.16), s^3 + kd s^2 + kp s + ki, is stable iff kp > 0,
        // kd > 0, ki >= 0 and kd kp > ki (Routh-Hurwitz).
        if (!(g.kp > 0 && g.kd > 0 && g.ki >= 0 && g.kd * g.kp > g.ki)) {
          ctx.error(tr->source(),
                    fmt::format("{}: gains kp = {}, kd = {}, ki = {} of lambda_{} are not stable "
                                "(s^3 + kd s^2 + kp s + ki needs kp > 0, kd > 0, ki >= 0 and "
                                "kd kp > ki)",
                                w, g.kp, g.kd, g.ki, i + 1));
        }
        s.transversal.push_back(g);
      }
    }
  } else {
    ctx.error(t.source(), fmt::format("{} needs a transversal law", where));
  }
}

// One tangential law (4.17) and its reference, from the table `tg` at `w` (its keys checked
// unless the caller did).
void check_law_keys(Context& ctx, const toml::table& tg, const std::string& w) {
  check_keys(ctx, tg, w, {"mode", "kp", "kd", "lqr", "reference"});
}
runtime::TangentialLaw load_law(Context& ctx, const toml::table& tg, const std::string& w,
                                bool keys_checked = false, bool on_set = false) {
  runtime::TangentialLaw law;
  if (!keys_checked) check_law_keys(ctx, tg, w);
  const std::string mode = tg.get("mode") ? tg["mode"].value_or(std::string("?")) : "speed";
  if (mode != "speed" && mode != "position")
    ctx.error(tg.source(), w + ".mode must be \"speed\" or \"position\"");
  law.mode =
      mode == "position" ? runtime::TangentialMode::kPosition : runtime::TangentialMode::kSpeed;
  if (const toml::table* lqr = subtable(ctx, tg, "lqr", w)) {
    check_keys(ctx, *lqr, w + ".lqr", {"position", "velocity", "effort"});
    const double effort = positive_number(ctx, *lqr, "effort", w + ".lqr", 1, true);
    if (law.mode == runtime::TangentialMode::kPosition) {
      const double qp = positive_number(ctx, *lqr, "position", w + ".lqr", 1, true);
      const double qv = non_negative_number(ctx, *lqr, "velocity", w + ".lqr", 1, true);
      if (qp > 0 && qv >= 0 && effort > 0) {
        try {
          const auto g = runtime::pd_lqr(qp, qv, effort);
          law.k_position = g.kp;
          law.k_speed = g.kd;
        } catch (const std::exception& e) {
          ctx.error(lqr->source(),
                    fmt::format("{}.lqr: no gains for these weights ({})", w, e.what()));
        }
      }
    } else {
      // e' = v for the speed error: k = sqrt(q / r).
      const double qv = positive_number(ctx, *lqr, "velocity", w + ".lqr", 1, true);
      if (qv > 0 && effort > 0) law.k_speed = std::sqrt(qv / effort);
    }
  } else if (law.mode == runtime::TangentialMode::kPosition) {
    // e'' = -kp e - kd e' is stable iff kp, kd > 0.
    law.k_position = positive_number(ctx, tg, "kp", w, 0.0, true);
    law.k_speed = positive_number(ctx, tg, "kd", w, 0.0, true);
  } else {
    if (const toml::node* kp = tg.get("kp")) {
      ctx.error(kp->source(),
                w + ".kp has no use in mode \"speed\" (its law is v = -kd (eta2 - reference))");
    }
    law.k_speed = positive_number(ctx, tg, "kd", w, 0.0, true);
  }
  std::vector<std::pair<double, double>> steps;
  if (const toml::node* r = tg.get("reference")) {
    if (r->is_integer() || r->is_floating_point()) {
      steps.emplace_back(0.0, number(ctx, tg, "reference", w, 0.0));
    } else if (r->is_array()) {
      for (auto&& e : *r->as_array()) {
        const auto pair = numbers(ctx, &e, w + ".reference entry [time, value]", 2);
        if (pair.size() != 2) continue;
        if (!steps.empty() && !(pair[0] > steps.back().first)) {
          ctx.error(e.source(), fmt::format("{}.reference: the times must increase ({} after {})",
                                            w, pair[0], steps.back().first));
        }
        steps.emplace_back(pair[0], pair[1]);
      }
    } else {
      ctx.error(r->source(), w + ".reference must be a number or [[time, value], ...]");
    }
  }
  if (steps.empty() && law.mode == runtime::TangentialMode::kPosition)
    ctx.error(tg.source(), "missing " + w + ".reference (the position " +
                               (on_set ? "of this component of pi" : "along the path") +
                               " to hold)");
  law.reference = runtime::PiecewiseConstant(steps);
  return law;
}

// A raster (boustrophedon) over pi_1, pi_2 as speed references: `lines` lines of `width`
// along pi_1 at `speed`, alternately forwards and back, each followed by a step of
// `spacing` along pi_2; then at rest. From where the run starts (the references are
// rates: each segment's length is its time times the speed, the law's lag cancelling
// between the start and the stop of a segment).
void raster_references(double width, double spacing, int lines, double speed,
                       std::vector<std::pair<double, double>>& first,
                       std::vector<std::pair<double, double>>& second) {
  double t = 0.0;
  for (int line = 0; line < lines; ++line) {
    first.emplace_back(t, line % 2 == 0 ? speed : -speed);
    second.emplace_back(t, 0.0);
    t += width / speed;
    if (line + 1 == lines) break;
    first.emplace_back(t, 0.0);
    second.emplace_back(t, speed);
    t += spacing / speed;
  }
  first.emplace_back(t, 0.0);
  second.emplace_back(t, 0.0);
}

// tangential.field on a set (docs/sets.md): a spiral (a velocity field of pi) or a raster
// (piecewise speed references), with the gains of a speed law (kd, or lqr.velocity).
void load_field(Context& ctx, const toml::table& tg, const std::string& w, const ModelShape& shape,
                runtime::Scenario& s) {
  check_keys(ctx, tg, w, {"field", "kd", "lqr"});
  runtime::TangentialLaw law;  // speed mode
  if (const toml::table* lqr = subtable(ctx, tg, "lqr", w)) {
    check_keys(ctx, *lqr, w + ".lqr", {"velocity", "effort"});
    const double qv = positive_number(ctx, *lqr, "velocity", w + ".lqr", 1, true);
    const double effort = positive_number(ctx, *lqr, "effort", w + ".lqr", 1, true);
    if (qv > 0 && effort > 0) law.k_speed = std::sqrt(qv / effort);
  } else {
    law.k_speed = positive_number(ctx, tg, "kd", w, 0.0, true);
  }
  s.tangential.assign(static_cast<std::size_t>(shape.set_dimension), law);
  const toml::table* f = subtable(ctx, tg, "field", w);
  if (f == nullptr) return;
  const std::string fw = w + ".field";
  const std::string kind = (*f)["kind"].value_or(std::string("?"));
  const double speed = positive_number(ctx, *f, "speed", fw, 0.0, true);
  if (kind == "spiral") {
    check_keys(ctx, *f, fw, {"kind", "centre", "pitch", "speed"});
    s.field.kind = runtime::VelocityField::Kind::kSpiral;
    s.field.speed = speed;
    s.field.pitch = positive_number(ctx, *f, "pitch", fw, 0.0, true);
    const auto centre = numbers(ctx, f->get("centre"), fw + ".centre", 2);
    if (f->get("centre") == nullptr) ctx.error(f->source(), "missing " + fw + ".centre");
    for (std::size_t k = 0; k < centre.size() && k < 2; ++k) s.field.centre[k] = centre[k];
  } else if (kind == "raster") {
    check_keys(ctx, *f, fw, {"kind", "width", "spacing", "lines", "speed"});
    const double width = positive_number(ctx, *f, "width", fw, 0.0, true);
    const double spacing = positive_number(ctx, *f, "spacing", fw, 0.0, true);
    const double lines = positive_number(ctx, *f, "lines", fw, 1.0, true);
    if (f->get("lines") != nullptr && (lines != std::floor(lines) || lines > 1e4)) {
      ctx.error(f->get("lines")->source(),
                fmt::format("{}.lines must be a whole number from 1 to 10000 (is {})", fw, lines));
    } else if (width > 0 && spacing > 0 && speed > 0) {
      std::vector<std::pair<double, double>> first, second;
      raster_references(width, spacing, static_cast<int>(lines), speed, first, second);
      s.tangential[0].reference = runtime::PiecewiseConstant(first);
      s.tangential[1].reference = runtime::PiecewiseConstant(second);
    }
  } else {
    ctx.error(f->source(), fw + ".kind must be \"spiral\" or \"raster\"");
  }
}

// The tangential law (4.17) and its reference: one table on a path; on a set of dimension
// c, an array of c such tables (one per component of pi) or a table with a field.
void load_tangential(Context& ctx, const toml::table& t, const std::string& where,
                     const ModelShape& shape, runtime::Scenario& s) {
  const toml::node* n = t.get("tangential");
  if (n == nullptr) return;
  const std::string w = where + ".tangential";
  const int c = shape.set_dimension;
  const toml::array* laws = c > 1 ? n->as_array() : nullptr;
  if (laws == nullptr && !n->is_table()) {
    ctx.error(n->source(), c == 1 ? w + " must be a table"
                                  : fmt::format("{} must be an array of {} tables (one law per "
                                                "component of pi) or a table with a field",
                                                w, c));
    return;
  }
  if (laws != nullptr) {
    if (static_cast<int>(laws->size()) != c) {
      ctx.error(n->source(), fmt::format("{} needs {} laws (one per component of pi), has {}", w, c,
                                         laws->size()));
    }
    for (std::size_t k = 0; k < laws->size(); ++k) {
      const std::string wk = fmt::format("{}[{}]", w, k);
      if (!(*laws)[k].is_table()) {
        ctx.error((*laws)[k].source(), wk + " must be a table");
        continue;
      }
      s.tangential.push_back(load_law(ctx, *(*laws)[k].as_table(), wk, false, true));
    }
  } else if (c > 1 && n->as_table()->get("field") == nullptr) {
    ctx.error(n->source(), fmt::format("{}: a set of dimension {} needs one law per component of "
                                       "pi (an array of {} tables) or a field",
                                       w, c, c));
  } else if (c > 1) {
    load_field(ctx, *n->as_table(), w, shape, s);
  }
  // A path's law: its unknown keys, then whether the model has a tangential law at all,
  // then its values.
  if (c == 1) check_law_keys(ctx, *n->as_table(), w);
  if (shape.feedback_rows != shape.outputs) {
    ctx.error(n->source(),
              fmt::format("{}: the model's feedback does not linearize the motion along the {}", w,
                          c == 1 ? "path" : "set"));
  }
  if (c == 1) s.tangential = {load_law(ctx, *n->as_table(), w, true)};
}

// An obstruction or a locked joint (experiment 3).
void load_disturbance(Context& ctx, const toml::table& t, const std::string& where,
                      const ModelShape& shape, runtime::Scenario& s) {
  if (const toml::table* d = subtable(ctx, t, "disturbance", where)) {
    const std::string w = where + ".disturbance";
    check_keys(ctx, *d, w, {"kind", "start", "end", "stiffness", "damping", "joints"});
    const std::string kind = (*d)["kind"].value_or(std::string("?"));
    if (kind == "obstruction" && shape.set_dimension > 1) {
      ctx.error(d->source(), w + ": an obstruction pushes back along a path's tangent; on a set "
                                 "use kind = \"lock\"");
    } else if (kind == "obstruction") {
      s.disturbance.kind = runtime::Disturbance::Kind::kObstruction;
    } else if (kind == "lock") {
      s.disturbance.kind = runtime::Disturbance::Kind::kLock;
    } else {
      ctx.error(d->source(), w + ".kind must be \"obstruction\" or \"lock\"");
    }
    s.disturbance.start = non_negative_number(ctx, *d, "start", w, 0.0, true);
    s.disturbance.end = number(ctx, *d, "end", w, 0.0, true);
    if (d->get("end") != nullptr && !(s.disturbance.end > s.disturbance.start)) {
      ctx.error(d->get("end")->source(), fmt::format("{}.end = {} s must come after its start {} s",
                                                     w, s.disturbance.end, s.disturbance.start));
    } else if (d->get("start") != nullptr && s.disturbance.start >= s.duration) {
      ctx.error(d->get("start")->source(),
                fmt::format("{}.start = {} s is not within the run ({} s)", w, s.disturbance.start,
                            s.duration));
    }
    s.disturbance.stiffness = non_negative_number(ctx, *d, "stiffness", w, 1e4);
    s.disturbance.damping = non_negative_number(ctx, *d, "damping", w, 1e2);
    s.disturbance.joints = indices(ctx, d->get("joints"), w + ".joints", shape.dof);
    const bool lock = s.disturbance.kind == runtime::Disturbance::Kind::kLock;
    for (const char* key : {"joints", "stiffness", "damping"}) {
      const bool lock_key = std::string(key) == "joints";
      if (const toml::node* n = d->get(key); n != nullptr && lock != lock_key) {
        ctx.error(n->source(), fmt::format("{}.{} has no use for a{} (kind = \"{}\")", w, key,
                                           lock ? " lock" : "n obstruction", kind));
      }
    }
    if (s.disturbance.kind == runtime::Disturbance::Kind::kLock && s.disturbance.joints.empty())
      ctx.error(d->source(), w + " (a lock) needs joints = [...], the coordinates it holds");
  }
}

// The velocity observer (4.18).
void load_observer(Context& ctx, const toml::table& t, const std::string& where,
                   const ModelShape& shape, runtime::Scenario& s) {
  if (const toml::table* o = subtable(ctx, t, "observer", where)) {
    const std::string w = where + ".observer";
    check_keys(ctx, *o, w, {"poles", "velocity_error"});
    // Per coordinate, the error dynamics e'' + lc e' + lv e = 0 of a double integrator
    // get a double pole at -poles: lc = 2 poles, lv = poles^2.
    // poles > 0: the double pole is at -poles (poles = -60 would put it at +60, unstable).
    const double pole = positive_number(ctx, *o, "poles", w, 50.0, true);
    s.observer.enabled = true;
    s.observer.lc.assign(static_cast<std::size_t>(shape.dof), 2 * pole);
    s.observer.lv.assign(static_cast<std::size_t>(shape.dof), pole * pole);
    s.observer.initial_velocity_error = number(ctx, *o, "velocity_error", w, 0.0);
    if (!(s.observer.initial_velocity_error > -1.0 && s.observer.initial_velocity_error <= 10.0)) {
      ctx.error(o->get("velocity_error")->source(),
                fmt::format("{}.velocity_error must be in (-1, 10] (the estimate starts at dq "
                            "times 1 + velocity_error)",
                            w));
    }
  }
}

// Null-space posture control (redundant models).
void load_kernel(Context& ctx, const toml::table& t, const std::string& where,
                 const ModelShape& shape, runtime::Scenario& s) {
  const toml::table* k = subtable(ctx, t, "kernel", where);
  if (k == nullptr) return;
  const std::string w = where + ".kernel";
  check_keys(ctx, *k, w, {"posture", "kp", "kd"});
  if (shape.inputs <= shape.feedback_rows) {
    ctx.error(k->source(), fmt::format("{}: the model has no kernel inputs (m = {} inputs, all "
                                       "used by the feedback's {} rows)",
                                       w, shape.inputs, shape.feedback_rows));
  }
  s.kernel.enabled = true;
  s.kernel.posture = numbers(ctx, k->get("posture"), w + ".posture", shape.dof);
  if (k->get("posture") == nullptr) ctx.error(k->source(), "missing " + w + ".posture");
  s.kernel.kp = non_negative_number(ctx, *k, "kp", w, 0.0, true);
  s.kernel.kd = positive_number(ctx, *k, "kd", w, 0.0, true);
}

// What counts as a failed run, and the actuators' limits.
void load_limits(Context& ctx, const toml::table& t, const std::string& where,
                 const ModelShape& shape, runtime::Scenario& s) {
  if (const toml::table* l = subtable(ctx, t, "limits", where)) {
    const std::string w = where + ".limits";
    check_keys(ctx, *l, w, {"q", "dq", "u", "lambda", "fallback"});
    s.limits.lambda = positive_number(ctx, *l, "lambda", w, s.limits.lambda);
    s.limits.q = positive_number(ctx, *l, "q", w, s.limits.q);
    s.limits.dq = positive_number(ctx, *l, "dq", w, s.limits.dq);
    s.limits.u = positive_number(ctx, *l, "u", w, s.limits.u);
    s.limits.fallback = non_negative_number(ctx, *l, "fallback", w, s.limits.fallback);
  }
  const toml::node* n = t.get("saturation");
  if (n == nullptr) return;
  if (n->is_boolean()) {
    if (!n->as_boolean()->get()) return;
    const bool limited = std::any_of(shape.input_limits.begin(), shape.input_limits.end(),
                                     [](double v) { return v < 1e300; });
    if (!limited) {
      ctx.error(n->source(), fmt::format("{}.saturation = true needs the model's effort limits "
                                         "(a URDF's); this model has none: give saturation = "
                                         "[...], one limit per input",
                                         where));
    }
    s.saturation = shape.input_limits;
    return;
  }
  s.saturation = numbers(ctx, n, where + ".saturation", shape.inputs);
  for (double v : s.saturation) {
    if (!(v > 0)) {
      ctx.error(n->source(), where + ".saturation: every limit must be > 0");
      break;
    }
  }
}

}  // namespace

runtime::Scenario load_scenario(const std::string& path, const std::string& name,
                                const ModelShape& shape) {
  Context ctx{path, {}};
  const toml::table root = parse(path, ctx);
  const toml::node* node = root.get(name);
  if (node == nullptr || !node->is_table()) {
    std::string known;
    for (const auto& n : scenario_names(path)) known += (known.empty() ? "" : ", ") + n;
    throw ScenarioError{
        fmt::format("{}: error: no scenario \"{}\" (the file has: {})\n", path, name, known)};
  }
  const toml::table& t = *node->as_table();
  const std::string where = "[" + name + "]";
  check_keys(
      ctx, t, where,
      {"description", "duration", "step", "settle", "integrator", "start", "q0", "dq0",
       "transversal", "tangential", "disturbance", "observer", "limits", "saturation", "kernel"});
  runtime::Scenario s;
  s.name = name;
  if (const toml::node* d = t.get("description")) {
    if (d->is_string()) {
      s.description = d->as_string()->get();
    } else {
      ctx.error(d->source(), where + ".description must be a string");
    }
  }
  for (auto load : {load_timing, load_start, load_transversal, load_tangential, load_disturbance,
                    load_observer, load_limits, load_kernel}) {
    load(ctx, t, where, shape, s);
  }
  if (!ctx.errors.empty()) {
    std::string all;
    for (const auto& e : ctx.errors) all += e + "\n";
    throw ScenarioError{all};
  }
  return s;
}

}  // namespace pfgen::pfsim
