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
pfgen_add_test(canonical_print_test canonical_print_test.cpp)
pfgen_add_test(cli_test cli_test.cpp)
