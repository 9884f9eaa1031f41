# A user's project built against the installed pfgen package (tests/package_test.sh):
# find_package(pfgen CONFIG), a controller generated at build time from a model file (as a
# library of its own, and added to an executable that exists first), its self-test registered
# with CTest, and the runtime's integrator driving the closed loop.
cmake_minimum_required(VERSION 3.20)
project(pfgen_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)

find_package(pfgen 0.1 CONFIG REQUIRED)
enable_testing()

set(PFGEN_CONSUMER_MODEL "" CACHE FILEPATH "Model file of the controller")
pfgen_add_controller(puck_controller ${PFGEN_CONSUMER_MODEL} NAME puck_circle TESTS plain)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE puck_controller pfgen::runtime)
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
add_test(NAME consumer_closed_loop COMMAND consumer)

# The other form: a firmware executable that exists first gets the controller's sources.
add_executable(firmware main.cpp)
target_link_libraries(firmware PRIVATE pfgen::runtime)
target_compile_options(firmware PRIVATE -Wall -Wextra -Wpedantic -Werror)
pfgen_add_controller(firmware ${PFGEN_CONSUMER_MODEL} NAME puck_circle TESTS plain)
add_test(NAME firmware_closed_loop COMMAND firmware)

# A simulator of its own with the model built in (pfgen_add_simulator, installed).
pfgen_add_simulator(consumer_pfsim MODELS ${PFGEN_CONSUMER_MODEL})
add_test(NAME consumer_simulator
         COMMAND consumer_pfsim ${PFGEN_CONSUMER_MODEL} --scenario around
                 --scenarios ${CMAKE_CURRENT_SOURCE_DIR}/scenarios.toml --json)
set_tests_properties(consumer_simulator PROPERTIES PASS_REGULAR_EXPRESSION "\"ok\": true")
