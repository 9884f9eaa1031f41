// Adapters that give the emitted code of every model in models/ one common interface,
// so that tests can loop over models. EMITTED_SCALAR is double or float.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "five_bar.hpp"
#include "five_bar_waypoints.hpp"
#include "flexible_five_bar.hpp"
#include "flexible_five_bar_computed.hpp"
#include "pendubot_line.hpp"
#include "puck_circle.hpp"
#include "puck_one_force_circle.hpp"
#include "puck_one_force_line.hpp"
#include "puck_rotation_line.hpp"
#include "spatial_arm_sphere.hpp"
#include "three_link_arm.hpp"
#include "three_link_arm_seam.hpp"
// The robots' code is built in the Release suite only, and in double only
// (tests/CMakeLists.txt); the float test defines PFGEN_EMITTED_FLOAT.
#if !PFGEN_SANITIZE && !PFGEN_EMITTED_FLOAT
#define PFGEN_EMITTED_ROBOTS 1
#include "panda_line.hpp"
#include "ur5_circle.hpp"
#include "ur5_seam.hpp"
#include "ur5_table.hpp"
#else
#define PFGEN_EMITTED_ROBOTS 0
#endif

namespace pfgen::testing {

template <typename S>
struct Emitted {
  // Every function returns its Status as an int (0 = ok).
  using QFn = std::function<int(const S* params, const S* q, S* out)>;
  using QdqFn = std::function<int(const S* params, const S* q, const S* dq, S* out)>;
  using XFn = std::function<int(const S* params, const S* x, S* out)>;
  using XStatusFn = std::function<int(const S* params, const S* x, S* out)>;
  using XuFn = std::function<int(const S* params, const S* x, const S* u, S* out)>;
  using QdqddqFn =
      std::function<int(const S* params, const S* q, const S* dq, const S* ddq, S* out)>;
  std::string file;
  int dof, inputs, outputs, states, transversal, tangential, decoupling_rows, feedback_rows,
      parameters;
  bool waypoint_path;  // lambda and pi from a projection onto a spline (PathState overloads)
  std::vector<std::string> parameter_names;
  std::vector<S> parameter_defaults;  // Params{} through params_to_array
  QFn mass_matrix, gravity_vector, input_matrix, output, output_jacobian;
  QdqFn coriolis_matrix, dissipation_vector, bias_forces;
  QdqddqFn inverse_dynamics;
  XuFn dynamics, feedback, transversal_feedback;
  XFn transversal_coordinates, tangential_coordinates;
  XStatusFn decoupling_matrix, drift_terms;
};

#define PFGEN_EMITTED(NS, S) PFGEN_EMITTED_FROM(NS, S, "models/" #NS ".toml")
#define PFGEN_EMITTED_FROM(NS, S, FILE)                                                            \
  [] {                                                                                             \
    Emitted<S> e;                                                                                  \
    e.file = FILE;                                                                                 \
    e.dof = NS::kDof;                                                                              \
    e.inputs = NS::kInputs;                                                                        \
    e.outputs = NS::kOutputs;                                                                      \
    e.states = NS::kStates;                                                                        \
    e.transversal = NS::kTransversal;                                                              \
    e.tangential = NS::kTangential;                                                                \
    e.decoupling_rows = NS::kDecouplingRows;                                                       \
    e.feedback_rows = NS::kFeedbackRows;                                                           \
    e.parameters = NS::kParameters;                                                                \
    e.waypoint_path = NS::kWaypointPath;                                                           \
    for (int i = 0; i < NS::kParameters; ++i) e.parameter_names.push_back(NS::kParameterNames[i]); \
    e.parameter_defaults.resize(NS::kParameters);                                                  \
    NS::params_to_array(NS::Params{}, e.parameter_defaults.data());                                \
    auto P = [](const S* v) { return NS::params_from_array(v); };                                  \
    e.mass_matrix = [P](const S* v, const S* q, S* o) {                                            \
      return static_cast<int>(NS::mass_matrix(P(v), q, o));                                        \
    };                                                                                             \
    e.gravity_vector = [P](const S* v, const S* q, S* o) {                                         \
      return static_cast<int>(NS::gravity_vector(P(v), q, o));                                     \
    };                                                                                             \
    e.input_matrix = [P](const S* v, const S* q, S* o) {                                           \
      return static_cast<int>(NS::input_matrix(P(v), q, o));                                       \
    };                                                                                             \
    e.output = [P](const S* v, const S* q, S* o) {                                                 \
      return static_cast<int>(NS::output(P(v), q, o));                                             \
    };                                                                                             \
    e.output_jacobian = [P](const S* v, const S* q, S* o) {                                        \
      return static_cast<int>(NS::output_jacobian(P(v), q, o));                                    \
    };                                                                                             \
    e.coriolis_matrix = [P](const S* v, const S* q, const S* dq, S* o) {                           \
      return static_cast<int>(NS::coriolis_matrix(P(v), q, dq, o));                                \
    };                                                                                             \
    e.dissipation_vector = [P](const S* v, const S* q, const S* dq, S* o) {                        \
      return static_cast<int>(NS::dissipation_vector(P(v), q, dq, o));                             \
    };                                                                                             \
    e.bias_forces = [P](const S* v, const S* q, const S* dq, S* o) {                               \
      return static_cast<int>(NS::bias_forces(P(v), q, dq, o));                                    \
    };                                                                                             \
    e.inverse_dynamics = [P](const S* v, const S* q, const S* dq, const S* a, S* o) {              \
      return static_cast<int>(NS::inverse_dynamics(P(v), q, dq, a, o));                            \
    };                                                                                             \
    e.dynamics = [P](const S* v, const S* x, const S* u, S* o) {                                   \
      return static_cast<int>(NS::dynamics(P(v), x, u, o));                                        \
    };                                                                                             \
    e.feedback = [P](const S* v, const S* x, const S* w, S* o) {                                   \
      return static_cast<int>(NS::feedback(P(v), x, w, o));                                        \
    };                                                                                             \
    e.transversal_feedback = [P](const S* v, const S* x, const S* w, S* o) {                       \
      return static_cast<int>(NS::transversal_feedback(P(v), x, w, o));                            \
    };                                                                                             \
    e.transversal_coordinates = [P](const S* v, const S* x, S* o) {                                \
      return static_cast<int>(NS::transversal_coordinates(P(v), x, o));                            \
    };                                                                                             \
    e.tangential_coordinates = [P](const S* v, const S* x, S* o) {                                 \
      return static_cast<int>(NS::tangential_coordinates(P(v), x, o));                             \
    };                                                                                             \
    e.decoupling_matrix = [P](const S* v, const S* x, S* o) {                                      \
      return static_cast<int>(NS::decoupling_matrix(P(v), x, o));                                  \
    };                                                                                             \
    e.drift_terms = [P](const S* v, const S* x, S* o) {                                            \
      return static_cast<int>(NS::drift_terms(P(v), x, o));                                        \
    };                                                                                             \
    return e;                                                                                      \
  }()

template <typename S>
std::vector<Emitted<S>> emitted_models() {
  return {
    PFGEN_EMITTED(five_bar, S), PFGEN_EMITTED(five_bar_waypoints, S),
        PFGEN_EMITTED(flexible_five_bar, S), PFGEN_EMITTED(flexible_five_bar_computed, S),
        PFGEN_EMITTED(pendubot_line, S), PFGEN_EMITTED(puck_circle, S),
        PFGEN_EMITTED(puck_one_force_circle, S), PFGEN_EMITTED(puck_one_force_line, S),
        PFGEN_EMITTED(puck_rotation_line, S), PFGEN_EMITTED(spatial_arm_sphere, S),
        PFGEN_EMITTED(three_link_arm, S), PFGEN_EMITTED(three_link_arm_seam, S),
#if PFGEN_EMITTED_ROBOTS
        PFGEN_EMITTED(ur5_circle, S), PFGEN_EMITTED(ur5_seam, S), PFGEN_EMITTED(ur5_table, S),
        PFGEN_EMITTED(panda_line, S),
#endif
  };
}

}  // namespace pfgen::testing
