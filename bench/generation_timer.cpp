// Times pfgen's generation stages for each model given: the median of RUNS runs of
// load, mechanics, control, IR lowering with CSE, and printing. One JSON line per model.
// usage: generation_timer RUNS MODEL...
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "pfgen/app/pipeline.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: generation_timer RUNS MODEL...\n");
    return 2;
  }
  const int runs = std::atoi(argv[1]);
  for (int m = 2; m < argc; ++m) {
    std::vector<pfgen::StageTimes> times;
    for (int r = 0; r < runs; ++r) {
      pfgen::StageTimes t;
      pfgen::EmitOptions options;
      options.generator_version = "bench";
      pfgen::generate_from_file(argv[m], options, t);
      times.push_back(t);
    }
    auto median = [&](double pfgen::StageTimes::*field) {
      std::vector<double> v;
      for (const auto& t : times) v.push_back(t.*field);
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    std::vector<double> totals;
    for (const auto& t : times) totals.push_back(t.total());
    std::sort(totals.begin(), totals.end());
    std::printf(
        "{\"model\": \"%s\", \"load\": %.6f, \"mechanics\": %.6f, \"control\": %.6f, \"lowering\": "
        "%.6f, "
        "\"printing\": %.6f, \"total\": %.6f}\n",
        argv[m], median(&pfgen::StageTimes::load), median(&pfgen::StageTimes::mechanics),
        median(&pfgen::StageTimes::control), median(&pfgen::StageTimes::lowering),
        median(&pfgen::StageTimes::printing), totals[totals.size() / 2]);
  }
  return 0;
}
