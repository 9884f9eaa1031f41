# The tutorial's firmware-style project (docs/tutorial.md): the five-bar's controller
# generated at build time from the model file, its self-test, and a closed-loop program.
cmake_minimum_required(VERSION 3.20)
project(five_bar_controller LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)

find_package(pfgen 0.1 CONFIG REQUIRED)
enable_testing()

set(MODEL ${CMAKE_CURRENT_SOURCE_DIR}/five_bar.toml CACHE FILEPATH "The model file")
pfgen_add_controller(five_bar_controller ${MODEL} NAME five_bar TESTS plain)

add_executable(closed_loop main.cpp)
target_link_libraries(closed_loop PRIVATE five_bar_controller pfgen::runtime)
add_test(NAME closed_loop COMMAND closed_loop)
