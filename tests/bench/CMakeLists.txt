# Benchmarks (Google Benchmark), run by `tools/dev.sh bench`, never by ctest.
# bench_<area>.cpp -> executable bench_<area>.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(_src IN LISTS _benches)
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE dqpose_test_paths dqpose::fusion dqpose::render benchmark::benchmark dqpose::options)
  target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endforeach()
