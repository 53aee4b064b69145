# plot_tests: the data tables of `dqpose plot` against known trajectories, the gnuplot script,
# and a PNG made by gnuplot (skipped with a message when gnuplot is not installed).
set(_dir ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB _src CONFIGURE_DEPENDS ${_dir}/*.cpp)
if(_src)
  add_executable(plot_tests ${_src})
  target_link_libraries(plot_tests PRIVATE dqpose::test_support GTest::gtest_main dqpose::plot dqpose::warnings dqpose::options)
  gtest_discover_tests(plot_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS plot)
endif()
