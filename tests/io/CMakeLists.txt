# io_tests: the log readers and writers and the output-file writer; links dqpose::io alone (no
# Ceres), which keeps that target honest about its dependencies.
set(_dir ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB _src CONFIGURE_DEPENDS ${_dir}/*.cpp)
if(_src)
  add_executable(io_tests ${_src})
  target_link_libraries(io_tests PRIVATE dqpose::test_support GTest::gtest_main dqpose::io dqpose::warnings dqpose::options)
  gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS io)
endif()
