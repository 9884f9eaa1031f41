#include "pfgen/report/report.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "pfgen/common/child_process.hpp"
#include "pfgen/common/folder_output.hpp"
#include "pfgen/common/text_safety.hpp"
#include "pfgen/symbolic/condition_simplify.hpp"
#include "pfgen/symbolic/expression_size.hpp"

namespace pfgen {
namespace {

using GiNaC::ex;

// LaTeX of an expression, or its size when it is too long to read.
std::string tex(const ex& e) {
  const std::size_t size = expression_size(e, kReportMaxNodes);
  if (size > kReportMaxNodes) return fmt::format("\\text{{(more than {} nodes)}}", kReportMaxNodes);
  std::ostringstream os;
  os << GiNaC::latex << e;
  return os.str();
}

// An entry as shown: with sin^2 + cos^2 = 1 and the angle-sum identities applied when it is
// small enough for that to be quick (M of a two-link arm: l1^2 sin(q1)^2 + l1^2 cos(q1)^2
// is l1^2).
ex displayed(const ex& e) {
  constexpr std::size_t kSimplifiedNodes = 2000;
  return expression_size(e, kSimplifiedNodes) <= kSimplifiedNodes ? simplify_for_display(e) : e;
}

std::string tex_matrix(const GiNaC::matrix& m) {
  std::string s = "\\begin{bmatrix}";
  for (unsigned i = 0; i < m.rows(); ++i) {
    for (unsigned j = 0; j < m.cols(); ++j) s += (j ? " & " : "") + tex(displayed(m(i, j)));
    s += i + 1 < m.rows() ? " \\\\ " : "";
  }
  return s + "\\end{bmatrix}";
}

std::string numbers(const Eigen::MatrixXd& m) {
  std::string s = "\\begin{bmatrix}";
  for (long i = 0; i < m.rows(); ++i) {
    for (long j = 0; j < m.cols(); ++j) s += fmt::format("{}{:.6g}", j ? " & " : "", m(i, j));
    s += i + 1 < m.rows() ? " \\\\ " : "";
  }
  return s + "\\end{bmatrix}";
}

std::string names(const SymbolList& symbols) {
  std::string s;
  for (std::size_t i = 0; i < symbols.size(); ++i) s += (i ? ", " : "") + symbols[i].get_name();
  return s;
}

// "theta = 0.5" on a path, "u = 0, v = 0.18" on a set.
std::string parameters_text(const Model& m, const Eigen::VectorXd& parameters, double theta) {
  if (m.set_dimension() == 1 || parameters.size() != static_cast<long>(m.set_parameters.size()))
    return fmt::format("{} = {:.6g}", m.theta_name, theta);
  std::string s;
  for (long k = 0; k < parameters.size(); ++k) {
    s += fmt::format("{}{} = {:.6g}", k ? ", " : "",
                     m.set_parameters[static_cast<std::size_t>(k)].name, parameters[k]);
  }
  return s;
}

std::string condition_text(const char* label, const SymbolicCondition& c) {
  std::string s = fmt::format("- **{}**: ", label);
  if (!c.applies) return s + "ruled out by the counts of inputs and outputs.\n";
  if (c.expression) {
    s += fmt::format("holds where `{}` ≠ 0{}, with `{}` = `{}`.", c.form,
                     c.sufficient_only ? " (sufficient)" : "", c.form, *c.expression);
  }
  if (!c.note.empty()) s += " " + c.note + ".";
  return s + "\n";
}

std::string header_section(const Model& m, const std::string& generator_version) {
  std::string s;
  s += fmt::format("# Derivation report: {}\n\n", m.name);
  // The description and the path are the user's text: escaped, so that they cannot add
  // headings, HTML, code fences or math to the report.
  s += fmt::format("Model file {} (content hash fnv1a64:{}), written by pfgen {}. ",
                   markdown_text(m.file), m.content_hash, generator_version);
  if (!m.description.empty()) s += fmt::format("Description: {}. ", markdown_text(m.description));
  s += fmt::format(
      "Expressions of more than {} nodes are shown by their size; equation numbers are "
      "those of Hladio's thesis.\n\n",
      kReportMaxNodes);

  return s;
}

std::string model_section(const Model& m, const CheckReport& r) {
  std::string s;
  s += "## The model\n\n";
  s += "| quantity | value |\n|---|---|\n";
  s += fmt::format("| coordinates q (N = {}) | {} |\n", m.dof(), names(m.q));
  s += fmt::format("| velocities | {} |\n", names(m.dq));
  s += fmt::format("| inputs u (m = {}) | {} |\n", m.inputs(), names(m.u));
  s += fmt::format("| outputs y (p = {}) | {} |\n", m.outputs(), names(m.y));
  s += fmt::format("| states n = 2N | {} |\n", r.states);
  s += fmt::format("| form | {} |\n\n", m.form == ModelForm::kLagrangian
                                            ? "Lagrangian (kinetic, potential, dissipation)"
                                            : "explicit equations of motion");
  if (!m.parameters.empty()) {
    s += "| parameter | value |\n|---|---|\n";
    for (const auto& prm : m.parameters) s += fmt::format("| {} | {:.9g} |\n", prm.name, prm.value);
    s += "\n";
  }

  return s;
}

std::string mechanics_section(const Mechanics& mech) {
  std::string s;
  s += "## Mechanics (3.8)\n\n";
  s += "M(q) q̈ + C(q, q̇) q̇ + ∂R/∂q̇ + G(q) = B(q) u, with C from the Christoffel symbols "
       "of M (unless given):\n\n";
  if (mech.has_symbolic_dynamics()) {
    s += fmt::format("$$M(q) = {}$$\n\n", tex_matrix(mech.mass));
    s += fmt::format("$$C(q, \\dot q) = {}$$\n\n", tex_matrix(mech.coriolis));
    s += fmt::format("$$G(q) = {}, \\quad \\frac{{\\partial R}}{{\\partial \\dot q}} = {}$$\n\n",
                     tex_matrix(mech.gravity), tex_matrix(mech.dissipation));
  } else {
    s += "M, C, G and ∂R/∂q̇ of this [robot] chain are computed by recursive Newton–Euler "
         "sweeps over its links (in the emitted code and in every number below), not as "
         "symbolic matrices: those of a chain of more than " +
         std::to_string(kSymbolicRobotDof) + " joints are too large to print.\n\n";
  }
  s += fmt::format("$$B(q) = {}$$\n\n", tex_matrix(mech.input));

  return s;
}

std::string state_space_section(const Model& m, const Evaluator& ev, const CheckReport& r) {
  std::string s;
  s += "## State space (3.10)\n\n";
  s += "$$f(x) = \\begin{bmatrix} \\dot q \\\\ M^{-1}(q)\\,(-C \\dot q - \\partial R/\\partial "
       "\\dot q - G) \\end{bmatrix}, \\qquad g(x) = \\begin{bmatrix} 0 \\\\ M^{-1}(q) B(q) "
       "\\end{bmatrix}$$\n\n";
  s += "M⁻¹ is not expanded symbolically (it swells beyond small systems); the emitted code "
       "solves with M numerically (LDLᵀ).";
  // On the path, where the decoupling matrix means something (the seed is only where the
  // inverse kinematics starts, and may be far from the path: the five-bar's is the circle's
  // centre, where pi is singular).
  const bool on_path = r.along_path && r.along_path->start_theta;
  if (on_path || !m.seed.empty()) {
    Eigen::VectorXd q(static_cast<long>(m.dof()));
    for (std::size_t i = 0; i < m.dof(); ++i) q[static_cast<long>(i)] = m.seed[i];
    if (on_path) q = r.along_path->start_q;
    const Evaluation e = ev.evaluate(q, Eigen::VectorXd::Zero(q.size()));
    s += on_path
             ? fmt::format(
                   " At the {}'s start, {} (the configuration the inverse "
                   "kinematics reached from the seed), $q = {}^T$, $\\dot q = 0$:\n\n",
                   m.set_dimension() == 1 ? "path" : "set",
                   parameters_text(m, r.along_path->start_parameters, *r.along_path->start_theta),
                   numbers(q.transpose()))
             : " At the seed $q = " + numbers(q.transpose()) + "^T$, $\\dot q = 0$:\n\n";
    s += fmt::format("$$f = {}^T, \\quad g = {}$$\n\n", numbers(e.f.transpose()), numbers(e.g));
    s += fmt::format(
        "$$\\text{{decoupling matrix (3.4)/(3.24)}}: \\; {}$$\n\n",
        numbers(e.has_pi ? Eigen::MatrixXd((Eigen::MatrixXd(e.LgLf_lambda.rows() + e.LgLf_pi.rows(),
                                                            e.LgLf_lambda.cols())
                                                << e.LgLf_lambda,
                                            e.LgLf_pi)
                                               .finished())
                         : e.LgLf_lambda));
  } else {
    s += "\n\n";
  }

  return s;
}

std::string virtual_outputs_section(const Model& m, const ControlQuantities& c) {
  std::string s;
  s += "## Virtual outputs\n\n";
  if (c.numeric_path) {
    // No expression s(y): the spline and the projection are numeric (docs/paths.md).
    s += fmt::format(
        "$$h(q) = {}$$\n\nThe path is the C2 cubic spline through the {} waypoints of the "
        "model ({}, in the chord length). {} and $\\pi = \\varpi(y) = \\theta^*(y)$ the position "
        "of the closest point; both, and "
        "their gradient and Hessian in $y$, come from the emitted projection, and their Lie "
        "derivatives from composing those with $h$: $\\nabla_q \\lambda = "
        "(\\partial h/\\partial q)^T \\nabla_y \\lambda$, $L_f \\lambda = \\nabla_y "
        "\\lambda \\cdot \\dot y$, $\\dot q^T \\nabla^2_q \\lambda\\, \\dot q = \\dot y^T "
        "\\nabla^2_y \\lambda\\, \\dot y + \\nabla_y \\lambda \\cdot (\\dot q^T \\nabla^2_q h\\, "
        "\\dot q)$.\n\n",
        tex_matrix(c.output), m.waypoints->points.size(),
        m.closed ? "closed, periodic" : "open, natural ends",
        m.outputs() == 2 ? "$\\lambda$ is the signed distance of $y = h(q)$ to it"
                         : "$\\lambda = (\\lambda_1, \\lambda_2)$ are the components of $y - "
                           "\\sigma(\\theta^*)$ "
                           "along the two normals of the path's frame (nearly rotation-minimizing, "
                           "docs/paths.md)");
    return s;
  }
  s += fmt::format("$$h(q) = {}, \\qquad s(y) = {}$$\n\n", tex_matrix(c.output),
                   tex_matrix(c.constraint));
  auto virtual_output = [&](const char* name, const VirtualOutput& v) {
    std::string t = fmt::format("$${0} = {1}$$\n\n", name, tex(v.value));
    if (!c.symbolic_derivatives) {
      return t + fmt::format(
                     "Its gradient, $L_f {0}$ and $\\dot q^T \\frac{{\\partial^2 {0}}}{{\\partial "
                     "q^2}} \\dot q$ are computed by algorithmic differentiation of this "
                     "expression's graph (a chain's link positions are too long to differentiate "
                     "symbolically).\n\n",
                     name);
    }
    t += fmt::format(
        "$$\\frac{{\\partial {0}}}{{\\partial q}} = {1}^T, \\qquad L_f {0} = "
        "\\frac{{\\partial {0}}}{{\\partial q}} \\dot q$$\n\n",
        name, tex_matrix(v.gradient.transpose()));
    t += fmt::format(
        "$$L_f^2 {0} = \\dot q^T \\frac{{\\partial^2 {0}}}{{\\partial q^2}} \\dot q + "
        "\\frac{{\\partial {0}}}{{\\partial q}} f_v, \\quad \\dot q^T "
        "\\frac{{\\partial^2 {0}}}{{\\partial q^2}} \\dot q = {1}, \\quad L_g L_f {0} = "
        "\\frac{{\\partial {0}}}{{\\partial q}} M^{{-1}} B$$\n\n",
        name, tex(v.velocity_term));
    return t;
  };
  for (std::size_t k = 0; k < c.lambda.size(); ++k) {
    s += virtual_output(fmt::format("\\lambda_{{{}}}", k + 1).c_str(), c.lambda[k]);
  }
  for (std::size_t k = 0; k < c.pi.size() && k < m.projections.size(); ++k) {
    const bool one = c.pi.size() == 1;
    s += one ? fmt::format("Projection: $$\\varpi(y) = {}$$\n\n", tex(m.projections[k].value))
             : fmt::format("Projection {}: $$\\varpi_{{{}}}(y) = {}$$\n\n", k + 1, k + 1,
                           tex(m.projections[k].value));
    const std::string name = one ? std::string("\\pi") : fmt::format("\\pi_{{{}}}", k + 1);
    s += virtual_output(name.c_str(), c.pi[k]);
  }
  s += fmt::format("L_g λ = 0 identically (relative degree 2 of λ): **{}**. L_g π = 0: **{}**.\n\n",
                   c.lg_lambda_zero ? "yes" : "no", c.lg_pi_zero ? "yes" : "no");

  return s;
}

std::string conditions_section(const Model& m, const CheckReport& r) {
  std::string s;
  s += "## Conditions\n\n";
  const std::size_t c = m.set_dimension();
  if (c == 1) {
    s += fmt::format(
        "Transverse feedback linearization needs m ≥ p − 1 ({}), tangential control "
        "m > p − 1 ({}). The path following manifold has dimension n* = {}.\n\n",
        r.transversal_feasible ? "yes" : "no", r.tangential_feasible ? "yes" : "no",
        r.manifold_dim);
  } else {
    // docs/sets.md: lambda has p - c components, pi has c.
    s += fmt::format(
        "The output is kept on a set of dimension c = {} (λ has p − c = {} component{}, π has "
        "{}). Transverse feedback linearization needs m ≥ p − c ({}), tangential control "
        "m ≥ p ({}). The set following manifold has dimension n* = {}. (3.15) is the rank "
        "condition rank [dh·g_v | K] = p, K an orthonormal basis of ker(ds/dy).\n\n",
        c, m.outputs() - c, m.outputs() - c == 1 ? "" : "s", c,
        r.transversal_feasible ? "yes" : "no", r.tangential_feasible ? "yes" : "no",
        r.manifold_dim);
  }
  s += condition_text("(3.15) (Theorem 3.3.1, transversal)", r.condition_3_15);
  s += condition_text("(3.26) (Theorem 3.3.5, tangential; with (3.15) equivalent to (3.22))",
                      r.condition_3_26);
  s += "\n";
  if (r.tube) {
    s += fmt::format(
        "The waypoint path's tube of unique projection has radius {:.6g} (its smallest radius "
        "of curvature is {:.6g}): the controller works for outputs closer to the path than "
        "that.{}\n\n",
        r.tube->radius, r.tube->curvature_radius,
        r.tube->seed_distance
            ? fmt::format(" The seed's output is {:.6g} from the path: **{}**.",
                          *r.tube->seed_distance, r.tube->ok() ? "inside" : "outside (FAILS)")
            : std::string());
  }
  if (r.along_path) {
    const AlongPathResult& a = *r.along_path;
    if (c == 1) {
      s += fmt::format(
          "Along the path, at {} samples of the curve (inverse kinematics from the "
          "seed, with continuation):\n\n",
          a.samples);
    } else {
      s += fmt::format(
          "Over the set, at the {} points of a grid of {} per parameter (inverse kinematics "
          "from the seed, continued between neighbours):\n\n",
          a.grid.size(), a.samples);
    }
    s += fmt::format("- (3.15) transversal: **{}**, smallest margin {:.6g}\n",
                     a.transversal_ok ? "holds" : "fails", a.min_margin_3_15);
    if (a.min_margin_3_26) {
      s += fmt::format("- (3.26) tangential: **{}**, smallest margin {:.6g}\n",
                       a.tangential_ok ? "holds" : "fails", *a.min_margin_3_26);
    }
    for (const auto& f : a.failures) {
      const std::string at =
          c == 1 ? fmt::format("θ = {:.9g}", f.theta) : parameters_text(m, f.parameters, f.theta);
      s += fmt::format(
          "- ({}) fails at {}, y = {}\n", f.condition, at,
          fmt::format("({:.6g})", fmt::join(f.y.data(), f.y.data() + f.y.size(), ", ")));
    }
    if (!a.ik_failures.empty()) {
      s += fmt::format("- the {} was not reached at {} samples\n", c == 1 ? "path" : "set",
                       a.ik_failures.size());
    }
    s += "\n";
  } else {
    s += r.along_path_note + ".\n\n";
  }

  return s;
}

std::string map_section(const Model& m, const std::optional<SingularityMap>& map) {
  std::string s;
  s += "## Singularity map\n\n";
  if (map && m.set_dimension() > 1) {
    s += fmt::format(
        "![singularity map](singularity_map.png)\n\n"
        "Over the {}×{} points of {} ({}): σ_min/σ_max of dh·g_v ((3.26), left) and of "
        "[dh·g_v | K] ((3.15), right) at q̇ = 0, at the configurations check's inverse "
        "kinematics reached. Dark: below {:g}, the condition fails. Blank: not reached. Blue "
        "circles: zeros of the panel's square determinant that check located between grid "
        "points. {} points reached; (3.26) fails at {} and has {} zeros between them, (3.15) "
        "fails at {} and has {}. Data: `map.dat`, `path.dat` (the zeros, one block per "
        "condition); script: `singularity_map.gp`.\n",
        map->grid, map->grid, map->plane_text, map->window_text, kMapFailureRatio,
        map->reachable_count, map->failing_3_26, map->located_3_26.size(), map->failing_3_15,
        map->located_3_15.size());
  } else if (map) {
    s += fmt::format(
        "![singularity map](singularity_map.png)\n\n"
        "Over {}×{} points of {} ({}): σ_min/σ_max of dh·g_v ((3.26), left) and of "
        "[dh·g_v | κ] ((3.15), right) at q̇ = 0, on the branch of the inverse kinematics "
        "through the path{}. Dark: below {:g}, the condition fails.{} Blank: not reached. {} "
        "points reached; (3.26) fails at {}, (3.15) at {}. Data: `map.dat`, `path.dat`; "
        "script: `singularity_map.gp`.\n",
        map->grid, map->grid, map->plane_text, map->window_text,
        m.hold.empty() ? "" : " (held coordinates at their seed values)", kMapFailureRatio,
        m.inputs() == m.outputs()
            ? " Black dots: det(dh·g_v) changes sign between neighbouring points on one branch, "
              "so (3.26) fails between them."
            : "",
        map->reachable_count, map->failing_3_26, map->failing_3_15);
  } else if (m.set_dimension() > 2) {
    s += "Not drawn: the map over a set's parameters is drawn for sets of dimension 2.\n";
  } else {
    s += "Not drawn: the map needs a `[path].curve` and a `[check].seed`.\n";
  }
  return s;
}

}  // namespace

std::string report_markdown(const Derivation& d, const Evaluator& ev, const CheckReport& r,
                            const std::optional<SingularityMap>& map,
                            const std::string& generator_version) {
  return header_section(d.model, generator_version) + model_section(d.model, r) +
         mechanics_section(d.mechanics) + state_space_section(d.model, ev, r) +
         virtual_outputs_section(d.model, d.control) + conditions_section(d.model, r) +
         map_section(d.model, map);
}

ReportWritten write_report(const NamedTexts& files, const std::string& dir, bool force) {
  std::set<std::string> ours = {"singularity_map.png"};
  for (const auto& f : files) ours.insert(f.first);
  const std::filesystem::path target = output_folder(dir);
  refuse_foreign_files(
      target, force,
      [&ours](const std::filesystem::path& file) {
        return ours.count(file.filename().string()) != 0;
      },
      "which is not part of a report");
  ReportWritten written;
  written.warning = replace_folder(target, files, [&](const std::filesystem::path& temp) {
    if (ours.count("singularity_map.gp") == 0) return;
    written.drawn = run_program({"gnuplot", "singularity_map.gp"}, temp.string()) &&
                    std::filesystem::exists(temp / "singularity_map.png");
  });
  return written;
}

}  // namespace pfgen
