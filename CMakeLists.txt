cmake_minimum_required(VERSION 3.20)
project(pfgen VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Tests and warnings-as-errors are on by default only when pfgen is the top-level project;
# a project that adds pfgen as a subdirectory keeps its own build type.
set(pfgen_is_top_level OFF)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(pfgen_is_top_level ON)
endif()
if(pfgen_is_top_level AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(PFGEN_BUILD_TESTS "Build pfgen's tests" ${pfgen_is_top_level})
option(PFGEN_WERROR "Treat warnings as errors in pfgen's own targets" ${pfgen_is_top_level})

# The sanitizer and fuzzer flags come from the `sanitize` preset (CMAKE_CXX_FLAGS and the
# linker flags); these options only tell the build what it is: the suite leaves out the
# tests that interpose malloc, and PFGEN_FUZZ adds the libFuzzer target model_fuzzer.
option(PFGEN_SANITIZE "The build uses AddressSanitizer (set by the sanitize preset)" OFF)
if(PFGEN_SANITIZE)
  add_compile_definitions(PFGEN_SANITIZE=1)
endif()
option(PFGEN_FUZZ "Build the libFuzzer target (clang; see scripts/fuzz.sh)" OFF)
if(PFGEN_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "PFGEN_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(GINAC REQUIRED IMPORTED_TARGET ginac cln)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)

# The warning set of every target of our own.
set(PFGEN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# What the emitted code (and its self-test) is built with in the tests: ours, plus
# -Wdouble-promotion (a float variant must not compute in double unseen), always -Werror.
set(PFGEN_EMITTED_WARNINGS ${PFGEN_WARNINGS} -Wdouble-promotion -Werror)

# pfgen_set_warnings(TARGET)
function(pfgen_set_warnings target)
  target_compile_options(${target} PRIVATE ${PFGEN_WARNINGS})
  if(PFGEN_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

add_subdirectory(generator)
include(cmake/PfgenController.cmake)
add_subdirectory(runtime)
add_subdirectory(bench)

# `cmake --build build --target regenerate` rewrites generated/ from models/ (committed;
# a test fails when it is stale).
add_custom_target(regenerate
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/regenerate.sh $<TARGET_FILE:pfgen>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  DEPENDS pfgen
  COMMENT "Regenerating generated/ from models/")

if(PFGEN_FUZZ)
  add_executable(model_fuzzer tests/fuzz/model_fuzzer.cpp)
  set_target_properties(model_fuzzer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/fuzz)
  target_link_libraries(model_fuzzer PRIVATE pfgen_core)
  target_link_options(model_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
endif()

# ---- install and package: find_package(pfgen CONFIG) -------------------------------------
# bin/pfgen, bin/pfsim, include/pfgen/runtime/ (pfgen::runtime), share/pfgen/templates/ and
# lib/cmake/pfgen/ (targets pfgen::pfgen and pfgen::runtime, pfgen_add_controller).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS pfgen pfgen_runtime EXPORT pfgenTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS pfsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY runtime/include/pfgen DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# pfsim's plugins and pfgen_add_simulator: its headers, sources and the thesis' models with
# their scenarios (share/pfgen/models/, where `pfsim five_bar --list` finds them).
install(FILES runtime/pfsim/runner.hpp runtime/pfsim/scenario_loader.hpp runtime/pfsim/plugin.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pfgen/pfsim)
install(FILES generator/common/include/pfgen/common/json_writer.hpp
              generator/common/include/pfgen/common/folder_output.hpp
              generator/common/include/pfgen/common/child_process.hpp
              generator/common/include/pfgen/common/fnv1a.hpp
              generator/common/include/pfgen/common/text_safety.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pfgen/common)
install(FILES runtime/pfsim/pfsim_main.cpp runtime/pfsim/scenario_loader.cpp
              runtime/pfsim/outputs.cpp runtime/pfsim/plugin.cpp runtime/pfsim/monte_carlo.cpp
              generator/common/json_writer.cpp generator/common/folder_output.cpp
              generator/common/child_process.cpp generator/common/text_safety.cpp
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pfgen/pfsim)
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/pfgen/models)
set(pfgen_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/pfgen)
install(EXPORT pfgenTargets NAMESPACE pfgen:: DESTINATION ${pfgen_cmake_dir})
configure_package_config_file(cmake/pfgenConfig.cmake.in ${CMAKE_BINARY_DIR}/pfgenConfig.cmake
                              INSTALL_DESTINATION ${pfgen_cmake_dir}
                              PATH_VARS CMAKE_INSTALL_INCLUDEDIR CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/pfgenConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/pfgenConfig.cmake ${CMAKE_BINARY_DIR}/pfgenConfigVersion.cmake
              cmake/PfgenController.cmake cmake/PfgenSimulator.cmake
        DESTINATION ${pfgen_cmake_dir})

if(PFGEN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
