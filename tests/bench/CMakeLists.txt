# Benchmarks (Google Benchmark), run by `tools/dev.sh bench`, never by ctest.
# bench_<area>.cpp -> executable bench_<area>; a new benchmark is added to this list.
set(DQPOSE_BENCHMARKS
    bench_calib_init
    bench_calib_refine
    bench_dq_bspline
    bench_dq_rotation
    bench_dq_screw
    bench_fusion_accuracy
    bench_fusion_speed
    bench_interp
    bench_interp_accuracy
    bench_io
    bench_render)
list(TRANSFORM DQPOSE_BENCHMARKS APPEND .cpp OUTPUT_VARIABLE _bench_sources)
dqpose_check_source_list(*.cpp ${_bench_sources})
foreach(_name IN LISTS DQPOSE_BENCHMARKS)
  add_executable(${_name} ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.cpp)
  target_link_libraries(${_name} PRIVATE dqpose_test_paths dqpose::fusion dqpose::render benchmark::benchmark dqpose::options)
  target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endforeach()
