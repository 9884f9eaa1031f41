#include "scenario_loader.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "pfgen/runtime/lqr.hpp"

namespace pfgen::pfsim {
namespace {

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
      ctx.error(k.source(), fmt::format("unknown key \"{}\" in {}", std::string(k.str()), where));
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
  for (auto&& e : *n->as_array()) {
    if (e.is_integer()) {
      v.push_back(static_cast<double>(e.as_integer()->get()));
    } else if (e.is_floating_point()) {
      v.push_back(e.as_floating_point()->get());
    } else {
      ctx.error(e.source(), fmt::format("{} must contain numbers", where));
    }
  }
  if (expected >= 0 && static_cast<long>(v.size()) != expected) {
    ctx.error(n->source(), fmt::format("{} needs {} values, has {}", where, expected, v.size()));
  }
  return v;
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
    if (v.is_table()) names.emplace_back(k.source().begin, std::string(k.str()));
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
  s.duration = number(ctx, t, "duration", where, 1.0, true);
  s.step = number(ctx, t, "step", where, 0.002);
  s.settle = number(ctx, t, "settle", where, 0.0);
  if (!(s.step > 0 && s.duration > 0 && s.duration / s.step < 1e8)) {
    ctx.error(t.source(),
              fmt::format("{} needs duration > 0 and 0 < step, at most 1e8 steps", where));
  }
  const std::string integrator = t["integrator"].value_or(std::string("rk4"));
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
    s.start_theta = number(ctx, *start, "theta", where + ".start", 0.0, true);
    s.start_speed = number(ctx, *start, "speed", where + ".start", 0.0);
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
  const int rows = shape.outputs - 1;
  if (const toml::table* tr = subtable(ctx, t, "transversal", where)) {
    check_keys(ctx, *tr, where + ".transversal", {"kp", "kd", "ki", "lqr", "integral_limit"});
    const double limit = number(ctx, *tr, "integral_limit", where + ".transversal", INFINITY);
    if (const toml::table* lqr = subtable(ctx, *tr, "lqr", where + ".transversal")) {
      check_keys(ctx, *lqr, where + ".transversal.lqr",
                 {"position", "velocity", "integral", "effort"});
      const std::string w = where + ".transversal.lqr";
      const auto g = runtime::pid_lqr(
          number(ctx, *lqr, "position", w, 1, true), number(ctx, *lqr, "velocity", w, 1, true),
          number(ctx, *lqr, "integral", w, 1, true), number(ctx, *lqr, "effort", w, 1, true));
      s.transversal.assign(static_cast<std::size_t>(rows),
                           runtime::PidGains{g.kp, g.kd, g.ki, limit});
    } else {
      const auto kp = numbers(ctx, tr->get("kp"), where + ".transversal.kp", rows);
      const auto kd = numbers(ctx, tr->get("kd"), where + ".transversal.kd", rows);
      const auto ki = numbers(ctx, tr->get("ki"), where + ".transversal.ki", rows);
      for (int i = 0; i < rows && i < static_cast<int>(std::min({kp.size(), kd.size(), ki.size()}));
           ++i) {
        s.transversal.push_back(runtime::PidGains{kp[static_cast<std::size_t>(i)],
                                                  kd[static_cast<std::size_t>(i)],
                                                  ki[static_cast<std::size_t>(i)], limit});
      }
    }
  } else {
    ctx.error(t.source(), fmt::format("{} needs a transversal law", where));
  }
}

// The tangential law (4.17) and its reference.
void load_tangential(Context& ctx, const toml::table& t, const std::string& where,
                     const ModelShape& shape, runtime::Scenario& s) {
  if (const toml::table* tg = subtable(ctx, t, "tangential", where)) {
    const std::string w = where + ".tangential";
    check_keys(ctx, *tg, w, {"mode", "kp", "kd", "lqr", "reference"});
    if (shape.feedback_rows != shape.outputs) {
      ctx.error(
          tg->source(),
          fmt::format("{}: the model's feedback does not linearize the motion along the path", w));
    }
    const std::string mode = tg->get("mode") ? (*tg)["mode"].value_or(std::string("?")) : "speed";
    if (mode != "speed" && mode != "position")
      ctx.error(tg->source(), w + ".mode must be \"speed\" or \"position\"");
    s.tangential.mode =
        mode == "position" ? runtime::TangentialMode::kPosition : runtime::TangentialMode::kSpeed;
    if (const toml::table* lqr = subtable(ctx, *tg, "lqr", w)) {
      check_keys(ctx, *lqr, w + ".lqr", {"position", "velocity", "effort"});
      const double effort = number(ctx, *lqr, "effort", w + ".lqr", 1, true);
      if (s.tangential.mode == runtime::TangentialMode::kPosition) {
        const auto g = runtime::pd_lqr(number(ctx, *lqr, "position", w + ".lqr", 1, true),
                                       number(ctx, *lqr, "velocity", w + ".lqr", 1, true), effort);
        s.tangential.k_position = g.kp;
        s.tangential.k_speed = g.kd;
      } else {
        // e' = v for the speed error: k = sqrt(q / r).
        s.tangential.k_speed =
            std::sqrt(number(ctx, *lqr, "velocity", w + ".lqr", 1, true) / effort);
      }
    } else {
      s.tangential.k_position = number(ctx, *tg, "kp", w, 0.0);
      s.tangential.k_speed = number(ctx, *tg, "kd", w, 0.0, true);
    }
    std::vector<std::pair<double, double>> steps;
    if (const toml::node* r = tg->get("reference")) {
      if (r->is_integer() || r->is_floating_point()) {
        steps.emplace_back(0.0, number(ctx, *tg, "reference", w, 0.0));
      } else if (r->is_array()) {
        for (auto&& e : *r->as_array()) {
          const auto pair = numbers(ctx, &e, w + ".reference entry [time, value]", 2);
          if (pair.size() == 2) steps.emplace_back(pair[0], pair[1]);
        }
      } else {
        ctx.error(r->source(), w + ".reference must be a number or [[time, value], ...]");
      }
    }
    s.tangential.reference = runtime::PiecewiseConstant(steps);
  }
}

// An obstruction or a locked joint (experiment 3).
void load_disturbance(Context& ctx, const toml::table& t, const std::string& where,
                      const ModelShape& shape, runtime::Scenario& s) {
  if (const toml::table* d = subtable(ctx, t, "disturbance", where)) {
    const std::string w = where + ".disturbance";
    check_keys(ctx, *d, w, {"kind", "start", "end", "stiffness", "damping", "joints"});
    const std::string kind = (*d)["kind"].value_or(std::string("?"));
    if (kind == "obstruction") {
      s.disturbance.kind = runtime::Disturbance::Kind::kObstruction;
    } else if (kind == "lock") {
      s.disturbance.kind = runtime::Disturbance::Kind::kLock;
    } else {
      ctx.error(d->source(), w + ".kind must be \"obstruction\" or \"lock\"");
    }
    s.disturbance.start = number(ctx, *d, "start", w, 0.0, true);
    s.disturbance.end = number(ctx, *d, "end", w, 0.0, true);
    s.disturbance.stiffness = number(ctx, *d, "stiffness", w, 1e4);
    s.disturbance.damping = number(ctx, *d, "damping", w, 1e2);
    s.disturbance.joints = indices(ctx, d->get("joints"), w + ".joints", shape.dof);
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
    const double pole = number(ctx, *o, "poles", w, 50.0, true);
    s.observer.enabled = true;
    s.observer.lc.assign(static_cast<std::size_t>(shape.dof), 2 * pole);
    s.observer.lv.assign(static_cast<std::size_t>(shape.dof), pole * pole);
    s.observer.initial_velocity_error = number(ctx, *o, "velocity_error", w, 0.0);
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
  check_keys(ctx, t, where,
             {"description", "duration", "step", "settle", "integrator", "start", "q0", "dq0",
              "transversal", "tangential", "disturbance", "observer"});
  runtime::Scenario s;
  s.name = name;
  if (auto d = t["description"].value<std::string>()) s.description = *d;
  for (auto load : {load_timing, load_start, load_transversal, load_tangential, load_disturbance,
                    load_observer}) {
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
