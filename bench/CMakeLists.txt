# Benchmarks (not built by default): `bench/run.sh` builds and runs them.
add_executable(generation_timer EXCLUDE_FROM_ALL generation_timer.cpp)
target_link_libraries(generation_timer PRIVATE pfgen_core)

# The five-bar's feedback on its circle given analytically (models/five_bar.toml) and on the
# spline through 64 points of it (tests/models/five_bar_circle64.toml), warm-started from a
# PathState as firmware calls it: docs/performance.md, "Paths given by waypoints".
find_package(benchmark QUIET)
if(benchmark_FOUND)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/path_feedback)
  pfgen_generate(${PROJECT_SOURCE_DIR}/tests/models/five_bar_circle64.toml ${dir}/five_bar_circle64)
  add_executable(path_feedback_bench EXCLUDE_FROM_ALL path_feedback_bench.cpp
                 ${dir}/five_bar_circle64/five_bar_circle64.cpp
                 ${PROJECT_SOURCE_DIR}/generated/five_bar/five_bar.cpp)
  target_include_directories(path_feedback_bench PRIVATE ${dir}/five_bar_circle64
                                                         ${PROJECT_SOURCE_DIR}/generated/five_bar)
  target_compile_options(path_feedback_bench PRIVATE -O2)
  target_link_libraries(path_feedback_bench PRIVATE benchmark::benchmark)
  pfgen_set_warnings(path_feedback_bench)
endif()
