# A firmware project whose controller comes from a model that names a waypoint CSV, in a file
# whose stem is not the model's name (tests/package_test.sh): editing the CSV regenerates the
# controller (pfgen's depfile), the name is read from the model, and the controller's code is
# compiled once for the firmware and its self-test.
cmake_minimum_required(VERSION 3.20)
project(pfgen_consumer_stale LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)

find_package(pfgen 0.1 CONFIG REQUIRED)
enable_testing()

set(PFGEN_STALE_MODEL "" CACHE FILEPATH "Model file (names a CSV beside it)")
set(PFGEN_STALE_NAME "" CACHE STRING "NAME to pass (empty: none)")
add_executable(firmware main.cpp)
if(PFGEN_STALE_NAME)
  pfgen_add_controller(firmware ${PFGEN_STALE_MODEL} TESTS plain NAME ${PFGEN_STALE_NAME})
else()
  pfgen_add_controller(firmware ${PFGEN_STALE_MODEL} TESTS plain)
endif()
