// PFGEN_RUNTIME_MODEL(NS) gives the emitted code in namespace NS (pfgen generate) the
// static interface the runtime's templates use: one struct per model, no virtual calls.
// Use it at global scope (it adds a using-directive to namespace NS).
#pragma once

namespace pfgen::runtime {

// What a path's emitted code does not declare: kSetClosed is emitted for sets of dimension
// c > 1 only (docs/sets.md), so that a path's code stays as it was. The adapter's
// using-directive makes NS::kSetClosed find this one only where NS has none of its own.
namespace set_defaults {
inline constexpr bool kSetClosed[1] = {false};
}  // namespace set_defaults

// The curve's parameters as an array on a path (one) as on a set (c): the emitted
// path_point and path_tangent take a scalar theta on a path and an array on a set.
template <class P>
bool call_with_parameters(bool (*f)(const P&, double, double*) noexcept, const P& p,
                          const double* theta, double* out) {
  return f(p, theta[0], out);
}
template <class P>
bool call_with_parameters(bool (*f)(const P&, const double*, double*) noexcept, const P& p,
                          const double* theta, double* out) {
  return f(p, theta, out);
}

}  // namespace pfgen::runtime

#define PFGEN_RUNTIME_MODEL(NS)                                                                   \
  namespace NS {                                                                                  \
  using namespace ::pfgen::runtime::set_defaults;                                                 \
  }                                                                                               \
  struct NS##_model {                                                                             \
    using Params = NS::Params;                                                                    \
    [[maybe_unused]] static constexpr const char* kName = #NS;                                    \
    [[maybe_unused]] static constexpr const char* kContentHash = NS::kContentHash;                \
    [[maybe_unused]] static constexpr const double* kInputLimit = NS::kInputLimit;                \
    /* [[maybe_unused]]: a test using a few of them must not warn about the others */             \
    [[maybe_unused]] static constexpr int kDof = NS::kDof, kInputs = NS::kInputs,                 \
                                          kOutputs = NS::kOutputs, kStates = NS::kStates,         \
                                          kTransversal = NS::kTransversal,                        \
                                          kTangential = NS::kTangential,                          \
                                          kFeedbackRows = NS::kFeedbackRows;                      \
    [[maybe_unused]] static constexpr bool kHasCurve = NS::kHasCurve,                             \
                                           kPathClosed = NS::kPathClosed,                         \
                                           kWaypointPath = NS::kWaypointPath;                     \
    static int dynamics(const Params& p, const double* x, const double* u, double* xdot) {        \
      return static_cast<int>(NS::dynamics(p, x, u, xdot));                                       \
    }                                                                                             \
    static int feedback(const Params& p, const double* x, const double* v, double* u) {           \
      return static_cast<int>(NS::feedback(p, x, v, u));                                          \
    }                                                                                             \
    static int transversal_feedback(const Params& p, const double* x, const double* v,            \
                                    double* u) {                                                  \
      return static_cast<int>(NS::transversal_feedback(p, x, v, u));                              \
    }                                                                                             \
    static void transversal_coordinates(const Params& p, const double* x, double* xi) {           \
      NS::transversal_coordinates(p, x, xi);                                                      \
    }                                                                                             \
    static void tangential_coordinates(const Params& p, const double* x, double* eta) {           \
      NS::tangential_coordinates(p, x, eta);                                                      \
    }                                                                                             \
    static void mass_matrix(const Params& p, const double* q, double* m) {                        \
      NS::mass_matrix(p, q, m);                                                                   \
    }                                                                                             \
    static void input_matrix(const Params& p, const double* q, double* b) {                       \
      NS::input_matrix(p, q, b);                                                                  \
    }                                                                                             \
    static void output(const Params& p, const double* q, double* y) { NS::output(p, q, y); }      \
    static void output_jacobian(const Params& p, const double* q, double* j) {                    \
      NS::output_jacobian(p, q, j);                                                               \
    }                                                                                             \
    /* c: 1 on a path; theta has kSetDimension entries, path_tangent gives kOutputs x c */        \
    [[maybe_unused]] static constexpr int kSetDimension = NS::kOutputs - NS::kTransversal / 2;    \
    static bool set_closed(int k) {                                                               \
      return kSetDimension == 1 ? NS::kPathClosed : NS::kSetClosed[k];                            \
    }                                                                                             \
    static bool path_point(const Params& p, const double* theta, double* y) {                     \
      return ::pfgen::runtime::call_with_parameters(&NS::path_point, p, theta, y);                \
    }                                                                                             \
    static bool path_tangent(const Params& p, const double* theta, double* dy) {                  \
      return ::pfgen::runtime::call_with_parameters(&NS::path_tangent, p, theta, dy);             \
    }                                                                                             \
    static bool path_interval(const Params& p, double* i) { return NS::path_interval(p, i); }     \
    [[maybe_unused]] static constexpr int kParameters = NS::kParameters;                          \
    [[maybe_unused]] static constexpr const char* const* kCoordinateNames = NS::kCoordinateNames; \
    [[maybe_unused]] static constexpr const char* const* kInputNames = NS::kInputNames;           \
    [[maybe_unused]] static constexpr const char* const* kCoordinateUnits = NS::kCoordinateUnits; \
    [[maybe_unused]] static constexpr const char* const* kInputUnits = NS::kInputUnits;           \
    [[maybe_unused]] static constexpr const char* kOutputUnit = NS::kOutputUnit;                  \
    [[maybe_unused]] static constexpr const char* kProjectionUnit = NS::kProjectionUnit;          \
    [[maybe_unused]] static constexpr const char* kConstraintUnit = NS::kConstraintUnit;          \
    [[maybe_unused]] static constexpr int kSketchPoints = NS::kSketchPoints,                      \
                                          kSketchDimension = NS::kSketchDimension;                \
    [[maybe_unused]] static constexpr const int* kSketchLines = NS::kSketchLines;                 \
    [[maybe_unused]] static constexpr int kSketchLineEntries =                                    \
        sizeof(NS::kSketchLines) / sizeof(int);                                                   \
    static void sketch(const Params& p, const double* q, double* points) {                        \
      NS::sketch(p, q, points);                                                                   \
    }                                                                                             \
    static const char* parameter_name(int i) { return NS::kParameterNames[i]; }                   \
    static Params params_from_array(const double* v) { return NS::params_from_array(v); }         \
    static void params_to_array(const Params& p, double* v) { NS::params_to_array(p, v); }        \
  }
