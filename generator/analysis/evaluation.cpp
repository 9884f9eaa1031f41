#include "pfgen/analysis/evaluation.hpp"

#include "pfgen/ir/ir_derivative.hpp"
#include "pfgen/mechanics/newton_euler.hpp"

namespace pfgen {

using GiNaC::ex;

namespace {

void append_matrix(std::vector<ex>& out, const GiNaC::matrix& m) {
  for (unsigned i = 0; i < m.rows(); ++i) {
    for (unsigned j = 0; j < m.cols(); ++j) out.push_back(m(i, j));
  }
}

void append_output(std::vector<ex>& out, const VirtualOutput& v) {
  out.push_back(v.value);
  append_matrix(out, v.gradient);
  out.push_back(v.velocity_term);
}

ir::StateInputs state_inputs(const Model& model) {
  const int parameters = static_cast<int>(model.parameters.size());
  const int n = static_cast<int>(model.dof());
  return ir::StateInputs{parameters, parameters + n, parameters + 2 * n, n};
}

// lambda's and pi's value, gradient and dq' Hess dq for a path given by waypoints: the
// projection's results (inputs after dq) composed with h.
void append_path_outputs(const Model& model, const ControlQuantities& control, ir::Graph& graph,
                         ir::Lowering& lowering, std::vector<int>& nodes) {
  const NumericPath& path = *control.numeric_path;
  for (int component = 0; component <= static_cast<int>(path.lambda.size()); ++component) {
    const bool pi = component == static_cast<int>(path.lambda.size());
    const ir::OutputDerivatives d = numeric_path_derivatives(
        graph, lowering, control, state_inputs(model), pi ? kPathPi : component);
    nodes.push_back(
        lowering.lower(pi ? path.theta : path.lambda[static_cast<std::size_t>(component)]));
    nodes.insert(nodes.end(), d.gradient.begin(), d.gradient.end());
    nodes.push_back(d.velocity);
  }
}

// The nodes of h and dh/dq (row-major), then, with `with_outputs`, of every virtual
// output's value, gradient and dq' Hess dq: lowered from the control stage's symbolic
// derivatives, or by algorithmic differentiation of the lowered values when it formed none.
std::vector<int> kinematics_nodes(const Model& model, const ControlQuantities& control,
                                  bool with_outputs, ir::Graph& graph, ir::Lowering& lowering) {
  std::vector<int> nodes;
  if (with_outputs && control.numeric_path) {
    nodes = kinematics_nodes(model, control, false, graph, lowering);
    append_path_outputs(model, control, graph, lowering, nodes);
    return nodes;
  }
  if (control.symbolic_derivatives) {
    std::vector<ex> symbolic;
    append_matrix(symbolic, control.output);
    append_matrix(symbolic, control.output_jacobian);
    if (with_outputs) {
      for (const auto& l : control.lambda) append_output(symbolic, l);
      for (const auto& pi : control.pi) append_output(symbolic, pi);
    }
    for (const ex& e : symbolic) nodes.push_back(lowering.lower(e));
    return nodes;
  }
  const int parameters = static_cast<int>(model.parameters.size());
  const int n = static_cast<int>(model.dof());
  const ir::StateInputs state{parameters, parameters + n, parameters + 2 * n, n};
  std::vector<int> jacobian;
  for (unsigned i = 0; i < control.output.rows(); ++i) {
    const int h = lowering.lower(control.output(i, 0));
    nodes.push_back(h);
    const std::vector<int> row = ir::gradient(graph, h, ir::input_range(state.q, n));
    jacobian.insert(jacobian.end(), row.begin(), row.end());
  }
  nodes.insert(nodes.end(), jacobian.begin(), jacobian.end());
  if (!with_outputs) return nodes;
  std::vector<const VirtualOutput*> outputs;
  for (const auto& l : control.lambda) outputs.push_back(&l);
  for (const auto& pi : control.pi) outputs.push_back(&pi);
  for (const VirtualOutput* v : outputs) {
    const int phi = lowering.lower(v->value);
    const ir::OutputDerivatives d = ir::output_derivatives(graph, phi, state);
    nodes.push_back(phi);
    nodes.insert(nodes.end(), d.gradient.begin(), d.gradient.end());
    nodes.push_back(d.velocity);
  }
  return nodes;
}

// The inputs: parameters, q, dq, then the projection's results of a waypoint path
// (NumericPath) with dq.
std::vector<ex> symbols(const Model& model, const ControlQuantities& control, bool with_q,
                        bool with_dq) {
  std::vector<ex> s;
  for (const auto& p : model.parameters) s.push_back(p.symbol);
  if (with_q) {
    for (const auto& x : model.q) s.push_back(x);
  }
  if (with_dq) {
    for (const auto& x : model.dq) s.push_back(x);
    if (control.numeric_path) {
      for (const auto& [symbol, name] : control.numeric_path->inputs()) s.push_back(symbol);
    }
  }
  return s;
}

// (params, q[, dq]) -> M[, C, G, dissipation], then `rest`: the dynamics lowered from the
// symbolic matrices, or built by the Newton–Euler sweeps of a [robot] chain.
// ... then, with `kinematics`, kinematics_nodes with the virtual outputs.
NumericFunction dynamics_function(const Model& model, const Mechanics& mech,
                                  const ControlQuantities& control, bool velocity_terms,
                                  const std::vector<ex>& rest, bool kinematics) {
  return NumericFunction(
      symbols(model, control, true, velocity_terms), [&](ir::Graph& graph, ir::Lowering& lowering) {
        std::vector<int> nodes;
        auto append = [&](const std::vector<int>& v) {
          nodes.insert(nodes.end(), v.begin(), v.end());
        };
        if (mech.rigid_body) {
          NewtonEuler sweeps(graph, model, [&](const ex& e) { return lowering.lower(e); });
          append(sweeps.mass_matrix());
          if (velocity_terms) {
            append(sweeps.coriolis_matrix());
            append(sweeps.gravity_vector());
            append(sweeps.dissipation_vector());
          }
        } else {
          std::vector<ex> symbolic;
          append_matrix(symbolic, mech.mass);
          if (velocity_terms) {
            append_matrix(symbolic, mech.coriolis);
            append_matrix(symbolic, mech.gravity);
            append_matrix(symbolic, mech.dissipation);
          }
          for (const ex& e : symbolic) nodes.push_back(lowering.lower(e));
        }
        for (const ex& e : rest) nodes.push_back(lowering.lower(e));
        if (kinematics) append(kinematics_nodes(model, control, true, graph, lowering));
        return nodes;
      });
}

Eigen::MatrixXd take(const double*& cursor, long rows, long cols) {
  Eigen::MatrixXd m(rows, cols);
  for (long i = 0; i < rows; ++i) {
    for (long j = 0; j < cols; ++j) m(i, j) = *cursor++;
  }
  return m;
}

}  // namespace

std::optional<Eigen::MatrixXd> solve_mass(const Eigen::MatrixXd& M, const Eigen::MatrixXd& R) {
  Eigen::LDLT<Eigen::MatrixXd> ldlt(M);
  if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
    const Eigen::VectorXd d = ldlt.vectorD();
    if (d.minCoeff() > 1e-14 * d.maxCoeff()) return Eigen::MatrixXd(ldlt.solve(R));
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
  lu.setThreshold(1e-13);
  if (!lu.isInvertible()) return std::nullopt;
  return Eigen::MatrixXd(lu.solve(R));
}

Evaluator::Evaluator(const Model& model, const Mechanics& mech, const ControlQuantities& control)
    : lambda_count_(control.lambda.size()),
      pi_count_(control.pi.size()),
      model_(model),
      params_(model.parameter_values()) {
  if (model.has_waypoints()) spline_.emplace(model.waypoints->points, model.closed);
  std::vector<ex> all;
  append_matrix(all, mech.input);
  all_ = dynamics_function(model, mech, control, true, all, true);

  kinematics_ = NumericFunction(symbols(model, control, true, false),
                                [&](ir::Graph& graph, ir::Lowering& lowering) {
                                  return kinematics_nodes(model, control, false, graph, lowering);
                                });

  std::vector<ex> act;
  append_matrix(act, mech.input);
  actuation_ = dynamics_function(model, mech, control, false, act, false);

  std::vector<ex> path;
  append_matrix(path, control.constraint);
  append_matrix(path, control.constraint_jacobian);
  if (model.projection) path.push_back(model.projection->value);
  std::vector<ex> path_inputs = symbols(model, control, false, false);
  for (const auto& y : model.y) path_inputs.push_back(y);
  path_ = NumericFunction(path, path_inputs);

  std::vector<ex> curve_inputs = symbols(model, control, false, false);
  for (const auto& sp : model.set_parameters) curve_inputs.push_back(sp.symbol);
  if (model.set_parameters.empty()) curve_inputs.push_back(model.theta);
  std::vector<ex> curve;
  for (const auto& c : model.curve) curve.push_back(c.value);
  curve_ = NumericFunction(curve, curve_inputs);
}

std::vector<double> Evaluator::inputs_q(const Eigen::VectorXd& q) const {
  std::vector<double> in = params_;
  in.insert(in.end(), q.data(), q.data() + q.size());
  return in;
}

std::vector<double> Evaluator::inputs_qdq(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                          PathResult* path) const {
  std::vector<double> in = inputs_q(q);
  in.insert(in.end(), dq.data(), dq.data() + dq.size());
  if (spline_) {
    // The projection of y = h(q) in NumericPath's order: lambda, theta, the gradients and
    // Hessians in y (NaN where there is no smooth projection).
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    kinematics(q, y, dh);
    PathLocal l{};
    *path = spline_->project(y, l);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool ok = *path == PathResult::ok;
    const int p = static_cast<int>(y.size());
    for (int i = 0; i + 1 < p; ++i) in.push_back(ok ? l.lambda[i] : nan);
    in.push_back(ok ? l.theta : nan);
    const std::pair<const double*, int> fields[] = {{l.grad_lambda, (p - 1) * p},
                                                    {l.hess_lambda, (p - 1) * p * p},
                                                    {l.grad_theta, p},
                                                    {l.hess_theta, p * p}};
    for (const auto& [v, count] : fields) {
      for (int i = 0; i < count; ++i) in.push_back(ok ? v[i] : nan);
    }
  }
  return in;
}

std::vector<double> Evaluator::inputs_y(const Eigen::VectorXd& y) const {
  std::vector<double> in = params_;
  in.insert(in.end(), y.data(), y.data() + y.size());
  return in;
}

Evaluation Evaluator::evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) const {
  const long n = static_cast<long>(model_.dof()), m = static_cast<long>(model_.inputs()),
             p = static_cast<long>(model_.outputs());
  Evaluation e;
  const std::vector<double> out = all_(inputs_qdq(q, dq, &e.path));
  const double* c = out.data();
  e.q = q;
  e.dq = dq;
  e.M = take(c, n, n);
  e.C = take(c, n, n);
  e.G = take(c, n, 1);
  e.dissipation = take(c, n, 1);
  e.B = take(c, n, m);
  e.y = take(c, p, 1);
  e.dh = take(c, p, n);
  // (3.10): f = (dq, M^-1(-C dq - dissipation - G)), g = (0, M^-1 B).
  const Eigen::VectorXd rhs = -e.C * dq - e.dissipation - e.G;
  Eigen::MatrixXd stacked(n, 1 + m);
  stacked << rhs, e.B;
  const auto solved = solve_mass(e.M, stacked);
  Eigen::VectorXd fv;
  Eigen::MatrixXd gv;
  if (solved) {
    fv = solved->col(0);
    gv = solved->rightCols(m);
  } else {
    e.mass_singular = true;
    fv = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
    gv = Eigen::MatrixXd::Constant(n, m, std::numeric_limits<double>::quiet_NaN());
  }
  e.f.resize(2 * n);
  e.f << dq, fv;
  e.g = Eigen::MatrixXd::Zero(2 * n, m);
  e.g.bottomRows(n) = gv;

  auto read_output = [&](double& value, double& lf, double& lf2, Eigen::RowVectorXd& lglf) {
    value = *c++;
    const Eigen::MatrixXd grad = take(c, n, 1);
    const double velocity_term = *c++;
    lf = grad.col(0).dot(dq);
    lf2 = velocity_term + grad.col(0).dot(fv);
    lglf = grad.col(0).transpose() * gv;
  };
  // count outputs in turn: their values, Lie derivatives, LgLf rows and the coordinates
  // (value, Lf value) of each (xi for lambda, eta for pi).
  auto read_outputs = [&](long count, Eigen::VectorXd& value, Eigen::VectorXd& lf,
                          Eigen::VectorXd& lf2, Eigen::MatrixXd& lglf, Eigen::VectorXd& coords) {
    value.resize(count);
    lf.resize(count);
    lf2.resize(count);
    lglf.resize(count, m);
    coords.resize(2 * count);
    for (long i = 0; i < count; ++i) {
      Eigen::RowVectorXd row;
      read_output(value[i], lf[i], lf2[i], row);
      lglf.row(i) = row;
      coords[2 * i] = value[i];
      coords[2 * i + 1] = lf[i];
    }
  };
  read_outputs(static_cast<long>(lambda_count_), e.lambda, e.Lf_lambda, e.Lf2_lambda, e.LgLf_lambda,
               e.xi);
  e.has_pi = pi_count_ > 0;
  read_outputs(static_cast<long>(pi_count_), e.pi, e.Lf_pi, e.Lf2_pi, e.LgLf_pi, e.eta);
  return e;
}

void Evaluator::kinematics(const Eigen::VectorXd& q, Eigen::VectorXd& y,
                           Eigen::MatrixXd& dh) const {
  const long n = static_cast<long>(model_.dof()), p = static_cast<long>(model_.outputs());
  const std::vector<double> out = kinematics_(inputs_q(q));
  const double* c = out.data();
  y = take(c, p, 1);
  dh = take(c, p, n);
}

std::optional<Eigen::MatrixXd> Evaluator::input_field(const Eigen::VectorXd& q) const {
  const long n = static_cast<long>(model_.dof()), m = static_cast<long>(model_.inputs());
  const std::vector<double> out = actuation_(inputs_q(q));
  const double* c = out.data();
  const Eigen::MatrixXd M = take(c, n, n);
  const Eigen::MatrixXd B = take(c, n, m);
  return solve_mass(M, B);
}

Eigen::MatrixXd Evaluator::mass(const Eigen::VectorXd& q) const {
  const long n = static_cast<long>(model_.dof());
  const std::vector<double> out = actuation_(inputs_q(q));
  const double* c = out.data();
  return take(c, n, n);
}

Eigen::MatrixXd Evaluator::damping(const Eigen::VectorXd& q) const {
  const long n = static_cast<long>(model_.dof());
  const Eigen::VectorXd at_rest = evaluate(q, Eigen::VectorXd::Zero(n)).dissipation;
  Eigen::MatrixXd d(n, n);
  for (long j = 0; j < n; ++j)
    d.col(j) = evaluate(q, Eigen::VectorXd::Unit(n, j)).dissipation - at_rest;
  return d;
}

std::optional<PathLocal> Evaluator::project(const Eigen::VectorXd& y) const {
  PathLocal l{};
  if (spline_->project(y, l) != PathResult::ok) return std::nullopt;
  return l;
}

Eigen::VectorXd Evaluator::constraint(const Eigen::VectorXd& y) const {
  const long p = static_cast<long>(model_.outputs());
  if (spline_) {
    const auto l = project(y);
    Eigen::VectorXd s(p - 1);
    for (long i = 0; i + 1 < p; ++i)
      s[i] = l ? l->lambda[i] : std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  const std::vector<double> out = path_(inputs_y(y));
  const double* c = out.data();
  return take(c, static_cast<long>(lambda_count_), 1);
}

Eigen::MatrixXd Evaluator::constraint_jacobian(const Eigen::VectorXd& y) const {
  const long p = static_cast<long>(model_.outputs());
  if (spline_) {
    const auto l = project(y);
    Eigen::MatrixXd j(p - 1, p);
    for (long k = 0; k + 1 < p; ++k) {
      for (long i = 0; i < p; ++i)
        j(k, i) = l ? l->grad_lambda[k * p + i] : std::numeric_limits<double>::quiet_NaN();
    }
    return j;
  }
  const std::vector<double> out = path_(inputs_y(y));
  const long rows = static_cast<long>(lambda_count_);
  const double* c = out.data() + rows;
  return take(c, rows, p);
}

std::optional<double> Evaluator::projection(const Eigen::VectorXd& y) const {
  if (spline_) {
    const auto l = project(y);
    return l ? std::optional<double>(l->theta) : std::nullopt;
  }
  if (!model_.projection) return std::nullopt;
  const std::vector<double> out = path_(inputs_y(y));
  return out.back();
}

Eigen::VectorXd Evaluator::curve(double theta) const {
  if (spline_) return spline_->point(theta);
  return curve(Eigen::VectorXd::Constant(1, theta));
}

Eigen::VectorXd Evaluator::curve(const Eigen::VectorXd& parameters) const {
  if (spline_) return spline_->point(parameters[0]);
  std::vector<double> in = params_;
  in.insert(in.end(), parameters.data(), parameters.data() + parameters.size());
  const std::vector<double> out = curve_(in);
  return Eigen::Map<const Eigen::VectorXd>(out.data(), static_cast<long>(out.size()));
}

double seed_spread(const Model& model, const Evaluator& ev, double fallback) {
  if (ev.spline() == nullptr || model.seed.empty()) return fallback;
  Eigen::VectorXd y;
  Eigen::MatrixXd dh;
  ev.kinematics(
      Eigen::Map<const Eigen::VectorXd>(model.seed.data(), static_cast<long>(model.seed.size())), y,
      dh);
  return std::min(fallback, 0.4 * ev.spline()->tube_radius() / dh.colwise().norm().sum());
}

double value_at_parameters(const Model& model, const GiNaC::ex& e,
                           const std::vector<double>& params) {
  GiNaC::exmap values;
  for (std::size_t i = 0; i < model.parameters.size(); ++i) {
    values[model.parameters[i].symbol] = params[i];
  }
  const GiNaC::ex v = GiNaC::evalf(e.subs(values));
  if (!GiNaC::is_a<GiNaC::numeric>(v)) return std::numeric_limits<double>::quiet_NaN();
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

}  // namespace pfgen
