// Clamped-free beam constants of (5.3)/(5.8) against the independently computed values
// of ERRATA 1 (l = 0.593 m): |phi_j(l)| = 2/sqrt(l) for every mode.
#include "pfgen/mechanics/beam_modes.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"

namespace pfgen {
namespace {

TEST(BeamModesTest, MatchTheErrataForTheThesisBeam) {
  const auto modes = clamped_free_modes(0.593, 3);
  ASSERT_EQ(modes.size(), 3u);
  const double kl[3] = {1.875104, 4.694091, 7.854757};
  const double tip[3] = {2.597184, -2.597184, 2.597184};
  const double integral[3] = {0.602954, 0.334159, 0.195924};
  const double moment[3] = {0.259753, 0.041449, 0.014803};
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(modes[j].k * 0.593, kl[j], 1e-6);
    EXPECT_NEAR(modes[j].tip, tip[j], 1e-6);
    EXPECT_NEAR(std::abs(modes[j].tip), 2 / std::sqrt(0.593), 1e-9);
    EXPECT_NEAR(modes[j].integral, integral[j], 1e-6);
    EXPECT_NEAR(modes[j].moment, moment[j], 1e-6);
    // The clamped end: phi(0) = 0, and cos(kl) cosh(kl) + 1 = 0.
    EXPECT_NEAR(mode_shape(modes[j], 0.593, 0.0), 0.0, 1e-12);
    EXPECT_NEAR(std::cos(modes[j].k * 0.593) * std::cosh(modes[j].k * 0.593) + 1, 0.0, 1e-9);
  }
  // Orthonormal modes (trapezoid check with a fine grid).
  double dot = 0.0, self = 0.0;
  const int n = 200000;
  for (int i = 0; i <= n; ++i) {
    const double a = 0.593 * i / n, w = (i == 0 || i == n) ? 0.5 : 1.0;
    dot += w * mode_shape(modes[0], 0.593, a) * mode_shape(modes[1], 0.593, a);
    self += w * std::pow(mode_shape(modes[2], 0.593, a), 2);
  }
  EXPECT_NEAR(dot * 0.593 / n, 0.0, 1e-8);
  EXPECT_NEAR(self * 0.593 / n, 1.0, 1e-8);
}

TEST(BeamModesTest, CommandPrintsModelParameters) {
  std::string out, err;
  ASSERT_EQ(testing::run_pfgen({"beam", "--length", "0.593"}, out, err), 0);
  EXPECT_NE(out.find("phi4l = 2.59718358"), std::string::npos) << out;
  EXPECT_NE(out.find("phi5l = -2.59718358"), std::string::npos) << out;
  EXPECT_NE(out.find("Phi6a = 0.01480288"), std::string::npos) << out;
  // The computed variant of the flexible five-bar uses exactly these constants.
  const std::string model =
      testing::read_file(testing::source_path("models/flexible_five_bar_computed.toml"));
  EXPECT_NE(model.find("phi4l = 2.59718358289085"), std::string::npos);
}

}  // namespace
}  // namespace pfgen
