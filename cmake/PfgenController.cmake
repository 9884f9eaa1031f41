# pfgen_add_controller(TARGET MODEL [SCALAR double|float] [TESTS gtest|plain] [NAME name])
#
# Generates the controller code of MODEL at build time (again whenever the model file or
# pfgen changes) into ${CMAKE_CURRENT_BINARY_DIR}/TARGET/ and builds it as the static
# library TARGET (include "NAME.hpp"; NAME is the model's `name`, by default the file stem).
# With TESTS, also builds the emitted self-test as TARGET_test and registers it with CTest:
# `gtest` links GoogleTest (find_package(GTest) must have found it), `plain` needs nothing.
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
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/${target})
  pfgen_generate(${model} ${dir} ${ARGN} NAME ${ARG_NAME})
  add_library(${target} STATIC ${dir}/${ARG_NAME}.cpp ${dir}/${ARG_NAME}.hpp)
  target_include_directories(${target} PUBLIC ${dir})
  target_compile_features(${target} PUBLIC cxx_std_17)
  if(ARG_TESTS)
    add_executable(${target}_test ${dir}/${ARG_NAME}_test.cpp)
    target_link_libraries(${target}_test PRIVATE ${target})
    if(ARG_TESTS STREQUAL "gtest")
      target_link_libraries(${target}_test PRIVATE GTest::gtest_main)
    endif()
    add_test(NAME ${target}_self_test COMMAND ${target}_test)
  endif()
endfunction()
