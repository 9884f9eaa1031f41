// pfgen report: the Markdown derivation report and the singularity map for every model of
// models/, the failures the maps must show, and safe writing.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <vector>

#include "pfgen/model/model_loader.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

namespace fs = std::filesystem;
using testing::read_file;
using testing::run_pfgen;

const char* const kModels[] = {
    "five_bar",           "flexible_five_bar",     "flexible_five_bar_computed",
    "puck_circle",        "puck_one_force_circle", "puck_one_force_line",
    "puck_rotation_line", "three_link_arm",        "pendubot_line"};

// The counts the report states for its map: reached, (3.26) failing, (3.15) failing.
std::array<int, 3> map_counts(const std::string& md) {
  const std::size_t at = md.find(" points reached; (3.26) fails at ");
  EXPECT_NE(at, std::string::npos);
  std::array<int, 3> c{};
  const std::size_t start = md.rfind(' ', at - 1) + 1;
  std::sscanf(md.c_str() + start, "%d points reached; (3.26) fails at %d, (3.15) at %d", &c[0],
              &c[1], &c[2]);
  return c;
}

TEST(ReportTest, EveryModelGetsAReportAndASingularityMap) {
  for (const char* name : kModels) {
    SCOPED_TRACE(name);
    const std::string dir = ::testing::TempDir() + "/pfgen_report_" + name;
    fs::remove_all(dir);
    std::string out, err;
    ASSERT_EQ(run_pfgen({"report", std::string("models/") + name + ".toml", "-o", dir, "-q",
                         "--grid", "41"},
                        out, err),
              0)
        << err;
    EXPECT_EQ(err, "");  // -q, and gnuplot drew the map
    const std::string md = read_file(dir + "/" + name + ".md");
    for (const char* section :
         {"## The model", "## Mechanics (3.8)", "## State space (3.10)", "## Virtual outputs",
          "## Conditions", "## Singularity map", "$$M(q) = \\begin{bmatrix}", "\\lambda_{1}",
          "(3.15)", "(3.26)", "Along the path, at "}) {
      EXPECT_NE(md.find(section), std::string::npos) << section;
    }
    // f, g and the decoupling matrix where the path starts (issue 20.2: the five-bar's
    // seed is the circle's centre, where pi is singular), not at the seed.
    EXPECT_NE(md.find("At the path's start, "), std::string::npos);
    EXPECT_EQ(md.find("At the seed"), std::string::npos);
    EXPECT_GT(fs::file_size(dir + "/singularity_map.png"), 5000u);
    EXPECT_GT(map_counts(md)[0], 100);  // a region around the path is reached
    // The content, not only the headings: the along-path verdict and margin are check's,
    // and every parameter is listed with its value.
    std::string json, check_err;
    ASSERT_EQ(
        run_pfgen({"check", std::string("models/") + name + ".toml", "--json"}, json, check_err),
        0);
    std::smatch margin;
    ASSERT_TRUE(std::regex_search(json, margin, std::regex("\"min_margin_3_15\": ([-0-9.e+]+)")));
    char expected[64];
    std::snprintf(expected, sizeof expected, "smallest margin %.6g", std::stod(margin[1]));
    const bool holds = json.find("\"transversal_ok\": true") != std::string::npos;
    EXPECT_NE(md.find(std::string("- (3.15) transversal: **") + (holds ? "holds" : "fails") +
                      "**, " + expected),
              std::string::npos)
        << expected;
    const Model m = load_model(std::string("models/") + name + ".toml");
    for (const auto& p : m.parameters) {
      char row[128];
      std::snprintf(row, sizeof row, "| %s | %.9g |", p.name.c_str(), p.value);
      EXPECT_NE(md.find(row), std::string::npos) << row;
    }
  }
}

TEST(ReportTest, MapsShowWhereTheConditionsFail) {
  std::string out, err;
  const std::string dir = ::testing::TempDir() + "/pfgen_report_maps";
  // Example 3.3.2: one force along y1, so (3.15) fails on the line y1 = 0.
  fs::remove_all(dir);
  ASSERT_EQ(
      run_pfgen({"report", "models/puck_one_force_circle.toml", "-o", dir, "-q", "--grid", "41"},
                out, err),
      0);
  const auto one_force = map_counts(read_file(dir + "/puck_one_force_circle.md"));
  EXPECT_EQ(one_force[0], 41 * 41);  // the puck reaches the whole plane
  EXPECT_EQ(one_force[1], 0);        // (3.26) does not apply (m < p): nothing counted
  // The (3.15) ratio grows with |y1| / |y|: small next to the line, large away from it.
  std::ifstream data(dir + "/map.dat");
  double near_line = 1, far = 1;
  for (std::string line; std::getline(data, line);) {
    double u = 0, v = 0, r15 = 0;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string t26;
    fields >> u >> v >> t26 >> r15;
    if (std::hypot(u, v) < 0.5) continue;
    if (std::fabs(u) < 0.1) near_line = std::min(near_line, r15);
    if (std::fabs(u) > 1.0) far = std::min(far, r15);
  }
  EXPECT_LT(near_line, 0.05);
  EXPECT_GT(far, 0.1);  // 0.14 at the window's corners
  // The five-bar: (3.26) fails where sin(q1 - q2) = 0, the workspace's boundary circles.
  fs::remove_all(dir);
  ASSERT_EQ(run_pfgen({"report", "models/five_bar.toml", "-o", dir, "-q"}, out, err), 0);
  EXPECT_GT(map_counts(read_file(dir + "/five_bar.md"))[1], 0);
  // The puck with two forces: nothing fails on the reached plane.
  fs::remove_all(dir);
  ASSERT_EQ(run_pfgen({"report", "models/puck_circle.toml", "-o", dir, "-q"}, out, err), 0);
  EXPECT_EQ(map_counts(read_file(dir + "/puck_circle.md"))[1], 0);
}

// Figure 5.8: in the vertical plane through the base's axis ([report] of the model), (3.26)
// fails on (5.21). There l1 cos q1 - l cos q2 = rho (l1 A cos q1 - B cos q2) with
// A = sum_j Phi_j phi_j(l) = 3.7740 and B = sum_j Phi_ja phi_j(l) = 1.5310 (Table 5.2), so
// cos q2 = l1 (1 - rho A) cos q1 / (l - rho B) and, with the modes at rest and y2 = 0, the
// tip's distance from the axis is |y1| = |l1 cos q1 - l cos q2| = 0.0482 |cos q1| <= 0.0482 m:
// a thin band along the axis, above the base and below it, which no grid point lands on; the
// sign change of det(dh*g_v) marks it.
TEST(ReportTest, FlexibleFiveBarMapShowsWhere5_21Fails) {
  std::string out, err;
  const std::string dir = ::testing::TempDir() + "/pfgen_report_flexible";
  fs::remove_all(dir);
  ASSERT_EQ(run_pfgen({"report", "models/flexible_five_bar.toml", "-o", dir, "-q"}, out, err), 0)
      << err;
  const std::string md = read_file(dir + "/flexible_five_bar.md");
  EXPECT_NE(md.find("the plane through (0, 0, 0) along y1 and y3 ([report])"), std::string::npos);
  const auto counts = map_counts(md);
  EXPECT_GT(counts[1], 40);
  EXPECT_EQ(counts[2], 0);  // (3.15) holds on the whole reached plane
  std::ifstream data(dir + "/map.dat");
  std::vector<double> us;
  int crossings = 0, far_from_axis = 0;
  double v_low = 1e9, v_high = -1e9;
  for (std::string line; std::getline(data, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double u = 0, v = 0;
    std::string r26, r15;
    int crossing = 0;
    fields >> u >> v >> r26 >> r15 >> crossing;
    ASSERT_FALSE(fields.fail()) << line;
    if (us.empty() || u > us.back()) us.push_back(u);
    if (crossing == 0) continue;
    ++crossings;
    if (std::fabs(u) > 0.0482 + 0.0246) ++far_from_axis;  // band plus one grid step (81 points)
    v_low = std::min(v_low, v), v_high = std::max(v_high, v);
  }
  ASSERT_EQ(us.size(), 81u);
  EXPECT_NEAR(us[1] - us[0], 0.0245, 0.0005);
  EXPECT_GT(crossings, 40);
  EXPECT_EQ(far_from_axis, 0);
  EXPECT_GT(v_high, 0.4);  // above the base (the workspace reaches y3 = 0.59)
  EXPECT_LT(v_low, -1.0);  // and below it (down to y3 = -1.19)
}

// A chain of more than kSymbolicRobotDof joints: its M, C and G are never formed
// symbolically, and the report says where they come from instead of printing them; the rest
// of the report (conditions, map) is there as for every model.
TEST(ReportTest, RobotReportNamesTheNewtonEulerSweeps) {
  const std::string dir = ::testing::TempDir() + "/pfgen_report_ur5";
  fs::remove_all(dir);
  std::string out, err;
  ASSERT_EQ(
      run_pfgen({"report", "models/ur5_circle.toml", "-o", dir, "-q", "--grid", "21"}, out, err), 0)
      << err;
  const std::string md = read_file(dir + "/ur5_circle.md");
  EXPECT_NE(md.find("computed by recursive Newton–Euler sweeps"), std::string::npos);
  EXPECT_EQ(md.find("$$M(q) ="), std::string::npos);
  EXPECT_NE(md.find("$$B(q) = "), std::string::npos);
  EXPECT_NE(md.find("- (3.15) transversal: **holds**"), std::string::npos);
  EXPECT_GT(map_counts(md)[0], 20);
}

TEST(ReportTest, BadInputAndForeignFolders) {
  std::string out, err;
  const std::string dir = ::testing::TempDir() + "/pfgen_report_bad";
  fs::remove_all(dir);
  EXPECT_EQ(run_pfgen({"report", "tests/bad_models/unknown_name.toml", "-o", dir}, out, err), 2);
  EXPECT_FALSE(fs::exists(dir));
  fs::create_directories(dir);
  std::ofstream(dir + "/notes.txt") << "mine\n";
  EXPECT_EQ(run_pfgen({"report", "models/puck_circle.toml", "-o", dir, "-q"}, out, err), 2);
  EXPECT_NE(err.find("notes.txt, which is not part of a report"), std::string::npos) << err;
  EXPECT_TRUE(fs::exists(dir + "/notes.txt"));
  EXPECT_EQ(run_pfgen({"report", "models/puck_circle.toml", "-o", dir, "-q", "--force"}, out, err),
            0);
  EXPECT_FALSE(fs::exists(dir + "/notes.txt"));
  // A second report replaces the first without --force.
  EXPECT_EQ(run_pfgen({"report", "models/puck_circle.toml", "-o", dir, "-q"}, out, err), 0);
}

}  // namespace
}  // namespace pfgen
