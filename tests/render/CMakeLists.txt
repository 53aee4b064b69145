# render_tests: golden images (of the renderer, of every interpolation method, of a fused
# trajectory), geometric checks that need no reference, loaders, bad input.
# DQPOSE_UPDATE_GOLDEN=1 regenerates tests/data/golden/*.png; failures write the render and a
# diff image to ${CMAKE_CURRENT_BINARY_DIR}/golden_out.
dqpose_add_test_suite(render
  SOURCES
    golden_compare.cpp
    interpolation_scenes.cpp
    test_bad_input.cpp
    test_camera.cpp
    test_framing.cpp
    test_geometric.cpp
    test_golden.cpp
    test_golden_fused.cpp
    test_golden_interpolation.cpp
    test_image_annotation.cpp
    test_image_output.cpp
    test_loaders.cpp
    test_render_stages.cpp
    test_sampler.cpp
    test_sphere_view.cpp
    test_strobe.cpp
  LIBS dqpose::render OpenImageIO::OpenImageIO TBB::tbb)
target_compile_definitions(render_tests PRIVATE DQPOSE_RENDER_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/golden_out")
# The fused golden images run `dqpose fuse` and `dqpose render` (test_golden_fused.cpp).
add_dependencies(render_tests dqpose)
