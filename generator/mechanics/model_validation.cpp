#include "pfgen/mechanics/model_validation.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <random>

#include "pfgen/common/child_process.hpp"
#include "pfgen/common/diagnostics.hpp"
#include "pfgen/ir/numeric_function.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/mechanics/newton_euler.hpp"
#include "pfgen/model/exact_double.hpp"
#include "pfgen/model/model_loader.hpp"
#include "pfgen/symbolic/derivative.hpp"

namespace pfgen {
namespace {

using GiNaC::ex;

// Evaluates expressions of a model at pseudo-random points (fixed seed, so a verdict
// never changes from run to run). Symbolic identities that GiNaC cannot prove without
// a trigonometric simplifier (sin^2 + cos^2 = 1) are decided this way.
class Probe {
 public:
  explicit Probe(const Model& model) : model_(model), rng_(20261214u) {
    for (const auto& p : model.parameters) symbols_.push_back(p.symbol);
    for (const auto* list : {&model.q, &model.dq, &model.u, &model.y}) {
      for (const auto& s : *list) symbols_.push_back(s);
    }
  }

  // A fresh random point: q near the seed (or in [-1.5, 1.5]), dq, u, y in +-[0.5, 1.5].
  void next() {
    std::uniform_real_distribution<double> spread(-1.5, 1.5);
    std::uniform_real_distribution<double> mag(0.5, 1.5);
    std::bernoulli_distribution sign(0.5);
    auto nonzero = [&] { return (sign(rng_) ? 1.0 : -1.0) * mag(rng_); };
    point_.clear();
    for (const auto& p : model_.parameters) point_.push_back(p.value);
    for (std::size_t i = 0; i < model_.q.size(); ++i) {
      const double base = model_.seed.empty() ? 0.0 : model_.seed[i];
      point_.push_back(base + (model_.seed.empty() ? spread(rng_) : 0.2 * spread(rng_)));
    }
    for (std::size_t i = 0; i < model_.dq.size() + model_.u.size() + model_.y.size(); ++i) {
      point_.push_back(nonzero());
    }
  }

  void set(const GiNaC::realsymbol& s, double v) {
    for (std::size_t i = 0; i < symbols_.size(); ++i) {
      if (symbols_[i].is_equal(s)) point_[i] = v;
    }
  }

  // Values of several expressions at the point, through one compiled tape (GiNaC's
  // subs + evalf is far slower on large kinetic energies); nullopt where not finite.
  std::vector<std::optional<double>> values(const std::vector<ex>& exprs) const {
    const NumericFunction f(exprs, symbols_);
    std::vector<double> out(exprs.size());
    f.evaluate(point_.data(), out.data());
    std::vector<std::optional<double>> result;
    for (double v : out)
      result.push_back(std::isfinite(v) ? std::optional<double>(v) : std::nullopt);
    return result;
  }
  std::optional<double> value(const ex& e) const { return values({e})[0]; }

  const std::vector<ex>& symbols() const { return symbols_; }
  const std::vector<double>& point() const { return point_; }

  // The same for one matrix, its tape compiled once per Probe and matrix.
  std::vector<std::optional<double>> matrix_values(const GiNaC::matrix& m) const {
    auto it = tapes_->find(&m);
    if (it == tapes_->end()) {
      std::vector<ex> entries;
      for (unsigned i = 0; i < m.rows(); ++i) {
        for (unsigned j = 0; j < m.cols(); ++j) entries.push_back(m(i, j));
      }
      it = tapes_->emplace(&m, NumericFunction(entries, symbols_)).first;
    }
    std::vector<double> out(it->second.output_count());
    it->second.evaluate(point_.data(), out.data());
    std::vector<std::optional<double>> result;
    for (double v : out)
      result.push_back(std::isfinite(v) ? std::optional<double>(v) : std::nullopt);
    return result;
  }

 private:
  const Model& model_;
  std::mt19937 rng_;
  std::vector<ex> symbols_;
  std::vector<double> point_;
  // Shared by copies of the probe (a copy only moves the point).
  std::shared_ptr<std::map<const GiNaC::matrix*, NumericFunction>> tapes_ =
      std::make_shared<std::map<const GiNaC::matrix*, NumericFunction>>();
};

constexpr int kProbePoints = 4;
constexpr double kRelTol = 1e-9;

// |a - b| small relative to the scale of the terms.
bool close(double a, double b, double scale) {
  return std::abs(a - b) <= kRelTol * (std::abs(scale) + std::abs(a) + std::abs(b)) + 1e-300;
}

std::optional<Eigen::MatrixXd> numeric_matrix(const GiNaC::matrix& m, const Probe& probe) {
  const auto values = probe.matrix_values(m);
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (unsigned i = 0; i < m.rows(); ++i) {
    for (unsigned j = 0; j < m.cols(); ++j) {
      const auto& v = values[i * m.cols() + j];
      if (!v) return std::nullopt;
      out(i, j) = *v;
    }
  }
  return out;
}

std::string format_q(const Model& model, const Probe& probe) {
  std::string s;
  for (std::size_t i = 0; i < model.q.size(); ++i) {
    auto v = probe.value(model.q[i]);
    s += fmt::format("{}{}", i ? ", " : "", v ? fmt::format("{:.6g}", *v) : "?");
  }
  return s;
}

bool positive_definite(const Eigen::MatrixXd& m) {
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (m + m.transpose()));
  return llt.info() == Eigen::Success;
}

void check_kinetic(const Model& model, const GiNaC::matrix& kinetic_mass, Diagnostics& diag) {
  const ex& k = model.kinetic.value;
  const SourcePos pos = model.kinetic.pos;
  Probe probe(model);
  GiNaC::exmap at_rest;
  for (const auto& s : model.dq) at_rest[s] = 0;
  // K, K at rest and dK/ddq_i at rest, evaluated through one compiled tape at every point.
  GiNaC::matrix scalars(static_cast<unsigned>(model.dq.size() + 2), 1);
  try {
    scalars(0, 0) = k;
    scalars(1, 0) = k.subs(at_rest);
    for (std::size_t i = 0; i < model.dq.size(); ++i) {
      scalars(static_cast<unsigned>(i + 2), 0) = derivative(k, model.dq[i]).subs(at_rest);
    }
  } catch (const std::exception& e) {
    // GiNaC evaluates 1/dq at dq = 0 eagerly (found by fuzzing).
    diag.error(pos, fmt::format("[lagrangian].kinetic is not defined at zero velocity ({}): it "
                                "must be a quadratic form 1/2 dq' M(q) dq",
                                e.what()));
    return;
  }
  const GiNaC::matrix& m = kinetic_mass;
  bool constant_reported = false, linear_reported = false, quadratic_reported = false;
  for (int point = 0; point < kProbePoints; ++point) {
    probe.next();
    const auto values = probe.matrix_values(scalars);
    const auto& kv = values[0];
    if (!kv) continue;
    const auto& k0v = values[1];
    if (k0v && !constant_reported && !close(*k0v, 0.0, *kv)) {
      diag.error(pos,
                 "[lagrangian].kinetic must vanish at zero velocity: it has terms free of "
                 "the velocities");
      constant_reported = true;
    }
    for (std::size_t i = 0; i < model.dq.size() && !linear_reported; ++i) {
      const auto& lin = values[i + 2];
      if (lin && !close(*lin, 0.0, *kv)) {
        diag.error(pos, fmt::format("[lagrangian].kinetic has terms linear in the velocities "
                                    "(dK/d{} is not zero at rest)",
                                    model.dq[i].get_name()));
        linear_reported = true;
      }
    }
    // K = 1/2 dq' M dq with M free of dq.
    auto mv = numeric_matrix(m, probe);
    if (!mv || quadratic_reported) continue;
    Eigen::VectorXd dq(model.dq.size());
    for (std::size_t i = 0; i < model.dq.size(); ++i) dq[i] = *probe.value(model.dq[i]);
    const double quadratic = 0.5 * dq.dot(*mv * dq);
    bool depends = false;
    Probe other = probe;
    for (std::size_t i = 0; i < model.dq.size(); ++i) other.set(model.dq[i], 0.7 * dq[i] + 0.3);
    if (auto mv2 = numeric_matrix(m, other)) {
      depends = !((*mv2 - *mv).norm() <= kRelTol * (mv->norm() + 1e-300));
    }
    if (constant_reported || linear_reported) continue;  // already explained
    if (depends || !close(quadratic, *kv, *kv)) {
      diag.error(pos,
                 "[lagrangian].kinetic is not a quadratic form in the velocities "
                 "(K = 1/2 dq' M(q) dq)");
      quadratic_reported = true;
    }
  }
}

void check_mass_symmetric(const Model& model, Diagnostics& diag) {
  Probe probe(model);
  const std::size_t n = model.dof();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const ex diff = model.mass[i][j].value - model.mass[j][i].value;
      if (diff.is_zero()) continue;
      bool symmetric = true;
      for (int point = 0; point < kProbePoints && symmetric; ++point) {
        probe.next();
        auto d = probe.value(diff);
        auto a = probe.value(model.mass[i][j].value);
        if (d && a && !close(*d, 0.0, *a)) symmetric = false;
      }
      if (!symmetric) {
        diag.error(model.mass[j][i].pos,
                   fmt::format("[equations].mass is not symmetric: entry [{}][{}] differs from "
                               "[{}][{}]",
                               j, i, i, j));
      }
    }
  }
}

// M at a probe's point; nullopt where an entry is not finite.
using MassAt = std::function<std::optional<Eigen::MatrixXd>(const Probe&)>;

// A negative parameter whose sign alone makes M indefinite at the probe's point (with its
// magnitude M is positive definite there): the error is the parameter's, and is put there.
void blame_negative_parameters(const Model& model, const MassAt& mass_at, const Probe& probe,
                               const std::string& what, Diagnostics& diag) {
  for (const Parameter& p : model.parameters) {
    if (!(p.value < 0) || p.pos.line == 0) continue;
    Probe flipped = probe;
    GiNaC::exmap values;
    for (const Parameter& other : model.parameters) {
      // Parameters defined by others (I1 = m1*l1^2/12) follow the flipped value.
      double v = &other == &p ? -p.value : other.value;
      if (&other != &p && other.is_derived()) {
        const ex e = GiNaC::evalf(other.definition.subs(values));
        if (GiNaC::is_a<GiNaC::numeric>(e)) v = GiNaC::ex_to<GiNaC::numeric>(e).to_double();
      }
      values[other.symbol] = v;
      flipped.set(other.symbol, v);
    }
    const auto m = mass_at(flipped);
    if (!m || !positive_definite(*m)) continue;
    diag.error(p.pos, fmt::format("parameter {} = {:.6g} makes {} indefinite at q = ({}); with "
                                  "{} = {:.6g} it is positive definite",
                                  p.name, p.value, what, format_q(model, probe), p.name, -p.value));
  }
}

void check_mass_positive(const Model& model, const MassAt& mass_at, SourcePos pos,
                         const std::string& what, Diagnostics& diag) {
  Probe probe(model);
  if (!model.seed.empty()) {
    probe.next();
    for (std::size_t i = 0; i < model.q.size(); ++i) probe.set(model.q[i], model.seed[i]);
    auto m = mass_at(probe);
    if (!m || !positive_definite(*m)) {
      diag.error(pos, fmt::format("{} is not positive definite at the configuration "
                                  "[check].seed = ({})",
                                  what, format_q(model, probe)));
      blame_negative_parameters(model, mass_at, probe, what, diag);
    }
    return;
  }
  for (int point = 0; point < kProbePoints; ++point) {
    probe.next();
    auto m = mass_at(probe);
    if (m && positive_definite(*m)) return;
  }
  diag.error(pos, fmt::format("{} is not positive definite (e.g. at q = ({}))", what,
                              format_q(model, probe)));
  blame_negative_parameters(model, mass_at, probe, what, diag);
}

MassAt symbolic_mass(const GiNaC::matrix& mass) {
  return [&mass](const Probe& probe) { return numeric_matrix(mass, probe); };
}

// M of a [robot] chain from its Newton–Euler sweeps, on one tape for every point.
MassAt robot_mass(const Model& model) {
  auto tape = std::make_shared<std::optional<NumericFunction>>();
  return [&model, tape](const Probe& probe) -> std::optional<Eigen::MatrixXd> {
    if (!*tape) {
      tape->emplace(probe.symbols(), [&](ir::Graph& graph, ir::Lowering& lowering) {
        return NewtonEuler(graph, model, [&](const ex& e) { return lowering.lower(e); })
            .mass_matrix();
      });
    }
    const auto n = static_cast<long>(model.dof());
    std::vector<double> out((**tape).output_count());
    (**tape).evaluate(probe.point().data(), out.data());
    Eigen::MatrixXd m(n, n);
    for (long i = 0; i < n; ++i) {
      for (long j = 0; j < n; ++j) {
        const double v = out[static_cast<std::size_t>(i * n + j)];
        if (!std::isfinite(v)) return std::nullopt;
        m(i, j) = v;
      }
    }
    return m;
  };
}

void check_forces(const Model& model, Diagnostics& diag) {
  const GiNaC::matrix b = input_matrix(model.forces, model.u);
  const std::size_t n = model.forces.size(), m = model.u.size();
  // Forces, B = d forces / du and u, each through one tape at every point.
  GiNaC::matrix forces(static_cast<unsigned>(n), 1), inputs(static_cast<unsigned>(m), 1);
  for (std::size_t i = 0; i < n; ++i) forces(static_cast<unsigned>(i), 0) = model.forces[i].value;
  for (std::size_t j = 0; j < m; ++j) inputs(static_cast<unsigned>(j), 0) = model.u[j];
  std::vector<bool> linear(n, true), homogeneous(n, true);
  Probe probe(model);
  for (int point = 0; point < kProbePoints; ++point) {
    probe.next();
    const auto fv = probe.matrix_values(forces);
    const auto bv = probe.matrix_values(b);
    const auto uv = probe.matrix_values(inputs);
    // Linearity: the derivative must not change when the inputs do.
    Probe other = probe;
    for (std::size_t j = 0; j < m; ++j) {
      if (uv[j]) other.set(model.u[j], 2.0 * *uv[j] - 0.25);
    }
    const auto bv2 = other.matrix_values(b);
    for (std::size_t i = 0; i < n; ++i) {
      if (!linear[i] || !homogeneous[i] || !fv[i]) continue;
      double bu = 0.0, scale = std::abs(*fv[i]);
      bool ok = true;
      for (std::size_t j = 0; j < m && ok; ++j) {
        const auto& bij = bv[i * m + j];
        ok = bij && uv[j];
        if (!ok) break;
        bu += *bij * *uv[j];
        scale += std::abs(*bij * *uv[j]);
        if (bv2[i * m + j] && !close(*bij, *bv2[i * m + j], std::abs(*bij))) linear[i] = false;
      }
      if (ok && linear[i] && !close(*fv[i], bu, scale)) homogeneous[i] = false;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!linear[i]) {
      diag.error(model.forces[i].pos,
                 fmt::format("{} is not linear in the inputs", model.forces[i].where));
    } else if (!homogeneous[i]) {
      diag.error(model.forces[i].pos,
                 fmt::format("{} has a term without inputs: forces must be linear and "
                             "homogeneous in u (move it to the potential or the damping)",
                             model.forces[i].where));
    }
  }
}

void check_interval(const Model& model, Diagnostics& diag) {
  Probe probe(model);
  probe.next();
  for (std::size_t i = 0; i < model.set_parameters.size(); ++i) {
    const Model::SetParameter& sp = model.set_parameters[i];
    if (!sp.begin || !sp.end) continue;
    const std::string where = model.set_parameters.size() == 1
                                  ? "[path].interval"
                                  : fmt::format("[path].interval[{}]", i);
    auto a = probe.value(sp.begin->value);
    auto b = probe.value(sp.end->value);
    if (!a) diag.error(sp.begin->pos, where + "[0] is not a finite real number");
    if (!b) diag.error(sp.end->pos, where + "[1] is not a finite real number");
    if (a && b && !(*a < *b)) diag.error(sp.begin->pos, where + " must satisfy begin < end");
  }
}

// The points where the curve is sampled: 64 along a path, an 8-per-parameter grid over a
// set's box (the end of a closed parameter left out: it is its begin).
std::vector<std::vector<double>> curve_samples(const Model& model, const Probe& probe) {
  const std::size_t c = model.set_parameters.size();
  const int per = c == 1 ? 64 : 8;
  std::vector<std::vector<double>> axes;
  for (const Model::SetParameter& sp : model.set_parameters) {
    const auto a = probe.value(sp.begin->value);
    const auto b = probe.value(sp.end->value);
    if (!a || !b || !(*a < *b)) return {};  // reported by check_interval
    std::vector<double> axis;
    for (int i = 0; i < per; ++i) axis.push_back(*a + (*b - *a) * i / (sp.closed ? per : per - 1));
    axes.push_back(axis);
  }
  std::vector<std::vector<double>> points{{}};
  for (const auto& axis : axes) {
    std::vector<std::vector<double>> next;
    for (const auto& point : points) {
      for (const double v : axis) {
        next.push_back(point);
        next.back().push_back(v);
      }
    }
    points = std::move(next);
  }
  return points;
}

// "theta = 0.5" on a path, "u = 0.5, v = 1.2" on a set.
std::string at_parameters(const Model& model, const std::vector<double>& values) {
  std::string s;
  for (std::size_t i = 0; i < values.size(); ++i)
    s += fmt::format("{}{} = {:.6g}", i ? ", " : "", model.set_parameters[i].name, values[i]);
  return s;
}

// The set must be a regular level set where the curve runs (ds/dy of full rank p - c:
// otherwise the transversal output lambda = s o h has no well-defined relative degree,
// Section 3.1) and the curve must lie on it. Checked at sample points of the parameters' box.
void check_path(const Model& model, Diagnostics& diag) {
  if (!model.has_curve() || model.set_parameters.empty()) return;
  for (const auto& sp : model.set_parameters) {
    if (!sp.begin || !sp.end) return;
  }
  const std::size_t p = model.y.size(), rows = model.constraint.size(),
                    c = model.set_parameters.size();
  if (model.curve.size() != p || rows + c != p) return;
  GiNaC::exmap on_curve;
  for (std::size_t k = 0; k < p; ++k) on_curve[model.y[k]] = model.curve[k].value;
  std::vector<ex> exprs, symbols;
  for (const auto& e : model.curve) exprs.push_back(e.value);
  for (const auto& e : model.constraint) {
    exprs.push_back(e.value.subs(on_curve));
    for (std::size_t k = 0; k < p; ++k)
      exprs.push_back(derivative(e.value, model.y[k]).subs(on_curve));
  }
  for (const auto& par : model.parameters) symbols.push_back(par.symbol);
  for (const auto& sp : model.set_parameters) symbols.push_back(sp.symbol);
  const NumericFunction f(exprs, symbols);
  std::vector<double> in;
  for (const auto& par : model.parameters) in.push_back(par.value);
  Probe probe(model);
  probe.next();
  std::vector<double> out(exprs.size());
  for (const std::vector<double>& point : curve_samples(model, probe)) {
    in.resize(model.parameters.size());
    in.insert(in.end(), point.begin(), point.end());
    f.evaluate(in.data(), out.data());
    const Eigen::Map<const Eigen::VectorXd> y(out.data(), static_cast<long>(p));
    std::string where;
    for (std::size_t k = 0; k < p; ++k) where += fmt::format("{}{:.6g}", k ? ", " : "", y[k]);
    const std::string at = at_parameters(model, point);
    if (!y.allFinite()) {
      diag.error(model.curve[0].pos, fmt::format("[path].curve is not finite at {}", at));
      return;
    }
    Eigen::VectorXd s(static_cast<long>(rows));
    Eigen::MatrixXd ds(static_cast<long>(rows), static_cast<long>(p));
    for (std::size_t j = 0; j < rows; ++j) {
      s[static_cast<long>(j)] = out[p + j * (p + 1)];
      for (std::size_t k = 0; k < p; ++k)
        ds(static_cast<long>(j), static_cast<long>(k)) = out[p + j * (p + 1) + 1 + k];
    }
    if (!s.allFinite() || !ds.allFinite()) {
      diag.error(model.constraint[0].pos,
                 fmt::format("[path].constraint or its gradient is not finite on the curve at "
                             "{} (y = ({}))",
                             at, where));
      return;
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ds);
    const auto& sigma = svd.singularValues();
    const double scale = std::max(1.0, y.norm());
    if (sigma[sigma.size() - 1] <= 1e-9 * std::max(1.0, sigma[0])) {
      diag.error(model.constraint[0].pos,
                 fmt::format("[path].constraint is not regular on the curve: {} at {} (y = ({})); "
                             "the {} must be a regular level set",
                             rows == 1 ? std::string("its gradient vanishes")
                                       : fmt::format("ds/dy has rank below {}", rows),
                             at, where, c == 1 ? "path" : "set"));
      return;
    }
    // |s| / smallest singular value bounds the distance from y to the level set, to
    // first order.
    const double distance = s.norm() / sigma[sigma.size() - 1];
    if (distance > 1e-6 * scale) {
      diag.error(model.curve[0].pos,
                 fmt::format("[path].curve leaves [path].constraint: at {}, y = ({}) is "
                             "{:.3g} away from s(y) = 0",
                             at, where, distance));
      return;
    }
  }
}
}  // namespace

GiNaC::matrix validate_model(const Model& model) {
  Diagnostics diagnostics(model.file);
  announce_stage("checking the model's expressions");
  GiNaC::matrix kinetic_mass(0, 0);  // stays empty for a [robot] model
  try {
    if (model.robot) {
      // K is a sum of bodies' kinetic energies by construction, and each URDF inertial was
      // checked; what is left is a joint that moves no mass (M singular).
      check_mass_positive(model, robot_mass(model), model.kinetic.pos,
                          "the mass matrix of the [robot] chain", diagnostics);
    } else if (model.form == ModelForm::kLagrangian) {
      kinetic_mass = mass_from_kinetic(model.kinetic.value, model.dq);
      const std::size_t before = diagnostics.count();
      check_kinetic(model, kinetic_mass, diagnostics);
      if (diagnostics.count() == before) {
        check_mass_positive(model, symbolic_mass(kinetic_mass), model.kinetic.pos,
                            "the mass matrix of [lagrangian].kinetic", diagnostics);
      }
    } else {
      const std::size_t before = diagnostics.count();
      check_mass_symmetric(model, diagnostics);
      if (diagnostics.count() == before) {
        GiNaC::matrix m(static_cast<unsigned>(model.dof()), static_cast<unsigned>(model.dof()));
        for (unsigned i = 0; i < model.dof(); ++i) {
          for (unsigned j = 0; j < model.dof(); ++j) m(i, j) = model.mass[i][j].value;
        }
        check_mass_positive(model, symbolic_mass(m), model.mass[0][0].pos, "[equations].mass",
                            diagnostics);
      }
    }
    check_forces(model, diagnostics);
    check_interval(model, diagnostics);
    check_path(model, diagnostics);
  } catch (const std::bad_alloc&) {
    throw;  // the memory budget
  } catch (const RangeError& e) {
    throw range_input_error(model, e);
  } catch (const std::exception& e) {
    // GiNaC refusing an operation (a pole, a division by zero) on the model's expressions.
    diagnostics.error(fmt::format("the model's expressions cannot be derived: {}", e.what()));
  }
  if (diagnostics.has_errors()) throw InputError(diagnostics);
  return kinetic_mass;
}

Model load_valid_model(const std::string& path) {
  Model model = load_model(path);
  validate_model(model);
  return model;
}

Model load_valid_model_from_string(const std::string& text, const std::string& path) {
  Model model = load_model_from_string(text, path);
  validate_model(model);
  return model;
}

}  // namespace pfgen
