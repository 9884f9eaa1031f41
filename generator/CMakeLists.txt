# The generator, one library per pipeline stage (README, "Layout"). A stage's headers are
# in STAGE/include/pfgen/STAGE/ and reach only the stages that link it, so an include of a
# higher stage does not compile: the build keeps the layering
#   common <- path <- robot <- model <- symbolic <- ir <- mechanics <- control <- analysis <- emit <- report <- app
# (each may use any stage to its left; tests/layering_test.cpp checks the include graph).

# pfgen_stage(NAME SOURCES... [DEPENDS stage...] [PRIVATE_LIBS target...])
function(pfgen_stage name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS;PRIVATE_LIBS" ${ARGN})
  add_library(pfgen_${name} STATIC ${ARG_SOURCES})
  target_include_directories(pfgen_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${name}/include)
  set(deps)
  foreach(dep ${ARG_DEPENDS})
    list(APPEND deps pfgen_${dep})
  endforeach()
  target_link_libraries(pfgen_${name} PUBLIC ${deps} PRIVATE fmt::fmt ${ARG_PRIVATE_LIBS})
  pfgen_set_warnings(pfgen_${name})
endfunction()

# JSON output, shared by pfgen and pfsim (no GiNaC).
add_library(pfgen_json STATIC common/json_writer.cpp)
target_include_directories(pfgen_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common/include)
target_link_libraries(pfgen_json PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)
pfgen_set_warnings(pfgen_json)

pfgen_stage(common SOURCES common/diagnostics.cpp common/text_safety.cpp common/nearest_name.cpp
                           common/child_process.cpp common/folder_output.cpp)
target_link_libraries(pfgen_common PUBLIC pfgen_json)
# Waypoint splines and the projection onto them (Eigen; the projection's text is the emitted
# one, templates/spline_path.inc).
pfgen_stage(path SOURCES path/waypoint_spline.cpp DEPENDS common)
target_include_directories(pfgen_path PUBLIC ${PROJECT_SOURCE_DIR}/templates)
target_link_libraries(pfgen_path PUBLIC Eigen3::Eigen)
pfgen_stage(robot SOURCES robot/urdf_chain.cpp robot/chain_lagrangian.cpp
            DEPENDS common PRIVATE_LIBS PkgConfig::URDFDOM Eigen3::Eigen)
target_link_libraries(pfgen_robot PUBLIC PkgConfig::GINAC)
pfgen_stage(model
  SOURCES model/exact_double.cpp model/expression_parser.cpp model/cpp_names.cpp model/model.cpp
          model/model_loader.cpp model/parameter_plausibility.cpp model/robot_section.cpp
          model/waypoint_file.cpp
  DEPENDS common path robot PRIVATE_LIBS tomlplusplus::tomlplusplus)
target_link_libraries(pfgen_model PUBLIC PkgConfig::GINAC)
pfgen_stage(symbolic
  SOURCES symbolic/derivative.cpp symbolic/canonical_print.cpp symbolic/condition_simplify.cpp
          symbolic/expression_size.cpp
  DEPENDS model)
pfgen_stage(ir SOURCES ir/ir.cpp ir/ir_derivative.cpp ir/ir_sharing.cpp ir/numeric_function.cpp
            DEPENDS model)
pfgen_stage(mechanics
  SOURCES mechanics/mechanics.cpp mechanics/model_validation.cpp mechanics/beam_modes.cpp
          mechanics/newton_euler.cpp
  DEPENDS symbolic ir)
target_link_libraries(pfgen_mechanics PUBLIC Eigen3::Eigen)
pfgen_stage(control SOURCES control/control.cpp control/symbolic_conditions.cpp
            DEPENDS mechanics)
pfgen_stage(analysis
  SOURCES analysis/evaluation.cpp analysis/inverse_kinematics.cpp analysis/along_path.cpp
          analysis/check.cpp analysis/singularity_map.cpp
  DEPENDS control)

# The templates of templates/ are embedded in the generator (nothing reads them at run time).
set(pfgen_templates_header ${CMAKE_CURRENT_BINARY_DIR}/include/pfgen_templates.hpp)
add_custom_command(
  OUTPUT ${pfgen_templates_header}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${pfgen_templates_header}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/emit/templates.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/templates/controller.hpp.in
          ${PROJECT_SOURCE_DIR}/templates/controller.cpp.in
          ${PROJECT_SOURCE_DIR}/templates/controller_test.cpp.in
          ${PROJECT_SOURCE_DIR}/templates/test_runner_gtest.in
          ${PROJECT_SOURCE_DIR}/templates/test_runner_plain.in
          ${PROJECT_SOURCE_DIR}/templates/spline_path.inc
          ${CMAKE_CURRENT_SOURCE_DIR}/emit/templates.cmake
  COMMENT "Embedding templates/")
pfgen_stage(emit
  SOURCES ${pfgen_templates_header} emit/literals.cpp emit/code_block.cpp emit/mass_solve.cpp
          emit/emitted_derivatives.cpp emit/emit.cpp
  DEPENDS analysis)
target_include_directories(pfgen_emit PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include)
pfgen_stage(report SOURCES report/report.cpp DEPENDS analysis)
pfgen_stage(app
  SOURCES app/derivation_budget.cpp app/emission_check.cpp app/pipeline.cpp app/cli_output.cpp app/init_model.cpp app/cli.cpp
  DEPENDS emit report PRIVATE_LIBS CLI11::CLI11)
target_compile_definitions(pfgen_app PRIVATE PFGEN_VERSION="${PROJECT_VERSION}")

# Everything, for the tests, the fuzzer and the benchmarks.
add_library(pfgen_core INTERFACE)
target_link_libraries(pfgen_core INTERFACE pfgen_app)
add_library(pfgen::core ALIAS pfgen_core)

add_executable(pfgen app/main.cpp)
target_link_libraries(pfgen PRIVATE pfgen_app)
pfgen_set_warnings(pfgen)
