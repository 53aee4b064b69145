# A project that uses an installed dqpose: the install test (tests/install) configures it with
# CMAKE_PREFIX_PATH pointing at the prefix, after copying the README's example programs here.
cmake_minimum_required(VERSION 3.25)
project(dqpose_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(dqpose 0.1 REQUIRED)

add_executable(example_dq example_dq.cpp)
target_link_libraries(example_dq PRIVATE dqpose::dq)
add_executable(example_fusion example_fusion.cpp)
target_link_libraries(example_fusion PRIVATE dqpose::fusion)
add_executable(example_render example_render.cpp)
target_link_libraries(example_render PRIVATE dqpose::render)
add_executable(example_plot example_plot.cpp)
target_link_libraries(example_plot PRIVATE dqpose::plot)
