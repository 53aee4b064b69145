# Fuzz targets (option DQPOSE_FUZZ, off by default; tools/dev.sh fuzz builds them in build-fuzz
# with clang-16). With Clang they are libFuzzer programs (-fsanitize=fuzzer; the libraries get
# -fsanitize=fuzzer-no-link from the top-level CMakeLists.txt); with another compiler each is
# linked with replay_main.cpp, which runs the inputs it is given once (the regression corpus,
# under DQPOSE_SANITIZE in CI). ctest runs every target once over its corpus in
# tests/data/fuzz/<target>/ (label fuzz).
set(_dir ${CMAKE_CURRENT_SOURCE_DIR})
add_library(dqpose_fuzz_support STATIC ${_dir}/fuzz_support.cpp)
target_link_libraries(dqpose_fuzz_support PRIVATE dqpose::warnings dqpose::options)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(_engine_link -fsanitize=fuzzer)
  set(_engine_lib)
else()
  set(_engine_link)
  add_library(dqpose_fuzz_replay STATIC ${_dir}/replay_main.cpp)
  target_link_libraries(dqpose_fuzz_replay PRIVATE dqpose::warnings dqpose::options)
  set(_engine_lib dqpose_fuzz_replay)
endif()

# dqpose_fuzz_target(NAME LABEL LIBS...): LABEL is the suite whose code it fuzzes (io, cli, render), so
# that `ctest -L io` replays the io corpora with io_tests (tools/dev.sh asan io, CI).
function(dqpose_fuzz_target name label)
  add_executable(${name} ${_dir}/${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${_dir})
  target_link_libraries(${name} PRIVATE dqpose_fuzz_support ${_engine_lib} ${ARGN} dqpose::warnings dqpose::options)
  target_link_options(${name} PRIVATE ${_engine_link})
  add_test(NAME ${name}_corpus COMMAND ${name} -runs=0 ${PROJECT_SOURCE_DIR}/tests/data/fuzz/${name})
  set_tests_properties(${name}_corpus PROPERTIES LABELS "fuzz;${label}")
endfunction()

dqpose_fuzz_target(fuzz_pose_log io dqpose::io)
dqpose_fuzz_target(fuzz_imu_log io dqpose::io)
dqpose_fuzz_target(fuzz_timestamps io dqpose::io)
dqpose_fuzz_target(fuzz_calibration io dqpose::io)
dqpose_fuzz_target(fuzz_cli_numbers cli dqpose::io dqpose::cli_parse)
dqpose_fuzz_target(fuzz_mesh render dqpose::render)
dqpose_fuzz_target(fuzz_point_cloud render dqpose::render)
dqpose_fuzz_target(fuzz_image_output render dqpose::render)
add_dependencies(fuzz_image_output dqpose_render_oiio)

# `cmake --build . --target dqpose_fuzz` builds every fuzz target (tools/dev.sh fuzz).
set(_fuzz_targets fuzz_pose_log fuzz_imu_log fuzz_timestamps fuzz_calibration fuzz_cli_numbers fuzz_mesh
                  fuzz_point_cloud fuzz_image_output)
add_custom_target(dqpose_fuzz DEPENDS ${_fuzz_targets})
list(TRANSFORM _fuzz_targets APPEND .cpp OUTPUT_VARIABLE _fuzz_sources)
dqpose_check_source_list(*.cpp fuzz_support.cpp replay_main.cpp ${_fuzz_sources})
