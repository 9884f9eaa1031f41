// The path-following closed loop: the emitted feedback (3.5) with the transversal law
// (4.16) and the tangential law (4.17), the fallback of section 3.3.4, the observer
// (4.18), disturbances, and a fixed-step simulation of plant and controller together.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "pfgen/runtime/control_laws.hpp"
#include "pfgen/runtime/integrators.hpp"

namespace pfgen::runtime {

// The simulation's dense algebra (finding the start on the path, the lock and the
// obstruction) runs rarely, so it uses dynamic sizes: one instantiation of Eigen's
// products and decompositions serves every model, where fixed sizes cost seconds of
// compilation per model and size.
inline Eigen::MatrixXd row_major(const double* data, long rows, long cols) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(data, rows, cols);  // the emitted code's layout
}
inline Eigen::VectorXd solve_symmetric(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  return a.ldlt().solve(b);
}
// Least squares by the normal equations: the matrices here (B of the model, full column
// rank) are small and well conditioned.
inline Eigen::VectorXd least_squares(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  return solve_symmetric(a.transpose() * a, a.transpose() * b);
}
// The minimum-norm x with j x = r, j (j' + damping); damping > 0 for Gauss-Newton steps.
inline Eigen::VectorXd minimum_norm(const Eigen::MatrixXd& j, const Eigen::VectorXd& r,
                                    double damping) {
  Eigen::MatrixXd jj = j * j.transpose();
  jj.diagonal().array() += damping;
  return j.transpose() * solve_symmetric(jj, r);
}

struct Disturbance {
  enum class Kind { kNone, kObstruction, kLock } kind = Kind::kNone;
  double start = 0.0, end = 0.0;
  // Obstruction: a spring-damper along the path's tangent at the point where the
  // end-point is when the obstruction starts: F = -(k s + c s') t.
  double stiffness = 1e4, damping = 1e2;
  std::vector<int> joints;  // lock: coordinates held still (their velocities zeroed)
  bool active(double t) const { return kind != Kind::kNone && t >= start && t < end; }
};

// x_hat' = f(x_hat) + g(x_hat) u + L (q - q_hat), L = [diag(lc); diag(lv)] (4.18): only
// positions are measured.
struct ObserverConfig {
  bool enabled = false;
  std::vector<double> lc, lv;
  double initial_velocity_error = 0.0;  // x_hat(0) has dq scaled by (1 + this)
};

// When a run counts as failed (docs/pfsim.md, "limits"): a state or input beyond its
// bound, or the feedback not ok for longer than `fallback` seconds in a row (the fallback
// of section 3.3.4 may bridge a singular point; it must not become the controller).
struct Limits {
  double q = 1e4, dq = 1e4, u = 1e5;  // bounds on every |q_i|, |dq_i|, |u_i|
  double lambda = INFINITY;           // on every |lambda_i| after `settle` (none by default)
  double fallback = 0.25;             // s
};

// Null-space posture control of a redundant model (m > kFeedbackRows): the kernel inputs
// v[l..m) of the feedback (3.5) are chosen so that the kernel part of u comes closest to the
// joint-space PD torque -kp (q - posture) - kd dq. It moves the arm within the set of
// configurations that keep lambda and pi on their course (the self-motion), which the
// virtual outputs leave undamped otherwise.
struct KernelPosture {
  bool enabled = false;
  std::vector<double> posture;
  double kp = 0.0, kd = 0.0;
};

struct Scenario {
  std::string name, description;
  double duration = 1.0, step = 0.002, settle = 0.0;
  Integrator integrator = Integrator::kRk4;
  // Initial state: explicit, or on the path at start_theta moving at start_speed (arc
  // length per second) with the output offset by start_offset (then found by inverse
  // kinematics from ik_seed, holding the coordinates in hold). On a set of dimension c > 1
  // (docs/sets.md): at the c parameters start_parameters (start_theta is the first) moving
  // at the parameter rates start_rates.
  std::vector<double> q0, dq0;
  std::optional<double> start_theta;
  double start_speed = 0.0;
  std::vector<double> start_parameters, start_rates;
  std::vector<double> start_offset, ik_seed;
  std::vector<int> hold;
  std::string start_source;           // where the start is given (FILE:LINE:COL), for messages
  std::vector<PidGains> transversal;  // one per lambda component
  // One law per component of pi (one on a path); empty without a tangential law. With an
  // active field, each law's speed reference comes from it instead.
  std::vector<TangentialLaw> tangential;
  VelocityField field;
  Disturbance disturbance;
  ObserverConfig observer;
  Limits limits;
  KernelPosture kernel;
  // Actuator limits: u_i is clipped to +-saturation[i] (empty: no saturation).
  std::vector<double> saturation;
};

struct Sample {
  double t = 0.0;
  std::vector<double> q, dq, u, xi, eta, y;
  std::vector<double> reference;  // of each tangential law (none without one)
  double observer_error = 0.0;    // |x - x_hat|
  int status = 0;
  double distance = 0.0;  // of y to the path (pfsim fills it in; NaN without a curve)
};

struct Summary {
  long steps = 0;
  bool finite = true;
  double max_abs_lambda = 0.0;
  std::optional<double> max_abs_lambda_disturbed;
  // At the end, with a tangential law (none for m = p - 1 or without a projection); on a
  // set the largest over its components.
  std::optional<double> final_tangential_error;
  double max_abs_u = 0.0;
  double max_abs_dq = 0.0;  // largest coordinate speed
  double wall_seconds = 0.0;
  long fallback_steps = 0;   // samples at which the transversal fallback was used
  long saturated_steps = 0;  // samples at which an input was clipped to its limit
  // Why and when the run failed (it stops there); empty for a run that went to the end.
  struct Failure {
    double time = 0.0;
    std::string reason;
  };
  std::optional<Failure> failure;
  bool ok() const { return finite && !failure; }
};

// Where a run's samples go (every K-th sample, the last one and a failure's always).
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void add(const Sample& sample) = 0;
};

class VectorSink : public SampleSink {
 public:
  explicit VectorSink(std::vector<Sample>& samples) : samples_(samples) {}
  void add(const Sample& sample) override { samples_.push_back(sample); }

 private:
  std::vector<Sample>& samples_;
};

template <class M>
class Simulation {
 public:
  // kC: the set's dimension (1 on a path), kL = p - c components of lambda.
  static constexpr int kN = M::kDof, kX = M::kStates, kC = M::kSetDimension, kL = M::kOutputs - kC,
                       kU = M::kInputs;
  static constexpr int kS = 2 * kX + kL;  // plant x, observer x_hat, integral z
  using State = std::array<double, kS>;

  Simulation(const Scenario& scenario, const typename M::Params& params)
      : Simulation(scenario, params, params) {}
  // The controller knows `controller` (the nominal parameters); the plant, the start on the
  // path, the disturbances and the measured figures use `plant` (parametric uncertainty).
  Simulation(const Scenario& scenario, const typename M::Params& controller,
             const typename M::Params& plant)
      : sc_(scenario), p_(controller), plant_(plant) {
    if (static_cast<int>(sc_.transversal.size()) != kL) {
      throw std::invalid_argument("scenario needs one transversal gain set per lambda component");
    }
    if (sc_.tangential.empty()) sc_.tangential.resize(kC);  // no law: v = 0 along the set
    if (static_cast<int>(sc_.tangential.size()) != kC) {
      throw std::invalid_argument("scenario needs one tangential law per component of pi");
    }
    if (kC > 1 && sc_.disturbance.kind == Disturbance::Kind::kObstruction) {
      throw std::invalid_argument(
          "an obstruction pushes back along a path's tangent: not on a set");
    }
    std::array<double, 2 * kC> interval{};
    const bool has_interval = M::kHasCurve && M::path_interval(p_, interval.data());
    for (int k = 0; k < kC && has_interval; ++k) {
      TangentialLaw& law = sc_.tangential[static_cast<std::size_t>(k)];
      if (M::set_closed(k) && law.period == 0.0) law.period = interval[2 * k + 1] - interval[2 * k];
      // The field's centre is a point of pi: on a closed parameter, pi is its nearest copy.
      if (k < 2 && M::set_closed(k)) sc_.field.period[k] = interval[2 * k + 1] - interval[2 * k];
    }
    if (M::kWaypointPath && !M::kPathClosed && has_interval) {
      // Beyond an open spline's ends there is no projection: stop before them.
      sc_.tangential[0].stops = true;
      sc_.tangential[0].lower = interval[0];
      sc_.tangential[0].upper = interval[1];
    }
  }

  // The initial state of the scenario (plant and observer).
  State initial_state() const {
    State s{};
    Eigen::VectorXd q(kN), dq(kN);
    if (sc_.start_theta) {
      std::array<double, kC> theta{};
      theta[0] = *sc_.start_theta;
      for (int k = 1; k < kC && k < static_cast<int>(sc_.start_parameters.size()); ++k)
        theta[static_cast<std::size_t>(k)] = sc_.start_parameters[static_cast<std::size_t>(k)];
      place_on_path(theta.data(), q, dq);
    } else {
      if (static_cast<int>(sc_.q0.size()) != kN || static_cast<int>(sc_.dq0.size()) != kN) {
        throw std::invalid_argument("scenario needs q0 and dq0 with one value per coordinate");
      }
      for (int i = 0; i < kN; ++i) {
        q[i] = sc_.q0[static_cast<std::size_t>(i)];
        dq[i] = sc_.dq0[static_cast<std::size_t>(i)];
      }
    }
    for (int i = 0; i < kN; ++i) {
      s[i] = q[i];
      s[kN + i] = dq[i];
      s[kX + i] = q[i];
      s[kX + kN + i] = dq[i] * (1.0 + sc_.observer.initial_velocity_error);
    }
    return s;
  }

  Summary run(SampleSink* sink = nullptr, long every = 1) {
    return run_from(initial_state(), sink, every);
  }
  Summary run(std::vector<Sample>* record) {
    VectorSink sink(*record);
    return run_from(initial_state(), &sink);
  }

  // The loop itself: without a disturbance, a sink or a failure it does not allocate (the
  // disturbances' rare algebra, finding the initial state and a failure's message do).
  Summary run_from(State s, SampleSink* sink = nullptr, long every = 1) {
    const auto wall_start = std::chrono::steady_clock::now();
    Summary summary;
    const long steps = static_cast<long>(std::llround(sc_.duration / sc_.step));
    not_ok_since_.reset();
    bool locked = false;
    for (long k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) * sc_.step;
      // Events at the start of a step: the lock zeroes the held velocities; the
      // obstruction remembers where it caught the end-point.
      const bool disturbed = sc_.disturbance.active(t);
      if (disturbed && !locked && sc_.disturbance.kind == Disturbance::Kind::kLock) {
        for (int j : sc_.disturbance.joints) s[kN + j] = 0.0;
      }
      if (disturbed && !locked && sc_.disturbance.kind == Disturbance::Kind::kObstruction) {
        catch_point(s.data());
      }
      locked = disturbed;
      observe(t, s.data(), summary, disturbed, sink, k % every == 0 || k == steps);
      if (summary.failure || k == steps) break;
      auto f = [this](double time, const double* state, double* rate) {
        derivative(time, state, rate);
      };
      integrator_step<kS>(sc_.integrator, f, t, sc_.step, s);
      summary.steps = k + 1;
    }
    summary.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    return summary;
  }

  // The controller at time t for the state estimate xc and integral z: u, and the status
  // of the feedback actually used (0 ok; the fallback's status otherwise).
  int control(double t, const double* xc, const double* z, double* u, bool* fallback,
              bool* saturated = nullptr) const {
    std::array<double, (kL > 0 ? 2 * kL : 1)> xi{};
    M::transversal_coordinates(p_, xc, xi.data());
    std::array<double, kU> v{};
    for (int i = 0; i < kL && i < kU; ++i) {
      v[static_cast<std::size_t>(i)] = pid_output(sc_.transversal[static_cast<std::size_t>(i)],
                                                  xi[static_cast<std::size_t>(2 * i)],
                                                  xi[static_cast<std::size_t>(2 * i + 1)], z[i]);
    }
    if (M::kFeedbackRows == M::kOutputs) {
      std::array<double, 2 * kC> eta{};
      M::tangential_coordinates(p_, xc, eta.data());
      std::array<double, kC> field{}, rate{};
      if (sc_.field.active()) field_speeds(eta.data(), field.data(), rate.data());
      for (int k = 0; k < kC; ++k) {
        const TangentialLaw& law = sc_.tangential[static_cast<std::size_t>(k)];
        // (4.17) with the field's speed as reference: its rate along the motion, d/dt w(pi)
        // = (dw/dpi) Lf pi, is fed forward, so that the speed error decays as e' = -kd e and
        // pi follows the field's integral curves (without it the lag turns a spiral outwards).
        v[static_cast<std::size_t>(kL + k)] =
            sc_.field.active() ? law.output_toward(eta.data() + 2 * k, field[k]) + rate[k]
                               : law.output(eta.data() + 2 * k, t);
      }
    }
    int status = M::feedback(p_, xc, v.data(), u);
    if (status == 0 && sc_.kernel.enabled) add_posture(xc, v, u);
    *fallback = false;
    if (status != 0 && M::kFeedbackRows == M::kOutputs) {
      // Section 3.3.4: without the tangential transformation, keep the output on the path.
      for (int k = 0; k < kC; ++k) v[static_cast<std::size_t>(kL + k)] = 0.0;
      status = M::transversal_feedback(p_, xc, v.data(), u);
      *fallback = true;
    }
    bool clipped = false;
    for (std::size_t i = 0; i < sc_.saturation.size() && i < static_cast<std::size_t>(kU); ++i) {
      const double limit = sc_.saturation[i];
      if (std::abs(u[i]) > limit) {
        u[i] = std::copysign(limit, u[i]);
        clipped = true;
      }
    }
    if (saturated != nullptr) *saturated = clipped;
    return status;
  }

  const Scenario& scenario() const { return sc_; }

  // The speed references of the velocity field at eta = (pi_1, Lf pi_1, ...): pi_1 and pi_2
  // from the field, the other components 0; with `rate`, also their rate of change along
  // the motion (a central difference of the field along Lf pi).
  void field_speeds(const double* eta, double* out, double* rate = nullptr) const {
    for (int k = 0; k < kC; ++k) out[k] = 0.0;
    if (rate != nullptr) {
      for (int k = 0; k < kC; ++k) rate[k] = 0.0;
    }
    if constexpr (kC >= 2) {
      const double pi[2] = {eta[0], eta[2]};
      sc_.field.speeds(pi, out);
      if (rate == nullptr) return;
      const double h = 1e-6;  // s: the field is smooth away from its centre
      const double ahead[2] = {pi[0] + h * eta[1], pi[1] + h * eta[3]};
      const double behind[2] = {pi[0] - h * eta[1], pi[1] - h * eta[3]};
      double plus[2], minus[2];
      sc_.field.speeds(ahead, plus);
      sc_.field.speeds(behind, minus);
      for (int k = 0; k < 2; ++k) rate[k] = (plus[k] - minus[k]) / (2 * h);
      sc_.field.limit_rate(rate);
    }
  }

 private:
  static constexpr int kKernel = kU - M::kFeedbackRows;

  // u += N v_k with N the feedback's kernel columns (u is affine in v, so N's columns are
  // differences of feedback evaluations) and v_k the least-squares fit of N v_k to the
  // inputs closest to the posture torque (B u = tau).
  void add_posture(const double* x, std::array<double, kU> v, double* u) const {
    if constexpr (kKernel > 0) {
      std::array<double, kU> shifted{};
      Eigen::MatrixXd n(kU, kKernel);
      for (int c = 0; c < kKernel; ++c) {
        v[static_cast<std::size_t>(M::kFeedbackRows + c)] += 1.0;
        M::feedback(p_, x, v.data(), shifted.data());
        v[static_cast<std::size_t>(M::kFeedbackRows + c)] -= 1.0;
        for (int i = 0; i < kU; ++i) n(i, c) = shifted[static_cast<std::size_t>(i)] - u[i];
      }
      Eigen::VectorXd tau(kN);
      for (int i = 0; i < kN; ++i) {
        tau[i] = -sc_.kernel.kp * (x[i] - sc_.kernel.posture[static_cast<std::size_t>(i)]) -
                 sc_.kernel.kd * x[kN + i];
      }
      std::array<double, kN * kU> input{};
      M::input_matrix(p_, x, input.data());
      const Eigen::VectorXd wanted = least_squares(row_major(input.data(), kN, kU), tau);
      const Eigen::VectorXd vk = least_squares(n, wanted);
      const Eigen::VectorXd add = n * vk;
      for (int i = 0; i < kU; ++i) u[i] += add[i];
    } else {
      (void)x, (void)v, (void)u;
    }
  }

  void place_on_path(const double* theta, Eigen::VectorXd& q, Eigen::VectorXd& dq) const {
    Eigen::VectorXd target(M::kOutputs);
    std::array<double, M::kOutputs * kC> jacobian{};
    if (!M::path_point(plant_, theta, target.data()) ||
        !M::path_tangent(plant_, theta, jacobian.data())) {
      throw std::invalid_argument("start_theta needs a model with a curve");
    }
    // The output's velocity: along the path at start_speed (arc length per second), or on
    // a set the parameters' rates through d sigma / d theta.
    Eigen::VectorXd velocity = Eigen::VectorXd::Zero(M::kOutputs);
    if (kC == 1) {
      velocity = row_major(jacobian.data(), M::kOutputs, 1).col(0).normalized() * sc_.start_speed;
    } else {
      for (int k = 0; k < kC && k < static_cast<int>(sc_.start_rates.size()); ++k) {
        velocity += row_major(jacobian.data(), M::kOutputs, kC).col(k) *
                    sc_.start_rates[static_cast<std::size_t>(k)];
      }
    }
    for (int i = 0; i < M::kOutputs && i < static_cast<int>(sc_.start_offset.size()); ++i) {
      target[i] += sc_.start_offset[static_cast<std::size_t>(i)];
    }
    q.setZero();
    for (int i = 0; i < kN && i < static_cast<int>(sc_.ik_seed.size()); ++i)
      q[i] = sc_.ik_seed[static_cast<std::size_t>(i)];
    auto free_jacobian = [&](const Eigen::VectorXd& at) {
      std::array<double, M::kOutputs * kN> buffer{};
      M::output_jacobian(plant_, at.data(), buffer.data());
      Eigen::MatrixXd j = row_major(buffer.data(), M::kOutputs, kN);
      for (int h : sc_.hold) j.col(h).setZero();
      return j;
    };
    auto residual = [&](const Eigen::VectorXd& at) {
      Eigen::VectorXd y(M::kOutputs);
      M::output(plant_, at.data(), y.data());
      return Eigen::VectorXd(y - target);
    };
    // Damped Gauss-Newton (minimum-norm steps for redundant arms).
    for (int it = 0; it < 200; ++it) {
      const Eigen::VectorXd r = residual(q);
      if (r.norm() < 1e-14) break;
      q -= minimum_norm(free_jacobian(q), r, 1e-12);
    }
    if (!(residual(q).norm() < 1e-9))
      throw std::runtime_error("inverse kinematics did not reach the start point");
    dq = minimum_norm(free_jacobian(q), velocity, 0.0);  // minimum norm
  }

  void catch_point(const double* x) {
    M::output(plant_, x, caught_y_.data());
    if constexpr (kC == 1) {  // a set has no tangent to push back along (refused above)
      // The path's tangent at the closest of many points of the curve.
      double interval[2] = {0.0, 1.0};
      M::path_interval(plant_, interval);
      double best = INFINITY, best_theta = interval[0];
      for (int k = 0; k <= 4000; ++k) {
        const double th = interval[0] + (interval[1] - interval[0]) * k / 4000.0;
        std::array<double, M::kOutputs> y{};
        M::path_point(plant_, &th, y.data());
        double d = 0.0;
        for (int i = 0; i < M::kOutputs; ++i) {
          d += (y[static_cast<std::size_t>(i)] - caught_y_[i]) *
               (y[static_cast<std::size_t>(i)] - caught_y_[i]);
        }
        if (d < best) {
          best = d;
          best_theta = th;
        }
      }
      M::path_tangent(plant_, &best_theta, caught_tangent_.data());
      caught_tangent_.normalize();
    }
  }

  // Inputs equivalent to the external generalized force J' F (B u_e = J' F).
  void external_input(const double* x, std::array<double, kU>& ue) const {
    std::array<double, M::kOutputs * kN> jacobian{};
    M::output_jacobian(plant_, x, jacobian.data());
    const Eigen::MatrixXd j = row_major(jacobian.data(), M::kOutputs, kN);
    Eigen::VectorXd y(M::kOutputs);
    M::output(plant_, x, y.data());
    const Eigen::Map<const Eigen::VectorXd> dq(x + kN, kN);
    const double s = (y - caught_y_).dot(caught_tangent_);
    const double ds = (j * dq).dot(caught_tangent_);
    const Eigen::VectorXd force =
        -(sc_.disturbance.stiffness * s + sc_.disturbance.damping * ds) * caught_tangent_;
    std::array<double, kN * kU> input{};
    M::input_matrix(plant_, x, input.data());
    const Eigen::VectorXd e = least_squares(row_major(input.data(), kN, kU), j.transpose() * force);
    for (int i = 0; i < kU; ++i) ue[static_cast<std::size_t>(i)] = e[i];
  }

  // The plant: emitted dynamics, plus the disturbance.
  void plant(double t, const double* x, const double* u, double* xdot) const {
    std::array<double, kU> total{};
    for (int i = 0; i < kU; ++i) total[static_cast<std::size_t>(i)] = u[i];
    const bool active = sc_.disturbance.active(t);
    if (active && sc_.disturbance.kind == Disturbance::Kind::kObstruction) {
      std::array<double, kU> ue{};
      external_input(x, ue);
      for (int i = 0; i < kU; ++i)
        total[static_cast<std::size_t>(i)] += ue[static_cast<std::size_t>(i)];
    }
    M::dynamics(plant_, x, total.data(), xdot);
    if (active && sc_.disturbance.kind == Disturbance::Kind::kLock) {
      // Held coordinates: the free accelerations solve M_ff a_f = (M a)_f with a_l = 0,
      // the constraint forces taking up the held rows.
      std::array<double, kN * kN> mass_buffer{};
      M::mass_matrix(plant_, x, mass_buffer.data());
      const Eigen::MatrixXd mass = row_major(mass_buffer.data(), kN, kN);
      const Eigen::Map<Eigen::VectorXd> a(xdot + kN, kN);
      const Eigen::VectorXd rhs = mass * a;
      std::array<bool, kN> held{};
      for (int j : sc_.disturbance.joints) held[static_cast<std::size_t>(j)] = true;
      Eigen::MatrixXd mff = Eigen::MatrixXd::Identity(kN, kN);
      Eigen::VectorXd r = Eigen::VectorXd::Zero(kN);
      for (int i = 0; i < kN; ++i) {
        if (held[static_cast<std::size_t>(i)]) continue;
        r[i] = rhs[i];
        for (int k = 0; k < kN; ++k)
          mff(i, k) = held[static_cast<std::size_t>(k)] ? (i == k ? 1.0 : 0.0) : mass(i, k);
      }
      const Eigen::VectorXd af = solve_symmetric(mff, r);
      for (int i = 0; i < kN; ++i) {
        xdot[kN + i] = held[static_cast<std::size_t>(i)] ? 0.0 : af[i];
        if (held[static_cast<std::size_t>(i)]) xdot[i] = 0.0;
      }
    }
  }

  void derivative(double t, const double* s, double* rate) const {
    const double* x = s;
    const double* xhat = s + kX;
    const double* z = s + 2 * kX;
    const double* xc = sc_.observer.enabled ? xhat : x;
    std::array<double, kU> u{};
    bool fallback = false;
    control(t, xc, z, u.data(), &fallback);
    plant(t, x, u.data(), rate);
    if (sc_.observer.enabled) {
      M::dynamics(p_, xhat, u.data(), rate + kX);
      for (int i = 0; i < kN; ++i) {
        const double e = x[i] - xhat[i];
        rate[kX + i] += sc_.observer.lc[static_cast<std::size_t>(i)] * e;
        rate[kX + kN + i] += sc_.observer.lv[static_cast<std::size_t>(i)] * e;
      }
    } else {
      for (int i = 0; i < kX; ++i) rate[kX + i] = rate[i];
    }
    std::array<double, (kL > 0 ? 2 * kL : 1)> xi{};
    M::transversal_coordinates(p_, xc, xi.data());
    for (int i = 0; i < kL; ++i) {
      rate[2 * kX + i] = integral_rate(sc_.transversal[static_cast<std::size_t>(i)],
                                       xi[static_cast<std::size_t>(2 * i)], z[i]);
    }
  }

  void observe(double t, const double* s, Summary& summary, bool disturbed, SampleSink* sink,
               bool record) {
    const double* x = s;
    const double* xc = sc_.observer.enabled ? s + kX : x;
    std::array<double, kU> u{};
    bool fallback = false, saturated = false;
    const int status = control(t, xc, s + 2 * kX, u.data(), &fallback, &saturated);
    if (fallback) ++summary.fallback_steps;
    if (saturated) ++summary.saturated_steps;
    std::array<double, (kL > 0 ? 2 * kL : 1)> xi{};
    M::transversal_coordinates(plant_, x, xi.data());
    xi_now_ = xi;
    std::array<double, 2 * kC> eta{};
    M::tangential_coordinates(plant_, x, eta.data());
    bool finite = true;
    for (int i = 0; i < kS; ++i) finite = finite && std::isfinite(s[i]);
    for (double v : u) finite = finite && std::isfinite(v);
    summary.finite = summary.finite && finite;
    check_limits(t, s, u.data(), fallback || status != 0, status, summary);
    double lambda = 0.0;
    for (int i = 0; i < kL; ++i)
      lambda = std::max(lambda, std::abs(xi[static_cast<std::size_t>(2 * i)]));
    if (t >= sc_.settle - 1e-12) summary.max_abs_lambda = std::max(summary.max_abs_lambda, lambda);
    if (disturbed) {
      summary.max_abs_lambda_disturbed =
          std::max(summary.max_abs_lambda_disturbed.value_or(0.0), lambda);
    }
    for (double v : u) summary.max_abs_u = std::max(summary.max_abs_u, std::abs(v));
    for (int i = 0; i < kN; ++i)
      summary.max_abs_dq = std::max(summary.max_abs_dq, std::abs(x[kN + i]));
    std::array<double, kC> field{};
    if (sc_.field.active()) field_speeds(eta.data(), field.data());
    if (M::kTangential && M::kFeedbackRows == M::kOutputs) {
      double error = 0.0;
      for (int k = 0; k < kC; ++k) {
        const TangentialLaw& law = sc_.tangential[static_cast<std::size_t>(k)];
        const double* e = eta.data() + 2 * k;
        error = std::max(error, sc_.field.active() ? std::abs(e[1] - field[k]) : law.error(e, t));
      }
      summary.final_tangential_error = error;
    }
    if (sink == nullptr || !(record || summary.failure)) return;
    Sample sample;
    sample.t = t;
    sample.q.assign(x, x + kN);
    sample.dq.assign(x + kN, x + kX);
    sample.u.assign(u.begin(), u.end());
    sample.xi.assign(xi.begin(), xi.begin() + 2 * kL);
    if (M::kTangential) sample.eta.assign(eta.begin(), eta.end());
    sample.y.resize(M::kOutputs);
    M::output(plant_, x, sample.y.data());
    // The reference each law used: an open waypoint path's speed is brought to zero at its
    // ends; a field gives the speeds.
    for (int k = 0; k < kC && M::kTangential && M::kFeedbackRows == M::kOutputs; ++k) {
      const TangentialLaw& law = sc_.tangential[static_cast<std::size_t>(k)];
      sample.reference.push_back(sc_.field.active() ? field[k]
                                 : law.mode == TangentialMode::kSpeed
                                     ? law.speed_reference(eta[2 * k], t)
                                     : law.reference(t));
    }
    double e = 0.0;
    for (int i = 0; i < kX; ++i) e += (x[i] - s[kX + i]) * (x[i] - s[kX + i]);
    sample.observer_error = std::sqrt(e);
    sample.status = status;
    sink->add(sample);
  }

  // The first value that is not finite or beyond its bound, or a feedback that has not been
  // ok for too long, fails the run (Limits).
  void check_limits(double t, const double* s, const double* u, bool not_ok, int status,
                    Summary& summary) {
    if (summary.failure) return;
    auto fail = [&](std::string reason) {
      summary.failure = Summary::Failure{t, std::move(reason)};
    };
    auto describe = [](const char* name, int i, double value, double bound) {
      std::string text = std::string(name) + std::to_string(i + 1) + " = " + format_number(value);
      if (!std::isfinite(value)) return text + " is not finite";
      return text + " is beyond the bound " + format_number(bound);
    };
    const struct {
      const char* name;
      const double* values;
      int count;
      double bound;
    } checks[] = {{"q", s, kN, sc_.limits.q},
                  {"dq", s + kN, kN, sc_.limits.dq},
                  {"u", u, kU, sc_.limits.u},
                  {"observer estimate x_hat", s + kX, kX, INFINITY},
                  {"integral z", s + 2 * kX, kL, INFINITY}};
    for (const auto& c : checks) {
      for (int i = 0; i < c.count; ++i) {
        if (!(std::abs(c.values[i]) <= c.bound))
          return fail(describe(c.name, i, c.values[i], c.bound));
      }
    }
    for (int i = 0; i < kL && t >= sc_.settle - 1e-12; ++i) {
      const double lambda = xi_now_[static_cast<std::size_t>(2 * i)];
      if (!(std::abs(lambda) <= sc_.limits.lambda))
        return fail(describe("lambda", i, lambda, sc_.limits.lambda));
    }
    if (!not_ok) {
      not_ok_since_.reset();
      return;
    }
    if (!not_ok_since_) not_ok_since_ = t;
    if (t - *not_ok_since_ > sc_.limits.fallback + 1e-12) {
      fail("the feedback has not been ok since t = " + format_number(*not_ok_since_) +
           " s, longer than the fallback allows (" + format_number(sc_.limits.fallback) +
           " s); status " + std::to_string(status) + (status == 0 ? " with the fallback" : ""));
    }
  }

  static std::string format_number(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", v);
    return text;
  }

  Scenario sc_;
  typename M::Params p_;      // the controller's model
  typename M::Params plant_;  // the plant's
  Eigen::VectorXd caught_y_ = Eigen::VectorXd::Zero(M::kOutputs);
  Eigen::VectorXd caught_tangent_ = Eigen::VectorXd::Zero(M::kOutputs);
  std::optional<double> not_ok_since_;                  // the feedback not ok from this time on
  std::array<double, (kL > 0 ? 2 * kL : 1)> xi_now_{};  // of the sample being checked
};

}  // namespace pfgen::runtime
