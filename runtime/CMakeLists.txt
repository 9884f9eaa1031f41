# The runtime: header-only integrators, control laws, LQR gains, observer, closed loop.
add_library(pfgen_runtime INTERFACE)
add_library(pfgen::runtime ALIAS pfgen_runtime)
target_include_directories(pfgen_runtime INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                   $<INSTALL_INTERFACE:include>)
set_target_properties(pfgen_runtime PROPERTIES EXPORT_NAME runtime)
target_link_libraries(pfgen_runtime INTERFACE Eigen3::Eigen)

# Scenario files, CSV/PNG output and summaries, shared by every simulator and the tests.
# plugin.cpp builds the plugins of model files that are not built in (plugin.hpp): with
# this pfgen and compiler, against these headers (or the installed package's).
add_library(pfsim_support STATIC pfsim/scenario_loader.cpp pfsim/outputs.cpp pfsim/plugin.cpp
                          pfsim/monte_carlo.cpp)
get_target_property(pfsim_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
string(REPLACE ";" "|" pfsim_eigen_includes "${pfsim_eigen_includes}")  # lists: | between
target_compile_definitions(pfsim_support PRIVATE
  PFSIM_CXX_COMPILER="${CMAKE_CXX_COMPILER}"
  PFSIM_BUILD_PFGEN="$<TARGET_FILE:pfgen>"
  PFSIM_BUILD_INCLUDES="${CMAKE_CURRENT_SOURCE_DIR}/include|${CMAKE_CURRENT_SOURCE_DIR}/pfsim"
  PFSIM_EIGEN_INCLUDES="${pfsim_eigen_includes}"
  PFGEN_VERSION="${PROJECT_VERSION}")
target_include_directories(pfsim_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/pfsim)
target_link_libraries(pfsim_support PUBLIC pfgen::runtime pfgen_json pfgen_common ${CMAKE_DL_LIBS}
                                    PRIVATE tomlplusplus::tomlplusplus fmt::fmt)
pfgen_set_warnings(pfsim_support)

# pfgen_add_simulator (cmake/PfgenSimulator.cmake, also installed) with this tree's files.
set(PFGEN_SIMULATOR_MAIN ${CMAKE_CURRENT_SOURCE_DIR}/pfsim/pfsim_main.cpp)
set(PFGEN_SIMULATOR_MODELS ${PROJECT_SOURCE_DIR}/models)
set(PFGEN_SIMULATOR_VERSION ${PROJECT_VERSION})
include(${PROJECT_SOURCE_DIR}/cmake/PfgenSimulator.cmake)

set(m ${PROJECT_SOURCE_DIR}/models)
pfgen_add_simulator(pfsim MODELS
  ${m}/five_bar.toml ${m}/flexible_five_bar.toml ${m}/flexible_five_bar_computed.toml
  ${m}/five_bar_waypoints.toml ${m}/three_link_arm.toml
  ${m}/puck_circle.toml ${m}/puck_one_force_circle.toml ${m}/puck_one_force_line.toml
  ${m}/puck_rotation_line.toml ${m}/spatial_arm_sphere.toml)
