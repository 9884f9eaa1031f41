#include "pfgen/conditions.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "pfgen/canonical_print.hpp"
#include "pfgen/child_process.hpp"
#include "pfgen/condition_simplify.hpp"
#include "pfgen/derivation_budget.hpp"
#include "pfgen/inverse_kinematics.hpp"

namespace pfgen {

using GiNaC::ex;
using GiNaC::matrix;

namespace {

// A singular value below this fraction of the largest one counts as zero (rank loss).
constexpr double kRankTolerance = 1e-8;
// Expressions larger than this many nodes are not simplified or printed.
constexpr std::size_t kMaxSymbolicSize = 20000;

double constant_value(const ex& e, const Model& model, const std::vector<double>& params) {
  GiNaC::exmap values;
  for (std::size_t i = 0; i < model.parameters.size(); ++i)
    values[model.parameters[i].symbol] = params[i];
  const ex v = GiNaC::evalf(e.subs(values));
  if (!GiNaC::is_a<GiNaC::numeric>(v)) return std::numeric_limits<double>::quiet_NaN();
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

// g_v = M^-1 B symbolically, or nullopt when that is not attempted.
std::optional<matrix> symbolic_input_field(const Mechanics& mech) {
  const unsigned n = mech.mass.rows(), m = mech.input.cols();
  matrix gv(n, m);
  if (is_diagonal(mech.mass)) {
    for (unsigned i = 0; i < n; ++i) {
      for (unsigned j = 0; j < m; ++j) gv(i, j) = mech.input(i, j) / mech.mass(i, i);
    }
    return gv;
  }
  // A dense symbolic solve swells beyond small cases (GINAC-NOTES: a 3 x 3 pendulum mass
  // matrix does not invert in 500 s); attempt it only for M with few coupling entries,
  // such as the arrowhead M of a flexible link.
  unsigned coupling = 0;
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < n; ++j) coupling += i != j && !mech.mass(i, j).is_zero();
  }
  if (n > 2 && coupling > 2 * (n - 1)) return std::nullopt;
  matrix vars(n, m);
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < m; ++j) vars(i, j) = GiNaC::symbol(fmt::format("x{}_{}", i, j));
  }
  return mech.mass.solve(vars, mech.input, GiNaC::solve_algo::gauss);
}

// Fills `c` from a determinant: simplified, printed, or a note when too large.
void describe_determinant(const ex& det, SymbolicCondition& c) {
  // Memoized on shared nodes, so the exact count is cheap even for a huge determinant.
  constexpr std::size_t kCountAll = std::numeric_limits<std::size_t>::max() - 1;
  if (const std::size_t size = expression_size(det, kCountAll); size > kMaxSymbolicSize) {
    c.note =
        fmt::format("symbolic form too large to print ({} nodes); checked numerically only", size);
    return;
  }
  const ex simplified = simplify_condition(det);
  if (simplified.is_zero()) {
    c.identically_zero = true;
    c.expression = "0";
    c.note = "the expression is identically zero: the condition fails everywhere";
    return;
  }
  if (const std::size_t size = expression_size(simplified, kCountAll); size > kMaxSymbolicSize) {
    c.note =
        fmt::format("symbolic form too large to print ({} nodes); checked numerically only", size);
    return;
  }
  c.expression = canonical_string(simplified);
}

// kappa spanning ker(ds/dy): kappa_i = det([ds/dy; e_i']), so that (ds/dy) kappa = 0.
matrix kernel_vector(const matrix& s) {
  const unsigned p = s.cols();
  matrix kappa(p, 1);
  for (unsigned i = 0; i < p; ++i) {
    matrix full(p, p);
    for (unsigned r = 0; r + 1 < p; ++r) {
      for (unsigned c = 0; c < p; ++c) full(r, c) = s(r, c);
    }
    for (unsigned c = 0; c < p; ++c) full(p - 1, c) = c == i ? 1 : 0;
    kappa(i, 0) = full.determinant();
  }
  return kappa;
}

// ---- running the symbolic part in a child process with a time limit ------------------

void put_string(std::string& out, const std::string& s) {
  out += std::to_string(s.size()) + "\n" + s;
}

bool get_string(std::istringstream& in, std::string& s) {
  std::size_t n = 0;
  if (!(in >> n)) return false;
  in.get();
  s.assign(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  return static_cast<std::size_t>(in.gcount()) == n;
}

std::string serialize(const SymbolicCondition& c) {
  std::string out;
  put_string(out, c.applies ? "1" : "0");
  put_string(out, c.expression ? "1" + *c.expression : "0");
  put_string(out, c.form);
  put_string(out, c.identically_zero ? "1" : "0");
  put_string(out, c.sufficient_only ? "1" : "0");
  put_string(out, c.note);
  return out;
}

bool deserialize(std::istringstream& in, SymbolicCondition& c) {
  std::string applies, expression, zero, sufficient;
  if (!get_string(in, applies) || !get_string(in, expression) || !get_string(in, c.form) ||
      !get_string(in, zero) || !get_string(in, sufficient) || !get_string(in, c.note)) {
    return false;
  }
  c.applies = applies == "1";
  if (!expression.empty() && expression[0] == '1') c.expression = expression.substr(1);
  c.identically_zero = zero == "1";
  c.sufficient_only = sufficient == "1";
  return true;
}

std::vector<double> sample_points(double a, double b, int samples, bool closed) {
  std::vector<double> t;
  for (int k = 0; k < samples; ++k) {
    t.push_back(closed ? a + (b - a) * k / samples : a + (b - a) * k / (samples - 1));
  }
  return t;
}

}  // namespace

std::pair<SymbolicCondition, SymbolicCondition> symbolic_conditions(
    const Model& model, const Mechanics& mech, const ControlQuantities& control) {
  const std::size_t m = model.inputs(), p = model.outputs();
  SymbolicCondition c315, c326;
  c315.form = m + 1 == p ? "det([dh*g_v | kappa])" : "det(dh*g_v)";
  c326.form = m == p ? "det(dh*g_v)" : "det((dh*g_v)*(dh*g_v)')";
  c315.applies = m + 1 >= p;
  c326.applies = m >= p;
  if (!c315.applies) {
    c315.note = "m < p - 1: the inputs cannot span the directions transverse to the path";
  }
  if (!c326.applies) {
    c326.note = "m < p: dh*g_v cannot have rank p";
  }
  if (!c315.applies && !c326.applies) return {c315, c326};
  const auto gv = symbolic_input_field(mech);
  if (!gv) {
    c315.note = c326.note =
        "M is dense: no symbolic form of g_v = M^-1 B is attempted; checked numerically only";
    return {c315, c326};
  }
  const matrix a = control.output_jacobian.mul(*gv);
  if (c326.applies) {
    describe_determinant(m == p ? a.determinant() : a.mul(a.transpose()).determinant(), c326);
  }
  if (m + 1 == p) {
    GiNaC::exmap y_to_h;
    for (std::size_t i = 0; i < p; ++i) y_to_h[model.y[i]] = model.output[i].value;
    const matrix kappa = kernel_vector(control.constraint_jacobian);
    matrix full(static_cast<unsigned>(p), static_cast<unsigned>(p));
    for (unsigned i = 0; i < p; ++i) {
      for (unsigned j = 0; j < m; ++j) full(i, j) = a(i, j);
      full(i, static_cast<unsigned>(m)) = kappa(i, 0).subs(y_to_h);
    }
    describe_determinant(full.determinant(), c315);
  } else if (c315.applies) {
    // m >= p: where dh*g_v has rank p, (3.15) holds for every path (Remark 3.3.1).
    c315.form = c326.form;
    if (c326.identically_zero) {
      c315.note =
          "m >= p but (3.26) fails everywhere, so it decides nothing about (3.15); "
          "checked numerically only";
    } else {
      c315.expression = c326.expression;
      c315.sufficient_only = true;
      c315.note =
          "m >= p: (3.26) implies (3.15); where it fails, (3.15) is decided along the "
          "path";
      if (!c326.expression) c315.note += "; " + c326.note;
    }
  }
  return {c315, c326};
}

PointMargins point_margins(const Model& model, const Evaluator& ev, const Eigen::VectorXd& q,
                           const Eigen::VectorXd& tangent) {
  const long m = static_cast<long>(model.inputs()), p = static_cast<long>(model.outputs());
  PointMargins pm;
  Eigen::VectorXd y;
  Eigen::MatrixXd dh;
  ev.kinematics(q, y, dh);
  const auto gv = ev.input_field(q);
  if (!gv) {
    pm.mass_invertible = false;
    return pm;
  }
  const Eigen::MatrixXd a = dh * *gv;
  const Eigen::MatrixXd s = ev.constraint_jacobian(y);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd_s(s, Eigen::ComputeFullV);
  const Eigen::VectorXd sv_s = svd_s.singularValues();
  if (!(sv_s.size() == p - 1 && sv_s[p - 2] > 1e-10 * std::max(sv_s[0], 1e-300))) {
    pm.regular_path = false;
    return pm;
  }
  Eigen::VectorXd kappa = svd_s.matrixV().col(p - 1);
  if (kappa.dot(tangent) < 0) kappa = -kappa;
  Eigen::MatrixXd ak(p, m + 1);
  ak << a, kappa;
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(ak).singularValues();
  pm.scale_3_15 = sv[0];
  pm.margin_3_15 = m + 1 >= p ? sv[p - 1] : 0.0;
  if (m + 1 == p) pm.det_3_15 = ak.determinant();
  if (m >= p) {
    const Eigen::VectorXd sva = Eigen::JacobiSVD<Eigen::MatrixXd>(a).singularValues();
    pm.margin_3_26 = sva[p - 1];
    pm.scale_3_26 = sva[0];
    if (m == p) pm.det_3_26 = a.determinant();
  }
  return pm;
}

AlongPathResult check_along_path(const Model& model, const Evaluator& ev) {
  const std::size_t n = model.dof();
  AlongPathResult result;
  const double a = constant_value(model.interval_begin->value, model, ev.parameters());
  const double b = constant_value(model.interval_end->value, model, ev.parameters());
  const std::vector<double> thetas = sample_points(a, b, model.samples, model.closed);
  result.samples = model.samples;
  std::vector<int> free;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::find(model.hold.begin(), model.hold.end(), static_cast<int>(i)) == model.hold.end()) {
      free.push_back(static_cast<int>(i));
    }
  }
  const InverseKinematics ik([&ev](const Eigen::VectorXd& q, Eigen::VectorXd& y,
                                   Eigen::MatrixXd& dh) { ev.kinematics(q, y, dh); },
                             free);
  auto curve = [&ev](double t) { return ev.curve(t); };
  const double h = 1e-6 * std::max(1.0, b - a);
  auto tangent = [&](double t) -> Eigen::VectorXd {
    return (curve(t + h) - curve(t - h)) / (2 * h);
  };

  struct Sample {
    double theta;
    Eigen::VectorXd q;
    PointMargins margins;
    bool failed_3_15, failed_3_26;
  };
  std::vector<Sample> ok_samples;
  result.min_margin_3_15 = std::numeric_limits<double>::infinity();
  const bool tangential = model.inputs() >= model.outputs();
  Eigen::VectorXd seed = Eigen::Map<const Eigen::VectorXd>(model.seed.data(), static_cast<long>(n));
  Eigen::VectorXd q_prev = seed;
  double theta_prev = thetas.front();
  bool have_prev = false;

  int sample_index = -1;
  auto add_failure = [&](double theta, const Eigen::VectorXd& q, const std::string& condition,
                         double margin) {
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    ev.kinematics(q, y, dh);
    result.failures.push_back(PathFailure{theta, y, q, condition, margin, sample_index});
  };
  auto failed = [](double margin, double scale) { return !(margin > kRankTolerance * scale); };

  for (double theta : thetas) {
    ++sample_index;
    const Eigen::VectorXd target = curve(theta);
    result.max_constraint_residual =
        std::max(result.max_constraint_residual, ev.constraint(target).cwiseAbs().maxCoeff());
    IkResult r = have_prev ? ik.follow(q_prev, theta_prev, theta, curve) : ik.solve(q_prev, target);
    if (!r.converged) {
      result.ik_failures.push_back(theta);
      continue;
    }
    q_prev = r.q;
    theta_prev = theta;
    have_prev = true;
    const PointMargins pm = point_margins(model, ev, r.q, tangent(theta));
    if (!pm.mass_invertible) {
      add_failure(theta, r.q, "mass_matrix", 0.0);
      continue;
    }
    if (!pm.regular_path) {
      add_failure(theta, r.q, "path_regularity", 0.0);
      continue;
    }
    Sample s{theta, r.q, pm, failed(pm.margin_3_15, pm.scale_3_15), false};
    result.min_margin_3_15 = std::min(result.min_margin_3_15, pm.margin_3_15);
    if (s.failed_3_15) add_failure(theta, r.q, "3.15", pm.margin_3_15);
    if (pm.margin_3_26) {
      result.min_margin_3_26 = std::min(result.min_margin_3_26.value_or(INFINITY), *pm.margin_3_26);
      s.failed_3_26 = failed(*pm.margin_3_26, pm.scale_3_26);
      if (s.failed_3_26) add_failure(theta, r.q, "3.26", *pm.margin_3_26);
    }
    ok_samples.push_back(s);
  }

  // A square determinant that changes sign between two samples vanishes in between even
  // when no sample lands on the zero: locate it by bisection.
  sample_index = -1;
  const bool square_315 = model.inputs() + 1 == model.outputs();
  const bool square_326 = model.inputs() == model.outputs();
  auto refine = [&](const Sample& lo, const Sample& hi, bool for_315) {
    auto det = [&](const PointMargins& pm) { return for_315 ? pm.det_3_15 : pm.det_3_26; };
    double t0 = lo.theta, t1 = hi.theta;
    if (t1 < t0) t1 += b - a;  // wrap-around pair of a closed curve
    Eigen::VectorXd q0 = lo.q;
    const double d0 = det(lo.margins);
    PointMargins mid_pm = lo.margins;
    Eigen::VectorXd q_mid = q0;
    double t_mid = t0;
    for (int it = 0; it < 50; ++it) {
      t_mid = 0.5 * (t0 + t1);
      IkResult r = ik.follow(q0, t0, t_mid, curve);
      if (!r.converged) return;
      q_mid = r.q;
      mid_pm = point_margins(model, ev, q_mid, tangent(t_mid));
      if ((det(mid_pm) > 0) == (d0 > 0)) {
        t0 = t_mid;
        q0 = q_mid;
      } else {
        t1 = t_mid;
      }
    }
    const double theta = t_mid > b ? t_mid - (b - a) : t_mid;
    if (for_315) {
      result.min_margin_3_15 = std::min(result.min_margin_3_15, mid_pm.margin_3_15);
      add_failure(theta, q_mid, "3.15", mid_pm.margin_3_15);
    } else {
      result.min_margin_3_26 =
          std::min(result.min_margin_3_26.value_or(INFINITY), *mid_pm.margin_3_26);
      add_failure(theta, q_mid, "3.26", *mid_pm.margin_3_26);
    }
  };
  for (std::size_t k = 0; k < ok_samples.size(); ++k) {
    const bool last = k + 1 == ok_samples.size();
    if (last && !(model.closed && ok_samples.size() == thetas.size())) break;
    const Sample& lo = ok_samples[k];
    const Sample& hi = ok_samples[last ? 0 : k + 1];
    if (square_315 && !lo.failed_3_15 && !hi.failed_3_15 &&
        lo.margins.det_3_15 * hi.margins.det_3_15 < 0) {
      refine(lo, hi, true);
    }
    if (square_326 && !lo.failed_3_26 && !hi.failed_3_26 &&
        lo.margins.det_3_26 * hi.margins.det_3_26 < 0) {
      refine(lo, hi, false);
    }
  }
  std::stable_sort(result.failures.begin(), result.failures.end(),
                   [](const PathFailure& x, const PathFailure& y) { return x.theta < y.theta; });
  if (!std::isfinite(result.min_margin_3_15)) result.min_margin_3_15 = 0.0;
  bool transversal_fail = !result.ik_failures.empty();
  bool tangential_fail = !tangential;
  for (const auto& f : result.failures) {
    if (f.condition != "3.26") transversal_fail = true;
    if (f.condition == "3.26") tangential_fail = true;
  }
  result.transversal_ok = !transversal_fail;
  result.tangential_ok = !transversal_fail && !tangential_fail;
  return result;
}

std::string symbolic_stop_note(ChildOutcome outcome, double timeout_seconds,
                               std::size_t memory_mib) {
  switch (outcome) {
    case ChildOutcome::timed_out:
      return fmt::format(
          "symbolic form not found within {:g} s (--symbolic-timeout); checked numerically only",
          timeout_seconds);
    case ChildOutcome::out_of_memory:
      return fmt::format(
          "symbolic form not found within the memory budget of {} MiB (--budget-memory); "
          "checked numerically only",
          memory_mib);
    default:
      return "symbolic form could not be computed; checked numerically only";
  }
}

CheckReport check_model(const Model& model, const Mechanics& mech, const ControlQuantities& control,
                        const Evaluator& ev, const CheckOptions& options) {
  CheckReport r;
  r.dof = model.dof();
  r.inputs = model.inputs();
  r.outputs = model.outputs();
  r.states = 2 * r.dof;
  r.manifold_dim = r.states - 2 * (r.outputs - 1);
  r.relative_degree = control.lg_lambda_zero;
  r.transversal_feasible = r.inputs + 1 >= r.outputs;
  r.tangential_feasible = r.inputs + 1 > r.outputs;

  // The symbolic forms are a nicety: a model whose determinant explodes is still checked
  // numerically along the path, so this child gets its own, shorter time limit.
  announce_stage("finding the symbolic form of the conditions");
  std::ostringstream no_messages;
  const ChildResult symbolic = run_in_child(
      {options.symbolic_timeout_seconds, options.memory_mib},
      [&](std::ostream&) {
        const auto [c315, c326] = symbolic_conditions(model, mech, control);
        return serialize(c315) + serialize(c326);
      },
      no_messages);
  bool parsed = false;
  if (symbolic.outcome == ChildOutcome::finished) {
    std::istringstream in(symbolic.output);
    parsed = deserialize(in, r.condition_3_15) && deserialize(in, r.condition_3_26);
  }
  if (!parsed) {
    const std::string note =
        symbolic_stop_note(symbolic.outcome, options.symbolic_timeout_seconds, options.memory_mib);
    r.condition_3_15 = SymbolicCondition{};
    r.condition_3_26 = SymbolicCondition{};
    r.condition_3_15.applies = r.inputs + 1 >= r.outputs;
    r.condition_3_26.applies = r.inputs >= r.outputs;
    r.condition_3_15.note = r.condition_3_26.note = note;
  }

  if (!model.has_curve()) {
    r.along_path_note = "the path has no [path].curve: no along-path check";
  } else if (model.seed.empty()) {
    r.along_path_note = "the model has no [check].seed: no along-path check";
  } else {
    announce_stage("checking the conditions along the path");
    r.along_path = check_along_path(model, ev);
  }
  return r;
}

}  // namespace pfgen
