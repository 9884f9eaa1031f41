#include "pfgen/analysis/along_path.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "pfgen/analysis/inverse_kinematics.hpp"

namespace pfgen {

using GiNaC::ex;

namespace {

// A singular value below this fraction of the largest one counts as zero (rank loss).
constexpr double kRankTolerance = 1e-8;

std::vector<double> sample_points(double a, double b, int samples, bool closed) {
  std::vector<double> t;
  for (int k = 0; k < samples; ++k) {
    t.push_back(closed ? a + (b - a) * k / samples : a + (b - a) * k / (samples - 1));
  }
  return t;
}

}  // namespace

bool regular_level_set(const Evaluator& ev, const Eigen::VectorXd& y, const Eigen::MatrixXd& s,
                       double length_scale) {
  const long p = y.size();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(s);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv.size() == p - 1 && sv[p - 2] > 1e-10 * std::max(sv[0], 1e-300))) return false;
  // How fast ds changes over the path's length: a gradient that is small beside it is a
  // rounding error of zero (s = y2^3 - y1^3 at the origin, s = f^2 all along f = 0), which
  // the ratio of ds's own singular values cannot tell for p = 2.
  const double h = 1e-4 * length_scale;
  double change = 0.0;
  for (long i = 0; i < p; ++i) {
    const Eigen::VectorXd e = Eigen::VectorXd::Unit(p, i) * h;
    change =
        std::max(change, (ev.constraint_jacobian(y + e) - ev.constraint_jacobian(y - e)).norm() /
                             (2 * h) * length_scale);
  }
  return sv[p - 2] > kRankTolerance * (sv[0] + change);
}

PointMargins point_margins(const Model& model, const Evaluator& ev, const Eigen::VectorXd& q,
                           const Eigen::VectorXd& tangent, double length_scale) {
  const long m = static_cast<long>(model.inputs()), p = static_cast<long>(model.outputs());
  PointMargins pm;
  Eigen::VectorXd y;
  Eigen::MatrixXd dh;
  ev.kinematics(q, y, dh);
  const auto gv = ev.input_field(q);
  // A mass matrix that is not positive definite is no mechanical system (a negative mass):
  // the conditions are moot there.
  const Eigen::VectorXd mass_eigenvalues =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(ev.mass(q), Eigen::EigenvaluesOnly)
          .eigenvalues();
  pm.min_mass_eigenvalue = mass_eigenvalues[0];
  if (!gv || !(mass_eigenvalues[0] > 0)) {
    pm.mass_positive_definite = false;
    return pm;
  }
  const Eigen::MatrixXd a = dh * *gv;
  const Eigen::MatrixXd s = ev.constraint_jacobian(y);
  if (!regular_level_set(ev, y, s, length_scale)) {
    pm.regular_path = false;
    return pm;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd_s(s, Eigen::ComputeFullV);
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

namespace {

// One run of the along-path check: the samples (inverse kinematics continued along theta,
// margins at each), then bisection of the sign changes of square determinants between
// samples, then the verdicts.
class AlongPathCheck {
 public:
  AlongPathCheck(const Model& model, const Evaluator& ev)
      : model_(model),
        ev_(ev),
        begin_(value_at_parameters(model, model.interval_begin->value, ev.parameters())),
        end_(value_at_parameters(model, model.interval_end->value, ev.parameters())),
        thetas_(sample_points(begin_, end_, model.samples, model.closed)),
        ik_([&ev](const Eigen::VectorXd& q, Eigen::VectorXd& y,
                  Eigen::MatrixXd& dh) { ev.kinematics(q, y, dh); },
            free_coordinates(model.dof(), model.hold)),
        step_(1e-6 * std::max(1.0, end_ - begin_)),
        length_(path_extent()) {
    result_.samples = model.samples;
    result_.min_margin_3_15 = std::numeric_limits<double>::infinity();
  }

  AlongPathResult run() {
    sample_the_path();
    bisect_sign_changes();
    return finish();
  }

 private:
  struct Sample {
    double theta;
    Eigen::VectorXd q;
    PointMargins margins;
    bool failed_3_15, failed_3_26;
  };

  Eigen::VectorXd curve(double t) const { return ev_.curve(t); }
  // The diameter of the sampled curve's bounding box: the length that makes ds comparable
  // with its change (regular_level_set). A path of one point borrows the unit.
  double path_extent() const {
    Eigen::VectorXd lo = curve(thetas_.front()), hi = lo;
    for (const double t : thetas_) {
      const Eigen::VectorXd y = curve(t);
      lo = lo.cwiseMin(y);
      hi = hi.cwiseMax(y);
    }
    const double d = (hi - lo).norm();
    return std::isfinite(d) && d > 0 ? d : 1.0;
  }
  Eigen::VectorXd tangent(double t) const {
    return (curve(t + step_) - curve(t - step_)) / (2 * step_);
  }
  static bool failed(double margin, double scale) { return !(margin > kRankTolerance * scale); }

  void add_failure(double theta, const Eigen::VectorXd& q, const std::string& condition,
                   double margin, int sample) {
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    ev_.kinematics(q, y, dh);
    result_.failures.push_back(PathFailure{theta, y, q, condition, margin, "", sample});
  }

  // A configuration the robot cannot take: a joint beyond the URDF's position limits.
  void add_joint_limit_failures(double theta, const Eigen::VectorXd& q, int sample) {
    for (std::size_t i = 0; i < model_.robot_joints().size(); ++i) {
      const ChainJoint& j = model_.robot_joints()[i];
      if (!j.lower || !j.upper) continue;
      const double v = q[static_cast<long>(i)];
      const double beyond = std::max(*j.lower - v, v - *j.upper);
      if (!(beyond > 0)) continue;
      add_failure(theta, q, "joint_limit", beyond, sample);
      result_.failures.back().joint = j.name;
      result_.joint_limits_ok = false;
    }
  }

  // Negative damping adds energy: R = 1/2 dq' D dq < 0 for some velocity.
  void add_dissipation_failure(double theta, const Eigen::VectorXd& q, int sample) {
    const Eigen::MatrixXd d = ev_.damping(q);
    if (!d.allFinite() || d.isZero(0.0)) return;
    const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                0.5 * (d + d.transpose()), Eigen::EigenvaluesOnly)
                                .eigenvalues()[0];
    if (!(smallest < -kRankTolerance * d.norm())) return;
    add_failure(theta, q, "dissipation", smallest, sample);
    result_.dissipation_ok = false;
  }

  // A configuration where M is singular or the path is not a regular level set: its own
  // failure kinds, and no margins. True when it was one.
  bool add_degenerate(double theta, const Eigen::VectorXd& q, const PointMargins& pm, int sample) {
    if (!pm.mass_positive_definite) {
      add_failure(theta, q, "mass_matrix", pm.min_mass_eigenvalue, sample);
      return true;
    }
    if (!pm.regular_path) {
      add_failure(theta, q, "path_regularity", 0.0, sample);
      return true;
    }
    return false;
  }

  void sample_the_path() {
    Eigen::VectorXd q_prev =
        Eigen::Map<const Eigen::VectorXd>(model_.seed.data(), static_cast<long>(model_.dof()));
    double theta_prev = thetas_.front();
    bool have_prev = false;
    for (int index = 0; index < static_cast<int>(thetas_.size()); ++index) {
      const double theta = thetas_[static_cast<std::size_t>(index)];
      const Eigen::VectorXd target = curve(theta);
      result_.max_constraint_residual =
          std::max(result_.max_constraint_residual, ev_.constraint(target).cwiseAbs().maxCoeff());
      const auto follow = [this](double t) { return curve(t); };
      // Until the first sample is reached, every solve starts from the seed (what
      // find_path_start does).
      IkResult r =
          have_prev ? ik_.follow(q_prev, theta_prev, theta, follow) : ik_.solve(q_prev, target);
      if (!r.converged) {
        result_.ik_failures.push_back(theta);
        continue;
      }
      if (!have_prev) {
        result_.start_theta = theta;
        result_.start_q = r.q;
      }
      q_prev = r.q;
      theta_prev = theta;
      have_prev = true;
      ++result_.reached;
      add_joint_limit_failures(theta, r.q, index);
      add_dissipation_failure(theta, r.q, index);
      const PointMargins pm = point_margins(model_, ev_, r.q, tangent(theta), length_);
      if (add_degenerate(theta, r.q, pm, index)) continue;
      Sample s{theta, r.q, pm, failed(pm.margin_3_15, pm.scale_3_15), false};
      result_.min_margin_3_15 = std::min(result_.min_margin_3_15, pm.margin_3_15);
      if (s.failed_3_15) add_failure(theta, r.q, "3.15", pm.margin_3_15, index);
      if (pm.margin_3_26) {
        result_.min_margin_3_26 =
            std::min(result_.min_margin_3_26.value_or(INFINITY), *pm.margin_3_26);
        s.failed_3_26 = failed(*pm.margin_3_26, pm.scale_3_26);
        if (s.failed_3_26) add_failure(theta, r.q, "3.26", *pm.margin_3_26, index);
      }
      samples_.push_back(s);
    }
  }

  // A square determinant that changes sign between two samples vanishes in between even
  // when no sample lands on the zero: locate it by bisection.
  void refine(const Sample& lo, const Sample& hi, bool for_315) {
    auto det = [&](const PointMargins& pm) { return for_315 ? pm.det_3_15 : pm.det_3_26; };
    double t0 = lo.theta, t1 = hi.theta;
    if (t1 < t0) t1 += end_ - begin_;  // wrap-around pair of a closed curve
    Eigen::VectorXd q0 = lo.q;
    const double d0 = det(lo.margins);
    PointMargins mid = lo.margins;
    Eigen::VectorXd q_mid = q0;
    double t_mid = t0;
    const auto follow = [this](double t) { return curve(t); };
    for (int it = 0; it < 50; ++it) {
      t_mid = 0.5 * (t0 + t1);
      IkResult r = ik_.follow(q0, t0, t_mid, follow);
      if (!r.converged) return;
      q_mid = r.q;
      mid = point_margins(model_, ev_, q_mid, tangent(t_mid), length_);
      // A singular M or an irregular path between the samples has no determinant to follow:
      // it is the failure found there.
      if (!mid.mass_positive_definite || !mid.regular_path) break;
      if ((det(mid) > 0) == (d0 > 0)) {
        t0 = t_mid;
        q0 = q_mid;
      } else {
        t1 = t_mid;
      }
    }
    const double theta = t_mid > end_ ? t_mid - (end_ - begin_) : t_mid;
    if (add_degenerate(theta, q_mid, mid, -1)) return;
    if (for_315) {
      result_.min_margin_3_15 = std::min(result_.min_margin_3_15, mid.margin_3_15);
      add_failure(theta, q_mid, "3.15", mid.margin_3_15, -1);
    } else if (mid.margin_3_26) {
      result_.min_margin_3_26 =
          std::min(result_.min_margin_3_26.value_or(INFINITY), *mid.margin_3_26);
      add_failure(theta, q_mid, "3.26", *mid.margin_3_26, -1);
    }
  }

  void bisect_sign_changes() {
    const bool square_315 = model_.inputs() + 1 == model_.outputs();
    const bool square_326 = model_.inputs() == model_.outputs();
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      const bool last = k + 1 == samples_.size();
      if (last && !(model_.closed && samples_.size() == thetas_.size())) break;
      const Sample& lo = samples_[k];
      const Sample& hi = samples_[last ? 0 : k + 1];
      if (square_315 && !lo.failed_3_15 && !hi.failed_3_15 &&
          lo.margins.det_3_15 * hi.margins.det_3_15 < 0) {
        refine(lo, hi, true);
      }
      if (square_326 && !lo.failed_3_26 && !hi.failed_3_26 &&
          lo.margins.det_3_26 * hi.margins.det_3_26 < 0) {
        refine(lo, hi, false);
      }
    }
  }

  AlongPathResult finish() {
    std::stable_sort(result_.failures.begin(), result_.failures.end(),
                     [](const PathFailure& x, const PathFailure& y) { return x.theta < y.theta; });
    if (!std::isfinite(result_.min_margin_3_15)) result_.min_margin_3_15 = 0.0;
    bool transversal_fail = !result_.ik_failures.empty();
    bool tangential_fail = model_.inputs() < model_.outputs();
    for (const auto& f : result_.failures) {
      // Their own verdicts: joint_limits_ok, dissipation_ok.
      if (f.condition == "joint_limit" || f.condition == "dissipation") continue;
      if (f.condition != "3.26") transversal_fail = true;
      if (f.condition == "3.26") tangential_fail = true;
    }
    result_.transversal_ok = !transversal_fail;
    result_.tangential_ok = !transversal_fail && !tangential_fail;
    return result_;
  }

  const Model& model_;
  const Evaluator& ev_;
  const double begin_, end_;
  const std::vector<double> thetas_;
  const InverseKinematics ik_;
  const double step_;    // of the central difference for the curve's tangent
  const double length_;  // path_extent()
  std::vector<Sample> samples_;
  AlongPathResult result_;
};

}  // namespace

AlongPathResult check_along_path(const Model& model, const Evaluator& ev) {
  return AlongPathCheck(model, ev).run();
}

std::optional<PathStart> find_path_start(const Model& model, const Evaluator& ev) {
  if (model.seed.empty() || !model.has_curve()) return std::nullopt;
  const double begin = value_at_parameters(model, model.interval_begin->value, ev.parameters());
  const double end = value_at_parameters(model, model.interval_end->value, ev.parameters());
  const InverseKinematics ik([&ev](const Eigen::VectorXd& q, Eigen::VectorXd& y,
                                   Eigen::MatrixXd& dh) { ev.kinematics(q, y, dh); },
                             free_coordinates(model.dof(), model.hold));
  const Eigen::VectorXd seed =
      Eigen::Map<const Eigen::VectorXd>(model.seed.data(), static_cast<long>(model.dof()));
  // The samples and the solves of AlongPathCheck::sample_the_path before its first success.
  for (const double theta : sample_points(begin, end, model.samples, model.closed)) {
    const IkResult r = ik.solve(seed, ev.curve(theta));
    if (r.converged) return PathStart{theta, r.q};
  }
  return std::nullopt;
}

}  // namespace pfgen
