// Helpers shared by pfgen's tests: loading models, seeded random states, numeric
// evaluation of model expressions, matrix comparison with readable failures.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <string>

#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/control/control.hpp"
#include "pfgen/ir/numeric_function.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen::testing {

// Path of a file in the source tree.
std::string source_path(const std::string& relative);

// A model with everything derived from it.
struct Derived {
  Model model;
  Mechanics mechanics;
  ControlQuantities control;
  std::unique_ptr<Evaluator> evaluator;
};
Derived derive(const std::string& relative_path);

// Seeded generator; the seed is printed by failing assertions through SCOPED_TRACE.
class RandomStates {
 public:
  explicit RandomStates(unsigned seed) : seed_(seed), rng_(seed) {}
  unsigned seed() const { return seed_; }
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  Eigen::VectorXd vector(long n, double lo, double hi);
  // q near the model's seed (or in [-1.5, 1.5]) and dq in [-1, 1].
  Eigen::VectorXd configuration(const Model& model);

 private:
  unsigned seed_;
  std::mt19937 rng_;
};

// Numeric value of one model expression (in parameters, q, dq, u) at a state.
class ScalarFunction {
 public:
  ScalarFunction(const Model& model, const GiNaC::ex& e);
  double operator()(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                    const Eigen::VectorXd& u = {}) const;

 private:
  const Model& model_;
  NumericFunction f_;
};

// EXPECT that a and b agree entry by entry: |a_ij - b_ij| <= abs + rel*max(|a_ij|, |b_ij|),
// printing both on failure.
::testing::AssertionResult matrices_near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                         double rel, double abs = 0.0);
// The same with each entry's scale at least its row's largest entry: for rows computed
// through one solve with M (the decoupling matrix, grad' M^-1 B), whose rounding is relative
// to the row, not to each entry.
::testing::AssertionResult rows_near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                     double rel, double abs = 0.0);

// Runs the CLI in-process; returns the exit status and fills stdout/stderr.
int run_pfgen(const std::vector<std::string>& args, std::string& out, std::string& err);

std::string read_file(const std::string& path);
void write_file(const std::string& path, const std::string& text);

// Runs a shell command; its exit status (-1 when it did not exit), and what it printed on
// stdout and stderr in `output` when given.
int run_command(const std::string& command, std::string* output = nullptr);

// `s` single-quoted for /bin/sh, whatever it holds.
std::string shell_quote(const std::string& s);

// A fresh, empty folder for one test under the test temp folder.
std::string scratch_folder(const std::string& name);

}  // namespace pfgen::testing
