// The linear laws for the linearized subsystems: the transversal PID (4.16) per lambda
// component and the tangential law (4.17) with a piecewise reference.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace pfgen::runtime {

// A reference that is constant between breakpoints: value(t) = values[k] for
// times[k] <= t < times[k+1] (times ascending, times[0] <= 0).
class PiecewiseConstant {
 public:
  PiecewiseConstant() = default;
  explicit PiecewiseConstant(std::vector<std::pair<double, double>> steps)
      : steps_(std::move(steps)) {}
  double operator()(double t) const {
    double v = steps_.empty() ? 0.0 : steps_.front().second;
    for (const auto& [time, value] : steps_) {
      if (t >= time) v = value;
    }
    return v;
  }
  bool empty() const { return steps_.empty(); }

 private:
  std::vector<std::pair<double, double>> steps_;
};

// v_i = -kp e_i - kd e_i' - ki z_i with z_i' = e_i (4.16); the integral is clamped to
// +-integral_limit (anti-windup: the integral stops growing at the clamp).
struct PidGains {
  double kp = 0.0, kd = 0.0, ki = 0.0;
  double integral_limit = std::numeric_limits<double>::infinity();
};

inline double pid_output(const PidGains& g, double e, double de, double z) {
  return -g.kp * e - g.kd * de - g.ki * z;
}

inline double integral_rate(const PidGains& g, double e, double z) {
  if ((z >= g.integral_limit && e > 0) || (z <= -g.integral_limit && e < 0)) return 0.0;
  return e;
}

// (4.17): v = -k_position (eta1 - eta1_ref) + d/dt eta2_ref - k_speed (eta2 - eta2_ref).
// Position mode: eta2_ref = 0; speed mode: k_position = 0. References are piecewise
// constant, so their derivative is zero between the steps.
enum class TangentialMode { kPosition, kSpeed };

struct TangentialLaw {
  TangentialMode mode = TangentialMode::kSpeed;
  double k_position = 0.0, k_speed = 0.0;
  PiecewiseConstant reference;
  double period = 0.0;  // > 0 on a closed path: position errors are wrapped to one period
  // An open path given by waypoints ends at [lower, upper] (its projection stops there):
  // with `stops`, a speed reference is brought to zero over the last tenth of the way to
  // the end it moves to, reaching zero a fiftieth of the length before it.
  bool stops = false;
  double lower = 0.0, upper = 0.0;

  double speed_reference(double eta1, double t) const {
    const double r = reference(t);
    if (!stops || r == 0.0) return r;
    const double length = upper - lower;
    const double left = r > 0 ? upper - eta1 : eta1 - lower;
    return r * std::clamp((left - 0.02 * length) / (0.1 * length), 0.0, 1.0);
  }

  double position_error(double eta1, double t) const {
    double e = eta1 - reference(t);
    if (period > 0) e -= period * std::round(e / period);
    return e;
  }
  double output(const double* eta, double t) const {
    if (mode == TangentialMode::kPosition)
      return -k_position * position_error(eta[0], t) - k_speed * eta[1];
    return -k_speed * (eta[1] - speed_reference(eta[0], t));
  }
  // |pi - pi_ref| (position) or |Lf pi - speed_ref| (speed).
  double error(const double* eta, double t) const {
    return mode == TangentialMode::kPosition ? std::abs(position_error(eta[0], t))
                                             : std::abs(eta[1] - speed_reference(eta[0], t));
  }
  // The speed law towards a reference given from outside (a velocity field).
  double output_toward(const double* eta, double speed) const {
    return -k_speed * (eta[1] - speed);
  }
};

// A velocity field on a set of dimension c >= 2 (docs/sets.md): the speed references of
// pi_1 and pi_2 as functions of (pi_1, pi_2), the other components held at speed 0.
// Spiral: the Archimedean spiral r = pitch * phi / (2 pi) around `centre`, outwards and
// counter-clockwise, at `speed` along it: the direction r e_phi + pitch / (2 pi) e_r, so
// that each turn moves one pitch outwards.
struct VelocityField {
  enum class Kind { kNone, kSpiral } kind = Kind::kNone;
  double centre[2] = {0.0, 0.0};  // in pi's coordinates
  double pitch = 0.0, speed = 0.0;
  double period[2] = {0.0, 0.0};  // of a closed parameter's pi (0: open)

  bool active() const { return kind != Kind::kNone; }
  // pi - centre, on a closed parameter the nearest copy (pi jumps by the period at its seam).
  double offset(const double* pi, int k) const {
    double d = pi[k] - centre[k];
    if (period[k] > 0) d -= period[k] * std::round(d / period[k]);
    return d;
  }
  // The rate of the speed reference fed forward, at most the centripetal acceleration on the
  // spiral's sharpest turn (its curvature is 4 pi / pitch at the centre): near the centre,
  // where the field turns on a scale of the distance to it, the speed law takes over.
  void limit_rate(double* rate) const {
    const double most = 4.0 * 3.14159265358979323846 * speed * speed / pitch;
    const double norm = std::hypot(rate[0], rate[1]);
    if (norm > most) {
      rate[0] *= most / norm;
      rate[1] *= most / norm;
    }
  }
  void speeds(const double* pi, double* out) const {
    const double x = offset(pi, 0), y = offset(pi, 1);
    const double r = std::hypot(x, y);
    if (!(r > 0.0)) {  // at the centre: outwards along pi_1
      out[0] = speed;
      out[1] = 0.0;
      return;
    }
    const double radial = pitch / (2.0 * 3.14159265358979323846);
    // r e_phi + radial e_r, e_phi = (-y, x) / r, e_r = (x, y) / r.
    const double dx = -y + radial * x / r, dy = x + radial * y / r;
    const double norm = std::hypot(dx, dy);
    out[0] = speed * dx / norm;
    out[1] = speed * dy / norm;
  }
};

}  // namespace pfgen::runtime
