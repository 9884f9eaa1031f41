#include "pfgen/analysis/along_path.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "pfgen/analysis/inverse_kinematics.hpp"

namespace pfgen {

using GiNaC::ex;

namespace {

// A singular value below this fraction of the largest one counts as zero (rank loss).
constexpr double kRankTolerance = 1e-8;

double constant_value(const ex& e, const Model& model, const std::vector<double>& params) {
  GiNaC::exmap values;
  for (std::size_t i = 0; i < model.parameters.size(); ++i)
    values[model.parameters[i].symbol] = params[i];
  const ex v = GiNaC::evalf(e.subs(values));
  if (!GiNaC::is_a<GiNaC::numeric>(v)) return std::numeric_limits<double>::quiet_NaN();
  return GiNaC::ex_to<GiNaC::numeric>(v).to_double();
}

std::vector<double> sample_points(double a, double b, int samples, bool closed) {
  std::vector<double> t;
  for (int k = 0; k < samples; ++k) {
    t.push_back(closed ? a + (b - a) * k / samples : a + (b - a) * k / (samples - 1));
  }
  return t;
}

}  // namespace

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

}  // namespace pfgen
