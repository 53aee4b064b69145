# render_tests: golden images (of the renderer, of every interpolation method, of a fused
# trajectory), geometric checks that need no reference, loaders, bad input.
# DQPOSE_UPDATE_GOLDEN=1 regenerates tests/data/golden/*.png; failures write the render and a
# diff image to ${CMAKE_CURRENT_BINARY_DIR}/golden_out.
set(_dir ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB _src CONFIGURE_DEPENDS ${_dir}/*.cpp)
if(_src)
  add_executable(render_tests ${_src})
  target_link_libraries(render_tests PRIVATE dqpose::test_support GTest::gtest_main dqpose::render
                        OpenImageIO::OpenImageIO TBB::tbb dqpose::warnings dqpose::options)
  target_compile_definitions(render_tests PRIVATE DQPOSE_RENDER_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/golden_out")
  # The fused golden images run `dqpose fuse` and `dqpose render` (test_golden_fused.cpp).
  add_dependencies(render_tests dqpose)
  gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS render)
endif()
