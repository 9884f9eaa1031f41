find_package(GTest REQUIRED)
include(GoogleTest)

add_library(pfgen_test_support STATIC support/test_support.cpp)
target_include_directories(pfgen_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(pfgen_test_support PUBLIC pfgen_core GTest::gtest)
target_compile_definitions(pfgen_test_support PUBLIC PFGEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     PFGEN_BINARY="$<TARGET_FILE:pfgen>")
pfgen_set_warnings(pfgen_test_support)

# pfgen_add_test(NAME SOURCE): one GoogleTest executable, run from the source tree so that
# model paths (and so diagnostics) are relative: tests/bad_models/x.toml:3:5: error: ...
function(pfgen_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE pfgen_test_support GTest::gtest_main)
  pfgen_set_warnings(${name})
  add_dependencies(${name} pfgen)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_MODE PRE_TEST)
endfunction()

pfgen_add_test(expression_parser_test expression_parser_test.cpp)
pfgen_add_test(model_loader_test model_loader_test.cpp)
pfgen_add_test(mechanics_test mechanics_test.cpp)
pfgen_add_test(control_test control_test.cpp)
pfgen_add_test(conditions_test conditions_test.cpp)
pfgen_add_test(set_test set_test.cpp)
pfgen_add_test(canonical_print_test canonical_print_test.cpp)
pfgen_add_test(cli_test cli_test.cpp)
pfgen_add_test(robustness_test robustness_test.cpp)
pfgen_add_test(report_test report_test.cpp)
pfgen_add_test(exact_double_test exact_double_test.cpp)
pfgen_add_test(text_safety_test text_safety_test.cpp)
pfgen_add_test(layering_test layering_test.cpp)
pfgen_add_test(path_test path_test.cpp)
target_link_libraries(path_test PRIVATE fmt::fmt)

# Robots from URDF against Orocos KDL (a test-only dependency, as is urdfdom's use here).
pkg_check_modules(KDL REQUIRED IMPORTED_TARGET orocos-kdl)
pfgen_add_test(robot_kdl_test robot_kdl_test.cpp)
target_link_libraries(robot_kdl_test PRIVATE PkgConfig::KDL PkgConfig::URDFDOM pfgen_generated_double)

# ---- emitted code ------------------------------------------------------------------------
# The models of models/, whose emitted code is committed in generated/.
set(PFGEN_MODELS five_bar five_bar_waypoints flexible_five_bar flexible_five_bar_computed pendubot_line puck_circle puck_one_force_circle
                 puck_one_force_line puck_rotation_line spatial_arm_sphere three_link_arm three_link_arm_seam)
# The corrupted-copy test recompiles a model once per emitted function: the small models.
set(pfgen_model_files)
foreach(model ${PFGEN_MODELS})
  list(APPEND pfgen_model_files models/${model}.toml)
endforeach()
# The UR5 and the Panda from their URDFs (half a megabyte and a megabyte of straight-line
# code) only in the Release suite: the sanitized build would spend minutes compiling
# arithmetic that ASan has nothing to say about (tests/emitted/emitted_models.hpp).
set(pfgen_large_models)
if(NOT PFGEN_SANITIZE)
  set(pfgen_large_models ur5_circle ur5_seam ur5_table panda_line)
  list(APPEND PFGEN_MODELS ${pfgen_large_models})
endif()

set(pfgen_generated_sources)
set(pfgen_generated_dirs)
foreach(model ${PFGEN_MODELS})
  list(APPEND pfgen_generated_sources ${PROJECT_SOURCE_DIR}/generated/${model}/${model}.cpp)
  list(APPEND pfgen_generated_dirs ${PROJECT_SOURCE_DIR}/generated/${model})
endforeach()
# The emitted code compiles with our strictest warnings as part of the test binaries.
add_library(pfgen_generated_double STATIC ${pfgen_generated_sources})
target_include_directories(pfgen_generated_double PUBLIC ${pfgen_generated_dirs})
target_compile_options(pfgen_generated_double PRIVATE ${PFGEN_EMITTED_WARNINGS})

# The emitted API of a waypoint path on the committed five-bar code.
pfgen_add_test(waypoint_emitted_test waypoint_emitted_test.cpp)
target_link_libraries(waypoint_emitted_test PRIVATE pfgen_generated_double)

# Models outside models/, generated at build time and checked the same way: the benchmark's
# chains at N = 3 and 6, the 4-link chain given by its equations of motion (no C), and an
# arm whose input matrix depends on q.
set(pfgen_build_time_sources)
set(pfgen_build_time_dirs)
set(pfgen_build_time_files bench/models/chain3.toml bench/models/chain6.toml
                           tests/models/chain4_equations.toml tests/models/tip_force_arm.toml)
foreach(file ${pfgen_build_time_files})
  get_filename_component(model ${file} NAME_WE)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/generated_build_time/${model})
  pfgen_generate(${PROJECT_SOURCE_DIR}/${file} ${dir})
  list(APPEND pfgen_build_time_sources ${dir}/${model}.cpp)
  list(APPEND pfgen_build_time_dirs ${dir})
endforeach()
add_library(pfgen_generated_build_time STATIC ${pfgen_build_time_sources})
target_include_directories(pfgen_generated_build_time PUBLIC ${pfgen_build_time_dirs})
target_compile_options(pfgen_generated_build_time PRIVATE ${PFGEN_EMITTED_WARNINGS})

pfgen_add_test(generated_code_test generated_code_test.cpp)
target_include_directories(generated_code_test PRIVATE emitted)
pfgen_add_test(oracle_test oracle_test.cpp)
target_include_directories(oracle_test PRIVATE emitted)
target_link_libraries(oracle_test PRIVATE pfgen_generated_double pfgen_generated_build_time)
target_link_libraries(generated_code_test PRIVATE pfgen_generated_double pfgen_generated_build_time)

# Every shipped URDF through init, check, generate and the emitted self-test (compiles robot
# controllers: the Release suite only, as the robots' committed code).
if(NOT PFGEN_SANITIZE)
  pfgen_add_test(robot_sweep_test robot_sweep_test.cpp)
endif()

# The allocation guard interposes malloc, which AddressSanitizer owns: only without it.
if(NOT PFGEN_SANITIZE)
  pfgen_add_test(allocation_test allocation_test.cpp)
  target_include_directories(allocation_test PRIVATE emitted)
  target_link_libraries(allocation_test PRIVATE pfgen_generated_double)
endif()

# ---- metamorphic rewrites (issue 30) ----------------------------------------------------------
# Every model rewritten with the same meaning (tests/metamorphic/rewrite_model.py: parameters as
# expressions of the first, every name prefixed, sums reordered with a zero added) is
# generated at build time; tests/metamorphic_test.cpp compares every emitted function of both
# at random states and generates each rewrite once more, byte for byte. The robots (whose
# parameters come from their URDF) take the three rewrites at once.
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)  # tomllib
set(pfgen_metamorphic_dir ${CMAKE_CURRENT_BINARY_DIR}/metamorphic)
set(pfgen_metamorphic_sources)
set(pfgen_metamorphic_dirs)
set(pfgen_metamorphic_includes "")
set(pfgen_metamorphic_pairs "")
set(pfgen_metamorphic_files "")
set(pfgen_metamorphic_models ${pfgen_model_files} ${pfgen_build_time_files})
foreach(model ${pfgen_large_models})
  list(APPEND pfgen_metamorphic_models models/${model}.toml)
endforeach()
# Test models whose originals are generated here as well (the others' are in generated/ or
# generated_build_time/).
set(pfgen_metamorphic_test_models acrobot derived_rod five_bar_circle64 limited_arm puck_outline
                                  puck_s_curve spatial_arm spatial_arm_plane two_link_ellipse
                                  two_link_line two_link_partial_line)
foreach(model ${pfgen_metamorphic_test_models})
  list(APPEND pfgen_metamorphic_models tests/models/${model}.toml)
  pfgen_generate(${PROJECT_SOURCE_DIR}/tests/models/${model}.toml ${pfgen_metamorphic_dir}/${model})
  list(APPEND pfgen_metamorphic_sources ${pfgen_metamorphic_dir}/${model}/${model}.cpp)
  list(APPEND pfgen_metamorphic_dirs ${pfgen_metamorphic_dir}/${model})
  string(APPEND pfgen_metamorphic_includes "#include \"${model}.hpp\"\n")
endforeach()
foreach(file ${pfgen_metamorphic_models})
  get_filename_component(model ${file} NAME_WE)
  set(variants derived renamed reordered)
  if(model IN_LIST pfgen_large_models)
    set(variants all)
  endif()
  foreach(variant ${variants})
    set(name ${model}_${variant})
    set(toml ${pfgen_metamorphic_dir}/${name}.toml)
    add_custom_command(
      OUTPUT ${toml}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/metamorphic/rewrite_model.py ${variant}
              ${PROJECT_SOURCE_DIR}/${file} ${toml}
      DEPENDS ${PROJECT_SOURCE_DIR}/${file} ${CMAKE_CURRENT_SOURCE_DIR}/metamorphic/rewrite_model.py
      COMMENT "metamorphic rewrite ${name}"
      VERBATIM)
    pfgen_generate(${toml} ${pfgen_metamorphic_dir}/${name})
    list(APPEND pfgen_metamorphic_sources ${pfgen_metamorphic_dir}/${name}/${name}.cpp)
    list(APPEND pfgen_metamorphic_dirs ${pfgen_metamorphic_dir}/${name})
    string(APPEND pfgen_metamorphic_includes "#include \"${name}.hpp\"\n")
    string(APPEND pfgen_metamorphic_pairs
           "      {PFGEN_EMITTED_FROM(${model}, S, \"${file}\"), PFGEN_EMITTED_FROM(${name}, S, \"${toml}\")},\n")
  endforeach()
endforeach()
configure_file(metamorphic/metamorphic_models.hpp.in ${pfgen_metamorphic_dir}/metamorphic_models.hpp @ONLY)
add_library(pfgen_generated_metamorphic STATIC ${pfgen_metamorphic_sources})
target_include_directories(pfgen_generated_metamorphic PUBLIC ${pfgen_metamorphic_dirs} ${pfgen_metamorphic_dir})
target_compile_options(pfgen_generated_metamorphic PRIVATE ${PFGEN_EMITTED_WARNINGS})
pfgen_add_test(metamorphic_test metamorphic_test.cpp)
target_include_directories(metamorphic_test PRIVATE emitted)
target_link_libraries(metamorphic_test PRIVATE pfgen_generated_metamorphic pfgen_generated_double
                                               pfgen_generated_build_time)

# The float variants are generated at build time (pfgen generate --scalar float).
set(pfgen_float_sources)
set(pfgen_float_dirs)
# The models of models/ and the build-time models above.
set(pfgen_float_files)
# (The robots' float code adds a minute of compiling to what their double code checks.)
foreach(model ${PFGEN_MODELS})
  if(NOT model IN_LIST pfgen_large_models)
    list(APPEND pfgen_float_files models/${model}.toml)
  endif()
endforeach()
list(APPEND pfgen_float_files bench/models/chain3.toml bench/models/chain6.toml
            tests/models/chain4_equations.toml tests/models/tip_force_arm.toml)
foreach(file ${pfgen_float_files})
  get_filename_component(model ${file} NAME_WE)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/generated_float/${model})
  pfgen_generate(${PROJECT_SOURCE_DIR}/${file} ${dir} SCALAR float)
  list(APPEND pfgen_float_sources ${dir}/${model}.cpp)
  list(APPEND pfgen_float_dirs ${dir})
endforeach()
add_library(pfgen_generated_float STATIC ${pfgen_float_sources})
target_include_directories(pfgen_generated_float PUBLIC ${pfgen_float_dirs})
target_compile_options(pfgen_generated_float PRIVATE ${PFGEN_EMITTED_WARNINGS})
pfgen_add_test(generated_float_test generated_float_test.cpp)
target_include_directories(generated_float_test PRIVATE emitted)
target_link_libraries(generated_float_test PRIVATE pfgen_generated_float)
target_compile_definitions(generated_float_test PRIVATE PFGEN_EMITTED_FLOAT=1)

# Issue 14's reproductions; it calls the committed five_bar code's path functions.
pfgen_add_test(hardening_test hardening_test.cpp)
target_link_libraries(hardening_test PRIVATE pfgen_generated_double)

pfgen_add_test(ir_test ir_test.cpp)
pfgen_add_test(ir_derivative_test ir_derivative_test.cpp)
pfgen_add_test(emission_test emission_test.cpp)
pfgen_add_test(emission_check_test emission_check_test.cpp)

# Every emitted model compiles for the host with -fno-exceptions -fno-rtti and for a
# Cortex-M4 with the ARM toolchain, and references no allocation or exception symbols.
string(JOIN " " pfgen_emitted_flags ${PFGEN_EMITTED_WARNINGS})
add_test(NAME emitted_code_builds_for_host_and_cortex_m4
         COMMAND ${PROJECT_SOURCE_DIR}/tests/compile_emitted.sh ${CMAKE_CURRENT_BINARY_DIR}/compile_emitted
                 ${pfgen_emitted_flags}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# ---- runtime and closed loop ---------------------------------------------------------------
pfgen_add_test(runtime_test runtime_test.cpp)
target_link_libraries(runtime_test PRIVATE pfgen_generated_double pfsim_support)
pfgen_add_test(closed_loop_test closed_loop_test.cpp)
target_link_libraries(closed_loop_test PRIVATE pfgen_generated_double pfsim_support)
add_dependencies(closed_loop_test pfsim)
target_compile_definitions(closed_loop_test PRIVATE PFSIM_BINARY="$<TARGET_FILE:pfsim>")
# Sets of dimension 2 in closed loop (the sphere's and the UR5 table's emitted code).
pfgen_add_test(set_closed_loop_test set_closed_loop_test.cpp)
target_link_libraries(set_closed_loop_test PRIVATE pfgen_generated_double pfsim_support)
pfgen_add_test(pfsim_test pfsim_test.cpp)
target_link_libraries(pfsim_test PRIVATE pfgen_generated_double pfsim_support)
add_dependencies(pfsim_test pfsim pfgen)
target_compile_definitions(pfsim_test PRIVATE PFSIM_BINARY="$<TARGET_FILE:pfsim>")
pfgen_add_test(beam_modes_test beam_modes_test.cpp)

# ---- emitted self-tests (pfgen generate --tests) ---------------------------------------------
# Every model's self-test in both variants, built with the controller's own strict flags, and
# a corrupted copy of each that must fail (tests/corrupt_emitted.sh).
foreach(model ${PFGEN_MODELS})
  set(variants gtest plain)
  if(model IN_LIST pfgen_large_models)
    set(variants plain)  # the same checks; the robots' code is compiled once for them
  endif()
  foreach(variant ${variants})
    pfgen_add_controller(self_${variant}_${model} ${PROJECT_SOURCE_DIR}/models/${model}.toml
                         TESTS ${variant})
    target_compile_options(self_${variant}_${model} PRIVATE ${PFGEN_EMITTED_WARNINGS})
    target_compile_options(self_${variant}_${model}_test PRIVATE ${PFGEN_EMITTED_WARNINGS})
  endforeach()
endforeach()
# Issue 20.3: the self-test finds its path states from where check reached the path, seeded
# at full stretch (two_link_ellipse) or with the path's begin out of reach
# (two_link_partial_line).
# And sets of dimension 2: a plane whose (3.26) fails along a line of it, a tilted plane.
# And a stiff spring (k = 1e9 N/m on 1 kg): generated (its pre-write check once refused it), and its
# self-test passes (issue 30).
foreach(model two_link_ellipse two_link_partial_line spatial_arm_plane spatial_arm_tilted_plane
              stiff_spring)
  pfgen_add_controller(self_plain_${model} ${PROJECT_SOURCE_DIR}/tests/models/${model}.toml
                       TESTS plain)
  target_compile_options(self_plain_${model} PRIVATE ${PFGEN_EMITTED_WARNINGS})
  target_compile_options(self_plain_${model}_test PRIVATE ${PFGEN_EMITTED_WARNINGS})
endforeach()
pfgen_add_controller(self_plain_float_flexible_five_bar ${PROJECT_SOURCE_DIR}/models/flexible_five_bar.toml
                     SCALAR float TESTS plain)
# Issue 30.3: float controllers of waypoint paths (open and closed, planar and in space) pass
# their self-tests on every seed, not only the default one.
set(pfgen_float_waypoint_models models/five_bar_waypoints.toml models/three_link_arm_seam.toml)
if(NOT PFGEN_SANITIZE)
  list(APPEND pfgen_float_waypoint_models models/ur5_seam.toml tests/models/ur5_rounded_rectangle.toml)
endif()
foreach(file ${pfgen_float_waypoint_models})
  get_filename_component(model ${file} NAME_WE)
  pfgen_add_controller(seeds_float_${model} ${PROJECT_SOURCE_DIR}/${file} SCALAR float TESTS plain)
  add_test(NAME float_self_test_of_${model}_passes_on_40_seeds
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_seeds.sh $<TARGET_FILE:seeds_float_${model}_test> 1 40)
endforeach()
add_test(NAME emitted_self_tests_fail_on_corrupted_code
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/corrupt_emitted.sh $<TARGET_FILE:pfgen> ${pfgen_model_files}
                 tests/models/acrobot.toml tests/models/spatial_arm.toml bench/models/chain3.toml
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The installed package, used by a consumer project (find_package(pfgen CONFIG)).
add_test(NAME installed_package_builds_a_consumer_project
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${CMAKE_BINARY_DIR}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
