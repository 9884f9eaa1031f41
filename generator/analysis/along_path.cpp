#include "pfgen/analysis/along_path.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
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
  const long p = y.size(), rows = s.rows();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(s);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(rows >= 1 && sv.size() == rows && sv[rows - 1] > 1e-10 * std::max(sv[0], 1e-300)))
    return false;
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
  return sv[rows - 1] > kRankTolerance * (sv[0] + change);
}

// An orthonormal basis of ker(ds/dy) (the last c right singular vectors of s), rotated onto
// the curve's tangents: Gram–Schmidt of their projections, so that it moves continuously
// over the set (the singular vectors of a repeated singular value need not).
Eigen::MatrixXd kernel_basis(const Eigen::MatrixXd& s, const Eigen::MatrixXd& tangents) {
  const long c = tangents.cols();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(s, Eigen::ComputeFullV);
  const Eigen::MatrixXd v = svd.matrixV().rightCols(c);
  Eigen::MatrixXd k = v * (v.transpose() * tangents);
  for (long j = 0; j < c; ++j) {
    // A degenerate parameterization (a pole of a sphere) gives no direction here: the
    // singular vectors are tried instead, each made orthogonal to the columns before.
    for (long candidate = -1; candidate < c; ++candidate) {
      Eigen::VectorXd col =
          candidate < 0 ? Eigen::VectorXd(k.col(j)) : Eigen::VectorXd(v.col(candidate));
      for (long i = 0; i < j; ++i) col -= k.col(i).dot(col) * k.col(i);
      const double norm = col.norm();
      const double scale = candidate < 0 ? 1e-12 * (1 + tangents.col(j).norm()) : 0.5;
      if (norm > scale) {
        k.col(j) = col / norm;
        break;
      }
    }
  }
  return k;
}

PointMargins point_margins(const Model& model, const Evaluator& ev, const Eigen::VectorXd& q,
                           const Eigen::MatrixXd& tangents, double length_scale) {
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
  // (3.15), generalized to a set of dimension c (docs/sets.md): rank [dh g_v | K] = p with K
  // an orthonormal basis of ker(ds/dy); K = kappa, the unit tangent, on a path.
  const long c = tangents.cols();
  Eigen::MatrixXd kernel;
  if (c == 1) {
    Eigen::JacobiSVD<Eigen::MatrixXd> svd_s(s, Eigen::ComputeFullV);
    Eigen::VectorXd kappa = svd_s.matrixV().col(p - 1);
    if (kappa.dot(tangents.col(0)) < 0) kappa = -kappa;
    kernel = kappa;
  } else {
    kernel = kernel_basis(s, tangents);
  }
  Eigen::MatrixXd ak(p, m + c);
  ak << a, kernel;
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(ak).singularValues();
  pm.scale_3_15 = sv[0];
  pm.margin_3_15 = m + c >= p ? sv[p - 1] : 0.0;
  if (m + c == p) pm.det_3_15 = ak.determinant();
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
        length_(model.set_parameters.size() > 1 ? 1.0 : path_extent()) {
    result_.samples = model.samples;
    result_.min_margin_3_15 = std::numeric_limits<double>::infinity();
  }

  AlongPathResult run() {
    if (model_.set_parameters.size() > 1) {
      result_.set_dimension = model_.set_parameters.size();
      make_grid();
      sample_the_grid();
      bisect_grid();
      record_grid();
    } else {
      sample_the_path();
      bisect_sign_changes();
    }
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

  // at: the curve's parameters (theta alone on a path).
  void add_failure(const Eigen::VectorXd& at, const Eigen::VectorXd& q,
                   const std::string& condition, double margin, int sample) {
    PathFailure f;
    f.theta = at[0];
    f.parameters = at;
    Eigen::MatrixXd dh;
    ev_.kinematics(q, f.y, dh);
    f.q = q;
    f.condition = condition;
    f.margin = margin;
    f.sample = sample;
    result_.failures.push_back(f);
  }
  void add_failure(double theta, const Eigen::VectorXd& q, const std::string& condition,
                   double margin, int sample) {
    add_failure(Eigen::VectorXd::Constant(1, theta), q, condition, margin, sample);
  }

  // A configuration the robot cannot take: a joint beyond the URDF's position limits.
  void add_joint_limit_failures(const Eigen::VectorXd& at, const Eigen::VectorXd& q, int sample) {
    for (std::size_t i = 0; i < model_.robot_joints().size(); ++i) {
      const ChainJoint& j = model_.robot_joints()[i];
      if (!j.lower || !j.upper) continue;
      const double v = q[static_cast<long>(i)];
      const double beyond = std::max(*j.lower - v, v - *j.upper);
      if (!(beyond > 0)) continue;
      add_failure(at, q, "joint_limit", beyond, sample);
      result_.failures.back().joint = j.name;
      result_.joint_limits_ok = false;
    }
  }

  // Negative damping adds energy: R = 1/2 dq' D dq < 0 for some velocity.
  // The smallest eigenvalue of D's symmetric part (exact for linear damping), and the
  // power dq' dissipation / |dq|^2 at dq = -e_i and 2 e_i, which a damping that is not
  // linear (b dq^2, b dq - b dq^3) can make negative while D is not.
  void add_dissipation_failure(const Eigen::VectorXd& at, const Eigen::VectorXd& q, int sample) {
    if (model_.robot ? !model_.robot->damping
                     : model_.dissipation.value.is_zero() && model_.damping.empty()) {
      return;  // no dissipation at all
    }
    const Eigen::MatrixXd d = ev_.damping(q);
    if (!d.allFinite()) return;
    double smallest = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (d + d.transpose()),
                                                                     Eigen::EigenvaluesOnly)
                          .eigenvalues()[0];
    double scale = d.norm();
    const long n = q.size();
    for (long i = 0; i < n; ++i) {
      for (const double speed : {-1.0, 2.0}) {
        const Eigen::VectorXd dq = Eigen::VectorXd::Unit(n, i) * speed;
        const double power = dq.dot(ev_.evaluate(q, dq).dissipation) / (speed * speed);
        if (!std::isfinite(power)) continue;
        smallest = std::min(smallest, power);
        scale = std::max(scale, std::abs(power));
      }
    }
    if (!(smallest < -kRankTolerance * scale)) return;
    add_failure(at, q, "dissipation", smallest, sample);
    result_.dissipation_ok = false;
  }

  // A configuration where M is singular or the path is not a regular level set: its own
  // failure kinds, and no margins. True when it was one.
  bool add_degenerate(const Eigen::VectorXd& at, const Eigen::VectorXd& q, const PointMargins& pm,
                      int sample) {
    if (!pm.mass_positive_definite) {
      add_failure(at, q, "mass_matrix", pm.min_mass_eigenvalue, sample);
      return true;
    }
    if (!pm.regular_path) {
      add_failure(at, q, "path_regularity", 0.0, sample);
      return true;
    }
    return false;
  }
  bool add_degenerate(double theta, const Eigen::VectorXd& q, const PointMargins& pm, int sample) {
    return add_degenerate(Eigen::VectorXd::Constant(1, theta), q, pm, sample);
  }

  // The margins' verdicts at a reached point of a path or set: its failures, and whether
  // (3.15) and (3.26) failed there.
  struct Verdict {
    bool degenerate = false, failed_3_15 = false, failed_3_26 = false;
  };
  Verdict judge(const Eigen::VectorXd& at, const Eigen::VectorXd& q, const PointMargins& pm,
                int sample) {
    Verdict v;
    if (add_degenerate(at, q, pm, sample)) {
      v.degenerate = true;
      return v;
    }
    v.failed_3_15 = failed(pm.margin_3_15, pm.scale_3_15);
    result_.min_margin_3_15 = std::min(result_.min_margin_3_15, pm.margin_3_15);
    if (v.failed_3_15) add_failure(at, q, "3.15", pm.margin_3_15, sample);
    if (pm.margin_3_26) {
      result_.min_margin_3_26 =
          std::min(result_.min_margin_3_26.value_or(INFINITY), *pm.margin_3_26);
      v.failed_3_26 = failed(*pm.margin_3_26, pm.scale_3_26);
      if (v.failed_3_26) add_failure(at, q, "3.26", *pm.margin_3_26, sample);
    }
    return v;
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
      const Eigen::VectorXd at = Eigen::VectorXd::Constant(1, theta);
      add_joint_limit_failures(at, r.q, index);
      add_dissipation_failure(at, r.q, index);
      const PointMargins pm = point_margins(model_, ev_, r.q, tangent(theta), length_);
      const Verdict v = judge(at, r.q, pm, index);
      if (v.degenerate) continue;
      samples_.push_back(Sample{theta, r.q, pm, v.failed_3_15, v.failed_3_26});
    }
  }

  // ---- a set of dimension c > 1 (docs/sets.md): a grid over the parameters' box ----------

  // One point of the grid: its parameters and, once reached, its sample.
  struct GridPoint {
    Eigen::VectorXd at;
    std::optional<Sample> sample;
    bool reached = false;
  };

  // The grid's axes (samples per parameter; a closed parameter leaves out its end, which is
  // its begin) and its points, the first parameter fastest.
  void make_grid() {
    const std::size_t c = model_.set_parameters.size();
    const int n = model_.samples;
    for (const Model::SetParameter& sp : model_.set_parameters) {
      const double a = value_at_parameters(model_, sp.begin->value, ev_.parameters());
      const double b = value_at_parameters(model_, sp.end->value, ev_.parameters());
      lo_.push_back(a);
      period_.push_back(b - a);
      axes_.push_back(sample_points(a, b, n, sp.closed));
    }
    std::size_t total = 1;
    for (std::size_t k = 0; k < c; ++k) {
      stride_.push_back(total);
      total *= axes_[k].size();
    }
    for (std::size_t index = 0; index < total; ++index) {
      GridPoint g;
      g.at.resize(static_cast<long>(c));
      for (std::size_t k = 0; k < c; ++k) g.at[static_cast<long>(k)] = axes_[k][digit(index, k)];
      grid_.push_back(g);
    }
    Eigen::VectorXd lo = curve_at(grid_.front().at), hi = lo;
    for (const GridPoint& g : grid_) {
      const Eigen::VectorXd y = curve_at(g.at);
      lo = lo.cwiseMin(y);
      hi = hi.cwiseMax(y);
    }
    const double d = (hi - lo).norm();
    length_ = std::isfinite(d) && d > 0 ? d : 1.0;
  }
  std::size_t digit(std::size_t index, std::size_t k) const {
    return (index / stride_[k]) % axes_[k].size();
  }
  // The neighbour one step up axis k (wrapping on a closed parameter), or nullopt.
  std::optional<std::size_t> next_along(std::size_t index, std::size_t k) const {
    const std::size_t d = digit(index, k), n = axes_[k].size();
    if (d + 1 < n) return index + stride_[k];
    // With two samples the wrap is the other half of the period, not the same segment.
    if (model_.set_parameters[k].closed && n >= 2) return index - d * stride_[k];
    return std::nullopt;
  }

  Eigen::VectorXd curve_at(const Eigen::VectorXd& at) const { return ev_.curve(at); }
  // d sigma / d parameters (p x c), by central differences.
  Eigen::MatrixXd tangents_at(const Eigen::VectorXd& at) const {
    Eigen::MatrixXd t(static_cast<long>(model_.outputs()), at.size());
    for (long k = 0; k < at.size(); ++k) {
      const double h = 1e-6 * std::max(1.0, period_[static_cast<std::size_t>(k)]);
      const Eigen::VectorXd e = Eigen::VectorXd::Unit(at.size(), k) * h;
      t.col(k) = (curve_at(at + e) - curve_at(at - e)) / (2 * h);
    }
    return t;
  }
  // The straight line in parameter space from `from` to `to` (t in [0, 1]), on the curve;
  // `to` is shifted by a period where a closed parameter wraps around.
  Eigen::VectorXd unwrapped(const Eigen::VectorXd& from, Eigen::VectorXd to) const {
    for (long k = 0; k < to.size(); ++k) {
      if (to[k] < from[k] && model_.set_parameters[static_cast<std::size_t>(k)].closed)
        to[k] += period_[static_cast<std::size_t>(k)];
    }
    return to;
  }
  Eigen::VectorXd wrapped(Eigen::VectorXd at) const {
    for (long k = 0; k < at.size(); ++k) {
      const std::size_t i = static_cast<std::size_t>(k);
      if (model_.set_parameters[i].closed && at[k] >= lo_[i] + period_[i]) at[k] -= period_[i];
    }
    return at;
  }

  // Every grid point, the inverse kinematics continued from a reached neighbour (the one
  // before it along the first parameter it has one along), or from the seed.
  void sample_the_grid() {
    const Eigen::VectorXd seed =
        Eigen::Map<const Eigen::VectorXd>(model_.seed.data(), static_cast<long>(model_.dof()));
    for (std::size_t index = 0; index < grid_.size(); ++index) {
      GridPoint& g = grid_[index];
      const Eigen::VectorXd target = curve_at(g.at);
      result_.max_constraint_residual =
          std::max(result_.max_constraint_residual, ev_.constraint(target).cwiseAbs().maxCoeff());
      const GridPoint* from = nullptr;
      for (std::size_t k = 0; k < stride_.size() && from == nullptr; ++k) {
        if (digit(index, k) > 0 && grid_[index - stride_[k]].reached)
          from = &grid_[index - stride_[k]];
      }
      // No neighbour reached (a hole in the set's reach): the point reached last, so that
      // the branch is kept; the seed only until the first point is reached.
      if (from == nullptr && last_reached_) from = &grid_[*last_reached_];
      IkResult r;
      if (from != nullptr) {
        const Eigen::VectorXd a = from->at, b = g.at;
        r = ik_.follow(from->sample->q, 0.0, 1.0,
                       [&](double t) { return curve_at(a + t * (b - a)); });
      } else {
        r = ik_.solve(seed, target);
      }
      if (!r.converged) {
        result_.ik_failures.push_back(g.at[0]);
        result_.ik_failure_points.push_back(g.at);
        continue;
      }
      if (!result_.start_theta) {
        result_.start_theta = g.at[0];
        result_.start_parameters = g.at;
        result_.start_q = r.q;
      }
      ++result_.reached;
      last_reached_ = index;
      const int sample = static_cast<int>(index);
      add_joint_limit_failures(g.at, r.q, sample);
      add_dissipation_failure(g.at, r.q, sample);
      const PointMargins pm = point_margins(model_, ev_, r.q, tangents_at(g.at), length_);
      const Verdict v = judge(g.at, r.q, pm, sample);
      // A degenerate point is reached (its neighbours continue from it) but has no margins.
      g.reached = true;
      g.sample =
          Sample{g.at[0], r.q, pm, v.failed_3_15 || v.degenerate, v.failed_3_26 || v.degenerate};
    }
  }

  // The grid's margins as ratios, for the report's map over the parameters' box.
  void record_grid() {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    for (const auto& axis : axes_) {
      result_.grid_axis_begin.push_back(axis.front());
      result_.grid_axis_end.push_back(axis.back());
    }
    for (const GridPoint& g : grid_) {
      AlongPathResult::GridMargins point{g.at, g.reached, kNaN, kNaN};
      if (g.reached) {
        // A degenerate point (no margins: scale 0: the set not regular, M not positive
        // definite) fails both, as check's verdicts say.
        const PointMargins& pm = g.sample->margins;
        point.ratio_3_15 = pm.scale_3_15 > 0 ? pm.margin_3_15 / pm.scale_3_15 : 0.0;
        if (pm.margin_3_26 && pm.scale_3_26 > 0) {
          point.ratio_3_26 = *pm.margin_3_26 / pm.scale_3_26;
        } else if (model_.inputs() >= model_.outputs()) {
          point.ratio_3_26 = 0.0;
        }
      }
      result_.grid.push_back(point);
    }
  }

  // Sign changes of the square determinants between neighbours along each grid line,
  // located by bisection on the segment between them.
  void bisect_grid() {
    const bool square_315 = model_.inputs() + model_.set_parameters.size() == model_.outputs();
    const bool square_326 = model_.inputs() == model_.outputs();
    for (std::size_t index = 0; index < grid_.size(); ++index) {
      if (!grid_[index].reached) continue;
      for (std::size_t k = 0; k < stride_.size(); ++k) {
        const auto next = next_along(index, k);
        if (!next || !grid_[*next].reached) continue;
        const Sample& lo = *grid_[index].sample;
        const Sample& hi = *grid_[*next].sample;
        if (square_315 && !lo.failed_3_15 && !hi.failed_3_15 &&
            lo.margins.det_3_15 * hi.margins.det_3_15 < 0) {
          refine_segment(grid_[index], grid_[*next], true);
        }
        if (square_326 && !lo.failed_3_26 && !hi.failed_3_26 &&
            lo.margins.det_3_26 * hi.margins.det_3_26 < 0) {
          refine_segment(grid_[index], grid_[*next], false);
        }
      }
    }
  }

  void refine_segment(const GridPoint& lo, const GridPoint& hi, bool for_315) {
    const Eigen::VectorXd a = lo.at, b = unwrapped(lo.at, hi.at);
    const auto line = [a, b](double t) -> Eigen::VectorXd { return a + t * (b - a); };
    // On a set, K's orientation can flip between neighbours (through a pole of the
    // parameterization): a sign change of det [dh g_v | K] is a failure only where the
    // margin confirms it.
    bisect(
        0.0, 1.0, *lo.sample, for_315, line, [&](double t) { return tangents_at(line(t)); },
        [&](double t) { return wrapped(line(t)); }, true);
  }

  // A square determinant that changes sign between two samples vanishes in between even
  // when no sample lands on the zero: locate it by bisection.
  void refine(const Sample& lo, const Sample& hi, bool for_315) {
    double t1 = hi.theta;
    if (t1 < lo.theta) t1 += end_ - begin_;  // wrap-around pair of a closed curve
    bisect(
        lo.theta, t1, lo, for_315, [](double t) { return Eigen::VectorXd::Constant(1, t); },
        [this](double t) { return Eigen::MatrixXd(tangent(t)); },
        [this](double t) {
          return Eigen::VectorXd::Constant(1, t > end_ ? t - (end_ - begin_) : t);
        });
  }

  // Bisection on t in [t0, t1], the curve's parameters line(t), from the sample `lo` at t0;
  // the zero found is a failure at place(t) (or the degenerate point that stopped it).
  void bisect(double t0, double t1, const Sample& lo, bool for_315,
              const std::function<Eigen::VectorXd(double)>& line,
              const std::function<Eigen::MatrixXd(double)>& tangents_of,
              const std::function<Eigen::VectorXd(double)>& place, bool confirm = false) {
    auto det = [&](const PointMargins& pm) { return for_315 ? pm.det_3_15 : pm.det_3_26; };
    Eigen::VectorXd q0 = lo.q;
    const double d0 = det(lo.margins);
    PointMargins mid = lo.margins;
    Eigen::VectorXd q_mid = q0;
    double t_mid = t0;
    const auto follow = [&](double t) { return ev_.curve(line(t)); };
    for (int it = 0; it < 50; ++it) {
      t_mid = 0.5 * (t0 + t1);
      IkResult r = ik_.follow(q0, t0, t_mid, follow);
      if (!r.converged) return;
      q_mid = r.q;
      mid = point_margins(model_, ev_, q_mid, tangents_of(t_mid), length_);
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
    const Eigen::VectorXd at = place(t_mid);
    if (add_degenerate(at, q_mid, mid, -1)) return;
    if (confirm && !(for_315 ? failed(mid.margin_3_15, mid.scale_3_15)
                             : mid.margin_3_26 && failed(*mid.margin_3_26, mid.scale_3_26))) {
      return;
    }
    if (for_315) {
      result_.min_margin_3_15 = std::min(result_.min_margin_3_15, mid.margin_3_15);
      add_failure(at, q_mid, "3.15", mid.margin_3_15, -1);
    } else if (mid.margin_3_26) {
      result_.min_margin_3_26 =
          std::min(result_.min_margin_3_26.value_or(INFINITY), *mid.margin_3_26);
      add_failure(at, q_mid, "3.26", *mid.margin_3_26, -1);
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
  const double step_;  // of the central difference for the curve's tangent
  double length_;      // path_extent(), or a set's extent (make_grid)
  std::vector<Sample> samples_;
  // A set's grid (make_grid): per parameter its lowest value, period (end - begin) and
  // samples; the index stride of each parameter; the points.
  std::vector<double> lo_, period_;
  std::vector<std::vector<double>> axes_;
  std::vector<std::size_t> stride_;
  std::vector<GridPoint> grid_;
  std::optional<std::size_t> last_reached_;
  AlongPathResult result_;
};

}  // namespace

AlongPathResult check_along_path(const Model& model, const Evaluator& ev) {
  return AlongPathCheck(model, ev).run();
}

std::optional<PathStart> find_path_start(const Model& model, const Evaluator& ev) {
  if (model.seed.empty() || !model.has_curve()) return std::nullopt;
  if (model.set_parameters.size() > 1) {
    // A set: where its grid check starts (the first grid point reached from the seed).
    const AlongPathResult r = check_along_path(model, ev);
    if (!r.start_theta) return std::nullopt;
    return PathStart{*r.start_theta, r.start_q, r.start_parameters};
  }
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
    if (r.converged) return PathStart{theta, r.q, Eigen::VectorXd::Constant(1, theta)};
  }
  return std::nullopt;
}

}  // namespace pfgen
