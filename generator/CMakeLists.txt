# The generator: model loading, mechanics, control quantities, conditions, emission, CLI.
set(pfgen_templates_header ${CMAKE_CURRENT_BINARY_DIR}/include/pfgen_templates.hpp)
add_custom_command(
  OUTPUT ${pfgen_templates_header}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${pfgen_templates_header}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/templates.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/templates/controller.hpp.in
          ${PROJECT_SOURCE_DIR}/templates/controller.cpp.in
          ${PROJECT_SOURCE_DIR}/templates/controller_test.cpp.in
          ${PROJECT_SOURCE_DIR}/templates/test_runner_gtest.in
          ${PROJECT_SOURCE_DIR}/templates/test_runner_plain.in
          ${CMAKE_CURRENT_SOURCE_DIR}/templates.cmake
  COMMENT "Embedding templates/")

add_library(pfgen_core STATIC
  ${pfgen_templates_header}
  src/diagnostics.cpp
  src/expression_parser.cpp
  src/text_safety.cpp
  src/exact_double.cpp
  src/cpp_names.cpp
  src/model_loader.cpp
  src/model_validation.cpp
  src/derivative.cpp
  src/mechanics.cpp
  src/control.cpp
  src/numeric_function.cpp
  src/evaluation.cpp
  src/canonical_print.cpp
  src/condition_simplify.cpp
  src/inverse_kinematics.cpp
  src/conditions.cpp
  src/ir.cpp
  src/ir_derivative.cpp
  src/ir_sharing.cpp
  src/emitted_derivatives.cpp
  src/beam_modes.cpp
  src/child_process.cpp
  src/derivation_budget.cpp
  src/singularity_map.cpp
  src/report.cpp
  src/pipeline.cpp
  src/folder_output.cpp
  src/mass_solve.cpp
  src/code_block.cpp
  src/emit.cpp
  src/cli.cpp
)
add_library(pfgen::core ALIAS pfgen_core)

# JSON output, shared by pfgen and pfsim (no GiNaC).
add_library(pfgen_json STATIC src/json_writer.cpp)
target_include_directories(pfgen_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pfgen_json PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)
pfgen_set_warnings(pfgen_json)
target_include_directories(pfgen_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(pfgen_core PUBLIC PkgConfig::GINAC Eigen3::Eigen pfgen_json
                                 PRIVATE tomlplusplus::tomlplusplus CLI11::CLI11 fmt::fmt)
target_compile_definitions(pfgen_core PRIVATE PFGEN_VERSION="${PROJECT_VERSION}")
pfgen_set_warnings(pfgen_core)

add_executable(pfgen src/main.cpp)
target_link_libraries(pfgen PRIVATE pfgen_core)
pfgen_set_warnings(pfgen)
