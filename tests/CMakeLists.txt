include(GoogleTest)

# Shared test helpers (central differences, quaternion matchers, paths to fixtures). The
# absolute paths go into test_paths.cpp alone (tests/support/test_paths.h), so that the other
# test objects do not depend on where the checkout is.
add_library(dqpose_test_paths STATIC ${PROJECT_SOURCE_DIR}/tests/support/test_paths.cpp)
target_include_directories(dqpose_test_paths PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(dqpose_test_paths PRIVATE
  DQPOSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DQPOSE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  DQPOSE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  DQPOSE_BINARY="$<TARGET_FILE:dqpose>")

add_library(dqpose_test_support INTERFACE)
add_library(dqpose::test_support ALIAS dqpose_test_support)
target_include_directories(dqpose_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(dqpose_test_support INTERFACE dqpose_test_paths dqpose::dq GTest::gtest GTest::gmock)

# Build time of the suites. CI builds everything from a clean clone on 2 cores, where these two
# cut the suites' compile time; .ci/run turns both on (developers, with a warm ccache, keep the
# defaults, which leave the compile commands and so their cache as they were):
# - DQPOSE_TEST_OPTIMIZATION (e.g. -O1): the optimization flag of the suites' own files in Release
#   builds; the libraries, dqpose and the benchmarks keep -O3. The suites' cost is the front end
#   and the optimizer on heavy template instantiations (the dq typed suites over groups x orders
#   x scalars), while they run in seconds. Sound: GCC's optimization level does not change
#   floating-point results here (no -ffast-math; -std=c++20 implies -ffp-contract=off; x86-64
#   SSE2 has no excess precision), so a test sees the numbers the -O3 library computes, and the
#   code under test in fusion/ and render/ is the Release library itself.
# - DQPOSE_TEST_PCH: gtest, gmock, Eigen and the common standard headers precompiled once per
#   suite. GCC's .gch files are not reproducible and ccache caches no compile that uses one
#   (without extra sloppiness), so it is for clean builds only.
set(DQPOSE_TEST_OPTIMIZATION "" CACHE STRING
    "Optimization flag of the gtest suites' own files in Release builds, e.g. -O1 (empty: the build type's)")
option(DQPOSE_TEST_PCH "Precompile gtest, gmock and Eigen once per test suite (clean builds; not with ccache)" OFF)

# dqpose_add_test_suite(NAME SOURCES FILE... LIBS LIB...): the executable NAME_tests from the
# listed .cpp files of the calling folder (every .cpp there must be listed: a file left out stops
# the configure step, cmake/DqposeSourceList.cmake), linked with the test helpers, gtest_main and
# the LIBS; its tests carry the ctest label NAME (`ctest -L NAME`, tools/dev.sh asan NAME).
function(dqpose_add_test_suite name)
  cmake_parse_arguments(PARSE_ARGV 1 _suite "" "" "SOURCES;LIBS")
  dqpose_check_source_list(*.cpp ${_suite_SOURCES})
  add_executable(${name}_tests ${_suite_SOURCES})
  target_link_libraries(${name}_tests PRIVATE dqpose::test_support GTest::gtest_main ${_suite_LIBS} dqpose::warnings
                        dqpose::options)
  if(DQPOSE_TEST_OPTIMIZATION)
    target_compile_options(${name}_tests PRIVATE $<$<CONFIG:Release>:${DQPOSE_TEST_OPTIMIZATION}>)
  endif()
  if(DQPOSE_TEST_PCH)
    target_precompile_headers(${name}_tests PRIVATE <gtest/gtest.h> <gmock/gmock.h> <Eigen/Core> <Eigen/Geometry>
                              <algorithm> <cmath> <limits> <random> <string> <vector>)
  endif()
  gtest_discover_tests(${name}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()


add_subdirectory(dq)
add_subdirectory(io)
add_subdirectory(fusion)
add_subdirectory(render)
add_subdirectory(cli)
add_subdirectory(plot)
add_subdirectory(install)
add_subdirectory(docs)
add_subdirectory(cluster)
add_subdirectory(bench)
