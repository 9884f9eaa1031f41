# pfgen_add_controller(TARGET MODEL [SCALAR double|float] [TESTS gtest|plain] [NAME name])
#
# Generates the controller code of MODEL at build time (again whenever the model file or
# pfgen changes) and builds it into TARGET (include "NAME.hpp"; NAME is the model's `name`,
# by default the file stem):
# - TARGET does not exist yet: it becomes a static library of the controller, generated into
#   ${CMAKE_CURRENT_BINARY_DIR}/TARGET/; link it where the controller is used.
# - TARGET exists (add_executable(fw ...) first, say): the emitted sources and their include
#   folder are added to it, generated into ${CMAKE_CURRENT_BINARY_DIR}/TARGET_NAME/. Several
#   models can be added to one firmware target this way.
# With TESTS, also builds the emitted self-test (TARGET_test for a new library,
# TARGET_NAME_test for an existing target) and registers it with CTest: `gtest` links
# GoogleTest (find_package(GTest) must have found it), `plain` needs nothing.
#
# The generator is ${PFGEN_EXECUTABLE} if set, else pfgen::pfgen (find_package(pfgen)), else
# the `pfgen` target when pfgen is built in the same project.
# pfgen_generate(MODEL DIR [SCALAR double|float] [TESTS gtest|plain] [NAME name])
#
# The one way to emit a model's code at build time: a custom command that writes
# DIR/NAME.hpp, DIR/NAME.cpp (and DIR/NAME_test.cpp with TESTS), run again whenever the model
# file or the generator changes. MODEL is relative to the current source folder. NAME is the
# model's `name`, by default the file stem. The generator is ${PFGEN_EXECUTABLE} if set, else
# pfgen::pfgen (find_package(pfgen)), else the `pfgen` target when pfgen is built in the
# same project.
function(pfgen_generate model dir)
  cmake_parse_arguments(ARG "" "SCALAR;TESTS;NAME" "" ${ARGN})
  if(NOT ARG_SCALAR)
    set(ARG_SCALAR double)
  endif()
  get_filename_component(model_path ${model} ABSOLUTE)
  if(NOT ARG_NAME)
    get_filename_component(ARG_NAME ${model} NAME_WE)
  endif()
  if(PFGEN_EXECUTABLE)
    set(generator ${PFGEN_EXECUTABLE})
    set(generator_dependency ${PFGEN_EXECUTABLE})
  elseif(TARGET pfgen::pfgen)  # find_package(pfgen): the installed generator
    set(generator $<TARGET_FILE:pfgen::pfgen>)
    set(generator_dependency ${generator})
  elseif(TARGET pfgen)  # pfgen built in the same project
    set(generator $<TARGET_FILE:pfgen>)
    set(generator_dependency pfgen)
  else()
    message(FATAL_ERROR "pfgen_generate: set PFGEN_EXECUTABLE or build the pfgen target")
  endif()
  set(outputs ${dir}/${ARG_NAME}.hpp ${dir}/${ARG_NAME}.cpp)
  set(test_option "")
  if(ARG_TESTS)
    if(NOT ARG_TESTS MATCHES "^(gtest|plain)$")
      message(FATAL_ERROR "pfgen_generate: TESTS must be gtest or plain, not ${ARG_TESTS}")
    endif()
    list(APPEND outputs ${dir}/${ARG_NAME}_test.cpp)
    set(test_option --tests=${ARG_TESTS})
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${generator} generate ${model_path} -o ${dir} --scalar ${ARG_SCALAR} ${test_option} -q
    DEPENDS ${generator_dependency} ${model_path}
    COMMENT "pfgen generate ${ARG_NAME} (${ARG_SCALAR})"
    VERBATIM)
endfunction()

function(pfgen_add_controller target model)
  cmake_parse_arguments(ARG "" "SCALAR;TESTS;NAME" "" ${ARGN})
  if(NOT ARG_NAME)
    get_filename_component(ARG_NAME ${model} NAME_WE)
  endif()
  if(TARGET ${target})
    # Beside an executable named TARGET, a folder TARGET/ could not exist.
    set(dir ${CMAKE_CURRENT_BINARY_DIR}/${target}_${ARG_NAME})
    set(test_target ${target}_${ARG_NAME}_test)
  else()
    set(dir ${CMAKE_CURRENT_BINARY_DIR}/${target})
    set(test_target ${target}_test)
  endif()
  set(sources ${dir}/${ARG_NAME}.cpp ${dir}/${ARG_NAME}.hpp)
  pfgen_generate(${model} ${dir} ${ARGN} NAME ${ARG_NAME})
  if(TARGET ${target})
    target_sources(${target} PRIVATE ${sources})
    target_include_directories(${target} PUBLIC ${dir})
    # The self-test builds the controller's sources itself: TARGET may be an executable.
    set(test_sources ${dir}/${ARG_NAME}_test.cpp ${sources})
    set(test_links "")
  else()
    add_library(${target} STATIC ${sources})
    target_include_directories(${target} PUBLIC ${dir})
    set(test_sources ${dir}/${ARG_NAME}_test.cpp)
    set(test_links ${target})
  endif()
  target_compile_features(${target} PUBLIC cxx_std_17)
  if(ARG_TESTS)
    add_executable(${test_target} ${test_sources})
    target_include_directories(${test_target} PRIVATE ${dir})
    target_compile_features(${test_target} PRIVATE cxx_std_17)
    if(test_links)
      target_link_libraries(${test_target} PRIVATE ${test_links})
    endif()
    if(ARG_TESTS STREQUAL "gtest")
      target_link_libraries(${test_target} PRIVATE GTest::gtest_main)
    endif()
    add_test(NAME ${test_target}_self_test COMMAND ${test_target})
  endif()
endfunction()
