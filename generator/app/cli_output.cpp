#include "pfgen/app/cli_output.hpp"

#include <fmt/format.h>

#include "pfgen/common/json_writer.hpp"
#include "pfgen/common/text_safety.hpp"

namespace pfgen {

namespace {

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

}  // namespace

bool all_finite(const Evaluation& e) {
  auto ok = [](const Eigen::MatrixXd& m) { return m.allFinite(); };
  bool finite = ok(e.M) && ok(e.C) && ok(e.G) && ok(e.dissipation) && ok(e.B) && ok(e.y) &&
                ok(e.dh) && ok(e.f) && ok(e.g) && ok(e.lambda) && ok(e.Lf_lambda) &&
                ok(e.Lf2_lambda) && ok(e.LgLf_lambda);
  if (e.has_pi) {
    finite = finite && ok(e.pi) && ok(e.Lf_pi) && ok(e.Lf2_pi) && ok(e.LgLf_pi);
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
  if (e.has_pi && e.pi.size() == 1) {
    // A path: pi is a number (and LgLf_pi a row), as before sets existed.
    w.key("pi").number(e.pi[0]);
    w.key("Lf_pi").number(e.Lf_pi[0]);
    w.key("Lf2_pi").number(e.Lf2_pi[0]);
    w.key("LgLf_pi").vector(Eigen::RowVectorXd(e.LgLf_pi.row(0)));
    w.key("eta").vector(e.eta);
  } else if (e.has_pi) {
    // A set of dimension c: c components, LgLf_pi c x m.
    w.key("pi").vector(e.pi);
    w.key("Lf_pi").vector(e.Lf_pi);
    w.key("Lf2_pi").vector(e.Lf2_pi);
    w.key("LgLf_pi").matrix(e.LgLf_pi);
    w.key("eta").vector(e.eta);
  }
  w.end_object();
  return w.str();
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
  if (r.tube) {
    w.key("waypoint_tube").begin_object();
    w.key("radius").number(r.tube->radius);
    w.key("smallest_radius_of_curvature").number(r.tube->curvature_radius);
    w.key("seed_distance");
    if (r.tube->seed_distance) {
      w.number(*r.tube->seed_distance);
    } else {
      w.null();
    }
    w.key("ok").boolean(r.tube->ok());
    w.end_object();
  }
  w.key("along_path");
  if (!r.along_path) {
    w.null();
    w.key("along_path_note").string(r.along_path_note);
  } else {
    const AlongPathResult& a = *r.along_path;
    const bool set = a.set_dimension > 1;
    w.begin_object();
    // A set of dimension c > 1 (docs/sets.md) says so; a path's keys are as they were.
    if (set) w.key("set_dimension").integer(static_cast<long>(a.set_dimension));
    w.key("samples").integer(a.samples);
    w.key("reached").integer(a.reached);
    w.key("checked").string(
        "numerically, at the samples (sign changes of square determinants "
        "located by bisection)");
    w.key("transversal_ok").boolean(a.transversal_ok);
    w.key("tangential_ok").boolean(a.tangential_ok);
    w.key("joint_limits_ok").boolean(a.joint_limits_ok);
    w.key("dissipation_ok").boolean(a.dissipation_ok);
    // Where the inverse kinematics first reached the path from the seed: the branch taken.
    w.key("start");
    if (a.start_theta) {
      w.begin_object();
      w.key("theta").number(*a.start_theta);
      if (set) w.key("parameters").vector(a.start_parameters);
      w.key("q").vector(a.start_q);
      w.end_object();
    } else {
      w.null();
    }
    // No margin at all when no sample was reached (the inverse-kinematics failures say why).
    w.key("min_margin_3_15");
    if (a.reached > 0) {
      w.number(a.min_margin_3_15);
    } else {
      w.null();
    }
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
      if (set) w.key("parameters").vector(f.parameters);
      w.key("y").vector(f.y);
      w.key("q").vector(f.q);
      w.key("condition").string(f.condition);
      w.key("margin").number(f.margin);
      if (!f.joint.empty()) w.key("joint").string(f.joint);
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
    if (set) {
      for (const Eigen::VectorXd& at : a.ik_failure_points) w.vector(at);
    } else {
      for (double t : a.ik_failures) w.number(t);
    }
    w.end_array();
    w.key("max_constraint_residual").number(a.max_constraint_residual);
    w.end_object();
  }
  w.end_object();
  return w.str();
}

std::string check_text(const Model& model, const CheckReport& r) {
  std::string s = fmt::format("model {} ({})\n", model.name, model.file);
  s += fmt::format("N = {} coordinates, m = {} inputs, p = {} outputs, n = {} states\n", r.dof,
                   r.inputs, r.outputs, r.states);
  s += fmt::format("path following manifold: dimension n* = {}\n", r.manifold_dim);
  s += fmt::format("vector relative degree {{2,...,2}} of lambda (Lg lambda = 0): {}\n",
                   yes_no(r.relative_degree));
  if (r.set_dimension > 1) {
    const std::size_t rows = r.outputs - r.set_dimension;
    s += fmt::format("a set of dimension c = {}: lambda has p-c = {} component{}, pi {}\n",
                     r.set_dimension, rows, rows == 1 ? "" : "s", r.set_dimension);
  }
  s += fmt::format("transverse feedback linearization feasible (m >= p-{}): {}\n",
                   r.set_dimension > 1 ? "c" : "1", yes_no(r.transversal_feasible));
  s += fmt::format("tangential linearization feasible ({}): {}\n",
                   r.set_dimension > 1 ? "m >= p" : "m > p-1", yes_no(r.tangential_feasible));
  s += condition_text("(3.15)", r.condition_3_15);
  s += condition_text("(3.26)", r.condition_3_26);
  if (r.tube) {
    s += fmt::format(
        "waypoint path: tube of unique projection {:.6g} (smallest radius of curvature "
        "{:.6g})\n",
        r.tube->radius, r.tube->curvature_radius);
    if (r.tube->seed_distance) {
      s += fmt::format("  the seed's output is {:.6g} from the path: {}\n", *r.tube->seed_distance,
                       r.tube->ok() ? "inside the tube"
                                    : "FAILS, outside the tube (the controller starts only "
                                      "inside it; move [check].seed closer)");
    }
  }
  if (!r.along_path) return s + r.along_path_note + "\n";
  const AlongPathResult& a = *r.along_path;
  // "theta = 0.5" on a path; "u = 0.5, v = 1.2" on a set.
  const auto at = [&](double theta, const Eigen::VectorXd& parameters) {
    if (a.set_dimension == 1) return fmt::format("{} = {:.6g}", model.theta_name, theta);
    std::string t;
    for (long i = 0; i < parameters.size(); ++i) {
      t += fmt::format("{}{} = {:.6g}", i ? ", " : "",
                       model.set_parameters[static_cast<std::size_t>(i)].name, parameters[i]);
    }
    return t;
  };
  if (a.set_dimension == 1) {
    s += fmt::format("along the path ({} samples, checked numerically):\n", a.samples);
  } else {
    std::string grid;
    for (std::size_t k = 0; k < a.set_dimension; ++k)
      grid += fmt::format("{}{}", k ? " x " : "", a.samples);
    s += fmt::format(
        "over the set of dimension {} (a {} grid of its parameters, checked "
        "numerically):\n",
        a.set_dimension, grid);
  }
  if (a.start_theta) {
    // The margins depend on the branch the inverse kinematics took from the seed.
    std::string q;
    for (long i = 0; i < a.start_q.size(); ++i)
      q += fmt::format("{}{:.6g}", i ? ", " : "", a.start_q[i]);
    s += fmt::format("  starts at {} with q = ({}) (reached from [check].seed)\n",
                     at(*a.start_theta, a.start_parameters), q);
  }
  if (a.reached == 0) {
    s += fmt::format(
        "  (3.15) transversal: FAILS, no configuration on the {} was reached "
        "(inverse kinematics failed at every sample)\n",
        a.set_dimension == 1 ? "path" : "set");
  } else {
    s += fmt::format("  (3.15) transversal: {}, smallest margin {:.6g}\n",
                     a.transversal_ok ? "holds" : "FAILS", a.min_margin_3_15);
  }
  if (a.min_margin_3_26) {
    s += fmt::format("  (3.26) tangential: {}, smallest margin {:.6g}\n",
                     a.tangential_ok ? "holds" : "FAILS", *a.min_margin_3_26);
  }
  if (!model.robot_joints().empty()) {
    s += fmt::format("  joint limits: {}\n", a.joint_limits_ok ? "respected" : "EXCEEDED");
  }
  if (!a.dissipation_ok) {
    s += "  dissipation: NEGATIVE, R < 0 for some velocity (the damping adds energy)\n";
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
    std::string what = f.condition;
    if (!f.joint.empty()) {
      what += fmt::format(": {} beyond its limit by {:.3g}", display_text(f.joint), f.margin);
    } else if (f.condition == "mass_matrix" || f.condition == "dissipation") {
      what += fmt::format(": smallest eigenvalue {:.3g}", f.margin);
    }
    const std::string where = a.set_dimension == 1
                                  ? fmt::format("{} = {:.9g}", model.theta_name, f.theta)
                                  : at(f.theta, f.parameters);
    s += fmt::format("  fails ({}) at {}: y = ({}), q = ({})\n", what, where, y, q);
  }
  if (!a.ik_failures.empty()) {
    const std::string first =
        a.set_dimension == 1 ? fmt::format("{} = {:.9g}", model.theta_name, a.ik_failures.front())
                             : at(0.0, a.ik_failure_points.front());
    s += fmt::format("  inverse kinematics failed to reach the {} at {} sample(s), first at {}\n",
                     a.set_dimension == 1 ? "path" : "set", a.ik_failures.size(), first);
  }
  if (a.max_constraint_residual > 1e-8) {
    s += fmt::format("  warning: the curve leaves s(y) = 0 (max |s(sigma(theta))| = {:.3g})\n",
                     a.max_constraint_residual);
  }
  return s;
}

}  // namespace pfgen
