#include "pfgen/app/emission_check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include "pfgen/common/diagnostics.hpp"

namespace pfgen {
namespace {

constexpr int kStates = 3;
// The two routes round differently (symbolic simplification against sweeps on the graph);
// a wrong slot or a missing term is off by far more than this, relative to the largest entry.
constexpr double kTolerance = 1e-8;

struct State {
  Eigen::VectorXd q, dq, u, ddq;
};

// Deterministic states around the seed (generation stays reproducible byte for byte).
State state(const Model& model, int k) {
  const long n = static_cast<long>(model.dof()), m = static_cast<long>(model.inputs());
  State s{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(m), Eigen::VectorXd(n)};
  for (long i = 0; i < n; ++i) {
    const double seed =
        model.seed.size() == model.dof() ? model.seed[static_cast<std::size_t>(i)] : 0.0;
    s.q[i] = seed + 0.05 * (k + 1) * std::sin(1.3 * static_cast<double>(i) + k);
    s.dq[i] = 0.5 * std::cos(0.7 * static_cast<double>(i) + 2.0 * k);
    s.ddq[i] = 0.4 * std::cos(1.1 * static_cast<double>(i) - k);
  }
  for (long j = 0; j < m; ++j) s.u[j] = 0.3 * std::sin(0.9 * static_cast<double>(j) + 3.0 * k);
  return s;
}

// The size of what each node of the lowered graph sums: |c0| + sum |c_i| |arg_i| for a sum,
// the product of the operands' sizes for a product (a divisor by its value), |value| for the
// rest. The emitted route rounds relative to these, so a quantity that cancels to nothing
// (the gravity of a counterbalanced arm, exactly 0) is compared relative to them.
std::vector<double> term_sizes(const ir::Graph& graph, const std::vector<double>& values) {
  std::vector<double> size(graph.size(), 0.0);
  for (std::size_t id = 0; id < graph.size(); ++id) {
    const ir::Node& n = graph.node(static_cast<int>(id));
    const auto arg = [&](std::size_t k) { return static_cast<std::size_t>(n.args[k]); };
    switch (n.op) {
      case ir::Op::kAdd: {
        double s = std::abs(n.value);
        for (std::size_t k = 0; k < n.args.size(); ++k) s += std::abs(n.coeffs[k]) * size[arg(k)];
        size[id] = s;
        break;
      }
      case ir::Op::kMul: {
        double s = std::abs(n.value);
        for (std::size_t k = 0; k < n.args.size(); ++k) {
          s *= n.coeffs[k] > 0 ? size[arg(k)] : 1.0 / std::abs(values[arg(k)]);
        }
        size[id] = s;
        break;
      }
      case ir::Op::kPowInt:
        size[id] = std::pow(size[arg(0)], n.value);
        break;
      default:
        size[id] = std::abs(values[id]);
    }
  }
  return size;
}

Eigen::VectorXd flat(const Eigen::MatrixXd& a) {  // row-major, as the emitted arrays
  Eigen::VectorXd v(a.size());
  for (long i = 0; i < a.rows(); ++i) {
    for (long j = 0; j < a.cols(); ++j) v[i * a.cols() + j] = a(i, j);
  }
  return v;
}

class Checker {
 public:
  Checker(const Model& model, const Evaluator& evaluator) : model_(model), evaluator_(evaluator) {
    const std::vector<double>& values = evaluator.parameters();
    for (std::size_t i = 0; i < model.parameters.size() && i < values.size(); ++i) {
      parameter_values_[model.parameters[i].symbol] = values[i];
    }
  }

  void operator()(const LoweredQuantity& lowered) const {
    for (int k = 0; k < kStates; ++k) check_at(lowered, state(model_, k));
  }

 private:
  void check_at(const LoweredQuantity& lowered, const State& s) const {
    const Evaluation ev = evaluator_.evaluate(s.q, s.dq);
    if (ev.mass_singular) return;
    const std::optional<Reference> found = reference(lowered, s, ev);
    if (!found) return;
    const Eigen::VectorXd* expected = &found->value;
    const std::vector<double> in = inputs(lowered, s);
    // A waypoint path's projection results are inputs the checker does not set (NaN): a
    // quantity that reads them is left to the self-test.
    const bool unset = std::any_of(in.begin(), in.end(), [](double v) { return std::isnan(v); });
    const std::vector<double> values = ir::evaluate(*lowered.graph, in);
    if (static_cast<long>(lowered.nodes.size()) != expected->size()) {
      throw InternalError(fmt::format("{}: {} has {} entries, not {}", lowered.function,
                                      quantity_name(lowered.quantity), lowered.nodes.size(),
                                      expected->size()));
    }
    if (!expected->allFinite() || !std::isfinite(found->scale)) return;  // it cannot tell here
    const std::vector<double> sizes = term_sizes(*lowered.graph, values);
    double emitted_scale = 0;
    for (const int node : lowered.nodes) {
      const double size = sizes[static_cast<std::size_t>(node)];
      if (std::isfinite(size)) emitted_scale = std::max(emitted_scale, size);
    }
    const double scale =
        std::max({expected->cwiseAbs().maxCoeff(), found->scale, emitted_scale, 1e-12});
    for (long i = 0; i < expected->size(); ++i) {
      const double got =
          values[static_cast<std::size_t>(lowered.nodes[static_cast<std::size_t>(i)])];
      if (std::isnan(got) && unset) return;
      if (!(std::abs(got - (*expected)[i]) <= kTolerance * scale)) {
        throw InternalError(fmt::format(
            "the emitted {} would compute {} wrong: entry {} is {:.10g} where the model "
            "gives {:.10g} (q = [{}]); nothing was written",
            lowered.function, quantity_name(lowered.quantity), i, got, (*expected)[i],
            fmt::join(s.q.data(), s.q.data() + s.q.size(), ", ")));
      }
    }
  }

  // The value of an input symbol at s, or nullopt for one the checker does not know.
  std::optional<double> slot_value(const GiNaC::ex& symbol, const State& s) const {
    const auto p = parameter_values_.find(symbol);
    if (p != parameter_values_.end()) return p->second;
    for (std::size_t i = 0; i < model_.dof(); ++i) {
      if (symbol.is_equal(model_.q[i])) return s.q.size() ? s.q[static_cast<long>(i)] : 0.0;
      if (symbol.is_equal(model_.dq[i])) return s.dq.size() ? s.dq[static_cast<long>(i)] : 0.0;
    }
    for (std::size_t j = 0; j < model_.inputs(); ++j) {
      if (symbol.is_equal(model_.u[j])) return s.u.size() ? s.u[static_cast<long>(j)] : 0.0;
    }
    return std::nullopt;
  }

  std::vector<double> inputs(const LoweredQuantity& lowered, const State& s) const {
    std::vector<double> in(lowered.inputs->names.size(), std::numeric_limits<double>::quiet_NaN());
    for (const auto& [symbol, slot] : lowered.inputs->symbols) {
      if (const std::optional<double> v = slot_value(symbol, s))
        in[static_cast<std::size_t>(slot)] = *v;
    }
    if (lowered.acceleration >= 0) {
      for (long i = 0; i < s.ddq.size(); ++i) {
        in[static_cast<std::size_t>(lowered.acceleration + i)] = s.ddq[i];
      }
    }
    return in;
  }

  // The quantity's value by the Evaluator's route, and the size of the terms it is a sum of:
  // a difference of large terms (a stiff spring's acceleration against the drift it cancels)
  // is only as accurate as they are, so the tolerance is relative to them.
  struct Reference {
    Eigen::VectorXd value;
    double scale = 0;
  };

  static double largest(const Eigen::VectorXd& v) { return v.size() ? v.cwiseAbs().maxCoeff() : 0; }
  static Reference plain(const Eigen::VectorXd& v) { return Reference{v, largest(v)}; }

  std::optional<Reference> reference(const LoweredQuantity& lowered, const State& s,
                                     const Evaluation& ev) const {
    const Eigen::VectorXd bias = ev.C * s.dq + ev.dissipation + ev.G;
    const Eigen::VectorXd bias_terms =
        ev.C.cwiseAbs() * s.dq.cwiseAbs() + ev.dissipation.cwiseAbs() + ev.G.cwiseAbs();
    switch (lowered.quantity) {
      case Quantity::mass:
        return plain(flat(ev.M));
      case Quantity::coriolis:
        return plain(flat(ev.C));
      case Quantity::gravity:
        return plain(ev.G);
      case Quantity::dissipation:
        return plain(ev.dissipation);
      case Quantity::input:
        return plain(flat(ev.B));
      case Quantity::output:
        return plain(ev.y);
      case Quantity::output_jacobian:
        return plain(flat(ev.dh));
      case Quantity::bias_forces:
        return Reference{bias, largest(bias_terms)};
      case Quantity::inverse_dynamics:
        return Reference{ev.M * s.ddq + bias,
                         largest(ev.M.cwiseAbs() * s.ddq.cwiseAbs() + bias_terms)};
      case Quantity::rhs_with_u:
        return Reference{ev.B * s.u - bias, largest(ev.B.cwiseAbs() * s.u.cwiseAbs() + bias_terms)};
      case Quantity::rhs_free:
        return Reference{-bias, largest(bias_terms)};
      case Quantity::lie_f:
      case Quantity::velocity_term: {
        const long rows = static_cast<long>(lowered.nodes.size());
        Eigen::VectorXd lie(ev.Lf_lambda.size() + (ev.has_pi ? ev.Lf_pi.size() : 0));
        Eigen::VectorXd lie2(lie.size());
        lie << ev.Lf_lambda, (ev.has_pi ? ev.Lf_pi : Eigen::VectorXd());
        lie2 << ev.Lf2_lambda, (ev.has_pi ? ev.Lf2_pi : Eigen::VectorXd());
        if (rows > lie.size()) return std::nullopt;
        if (lowered.quantity == Quantity::lie_f) return plain(lie.head(rows));
        // Lf^2 phi = dq' Hess(phi) dq + grad(phi) . ddq_free, and grad(phi) . dq = Lf phi is
        // checked above; grad(phi) itself is not in the Evaluation, so take it from
        // LgLf phi = grad(phi) M^-1 B only when that determines it (B invertible).
        return velocity_reference(ev, lie2.head(rows), rows);
      }
    }
    return std::nullopt;
  }

  // dq' Hess(phi) dq = Lf^2 phi - grad(phi) . f_v with f_v = M^-1 (-C dq - dR - G): the
  // gradient from LgLf phi = grad(phi) g_v when g_v = M^-1 B is square and invertible. Its
  // accuracy is that of the terms subtracted, times g_v's condition (the inverse).
  static std::optional<Reference> velocity_reference(const Evaluation& ev,
                                                     const Eigen::VectorXd& lie2, long rows) {
    const long n = ev.q.size();
    if (ev.B.rows() != ev.B.cols()) return std::nullopt;
    Eigen::MatrixXd lglf(ev.LgLf_lambda.rows() + (ev.has_pi ? ev.LgLf_pi.rows() : 0), ev.B.cols());
    lglf << ev.LgLf_lambda, (ev.has_pi ? ev.LgLf_pi : Eigen::MatrixXd(0, ev.B.cols()));
    const Eigen::MatrixXd gv = ev.g.bottomRows(n);
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(gv);
    if (!lu.isInvertible() || !(lu.rcond() > 1e-8)) return std::nullopt;
    const Eigen::MatrixXd grad = lglf.topRows(rows) * lu.inverse();
    const Eigen::VectorXd terms = lie2.cwiseAbs() + grad.cwiseAbs() * ev.f.tail(n).cwiseAbs();
    return Reference{lie2 - grad * ev.f.tail(n), largest(terms) / lu.rcond()};
  }

  const Model& model_;
  const Evaluator& evaluator_;
  std::map<GiNaC::ex, double, GiNaC::ex_is_less> parameter_values_;
};

}  // namespace

QuantityCheck emission_check(const Model& model, const Evaluator& evaluator) {
  auto checker = std::make_shared<Checker>(model, evaluator);
  return [checker](const LoweredQuantity& lowered) { (*checker)(lowered); };
}

}  // namespace pfgen
