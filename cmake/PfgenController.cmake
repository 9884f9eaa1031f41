# pfgen_add_controller(TARGET MODEL [SCALAR double|float] [TESTS gtest|plain] [NAME name])
#
# Generates the controller code of MODEL at build time (again whenever the model file, a file
# it names -- its URDF, its waypoint CSV -- or pfgen changes: pfgen writes a depfile) and builds
# it into TARGET (include "NAME.hpp"; NAME is the model's `name`, read from the model file at
# configure time; a NAME given that differs from it is an error):
# - TARGET does not exist yet: it becomes a static library of the controller, generated into
#   ${CMAKE_CURRENT_BINARY_DIR}/TARGET/; link it where the controller is used.
# - TARGET exists (add_executable(fw ...) first, say): the emitted code, compiled once as an
#   object library TARGET_NAME_objects with TARGET's compile options and definitions, and its
#   include folder are added to it, generated into ${CMAKE_CURRENT_BINARY_DIR}/TARGET_NAME/.
#   Several models can be added to one firmware target this way.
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
# The model's `name` (the top-level `name = "..."` line of the TOML) into VAR, or the file
# stem when no such line is found. The model is a configure dependency: renaming it
# reconfigures, so the expected output files follow.
function(pfgen_model_name model var)
  get_filename_component(model_path ${model} ABSOLUTE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${model_path})
  get_filename_component(stem ${model} NAME_WE)
  set(name ${stem})
  if(EXISTS ${model_path})
    # The top-level `name = "..."` (or '...'): the first such line before any [table].
    file(STRINGS ${model_path} lines)
    foreach(line IN LISTS lines)
      if(line MATCHES "^[ \t]*\\[")
        break()
      endif()
      if(line MATCHES "^[ \t]*[\"']?name[\"']?[ \t]*=[ \t]*[\"']([A-Za-z_][A-Za-z0-9_]*)[\"']")
        set(name ${CMAKE_MATCH_1})
        break()
      endif()
    endforeach()
  endif()
  set(${var} ${name} PARENT_SCOPE)
endfunction()

# NAME, when given, must be the model's.
function(pfgen_resolve_name model given var)
  pfgen_model_name(${model} name)
  if(given AND NOT given STREQUAL name)
    message(FATAL_ERROR "pfgen: NAME ${given} is not the name of the model ${model}, which is "
                        "\"${name}\" (its `name` key): leave NAME out or give NAME ${name}")
  endif()
  set(${var} ${name} PARENT_SCOPE)
endfunction()

function(pfgen_generate model dir)
  cmake_parse_arguments(ARG "" "SCALAR;TESTS;NAME" "" ${ARGN})
  if(NOT ARG_SCALAR)
    set(ARG_SCALAR double)
  endif()
  get_filename_component(model_path ${model} ABSOLUTE)
  pfgen_resolve_name(${model} "${ARG_NAME}" ARG_NAME)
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
  # The depfile lists the files the model names (URDF, CSV) beside the model itself.
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${generator} generate ${model_path} -o ${dir} --scalar ${ARG_SCALAR} ${test_option}
            --depfile ${dir}.d -q
    DEPENDS ${generator_dependency} ${model_path}
    DEPFILE ${dir}.d
    COMMENT "pfgen generate ${ARG_NAME} (${ARG_SCALAR})"
    VERBATIM)
endfunction()

function(pfgen_add_controller target model)
  cmake_parse_arguments(ARG "" "SCALAR;TESTS;NAME" "" ${ARGN})
  pfgen_resolve_name(${model} "${ARG_NAME}" ARG_NAME)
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
    # Compiled once, with TARGET's options (a firmware's -mcpu=...), for TARGET and the
    # self-test alike.
    set(objects ${target}_${ARG_NAME}_objects)
    add_library(${objects} OBJECT ${sources})
    target_include_directories(${objects} PUBLIC ${dir})
    target_compile_features(${objects} PUBLIC cxx_std_17)
    target_compile_options(${objects} PRIVATE $<TARGET_PROPERTY:${target},COMPILE_OPTIONS>)
    target_compile_definitions(${objects} PRIVATE $<TARGET_PROPERTY:${target},COMPILE_DEFINITIONS>)
    target_sources(${target} PRIVATE $<TARGET_OBJECTS:${objects}>)
    target_include_directories(${target} PUBLIC ${dir})
    set(test_sources ${dir}/${ARG_NAME}_test.cpp $<TARGET_OBJECTS:${objects}>)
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
