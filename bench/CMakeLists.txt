# Benchmarks (not built by default): `bench/run.sh` builds and runs them.
add_executable(generation_timer EXCLUDE_FROM_ALL generation_timer.cpp)
target_link_libraries(generation_timer PRIVATE pfgen_core)
