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

# dqpose_add_test_suite(NAME LIBS...): the executable NAME_tests from every .cpp file of the
# calling folder, linked with the test helpers, gtest_main and LIBS; its tests carry the ctest
# label NAME (`ctest -L NAME`, tools/dev.sh asan NAME).
function(dqpose_add_test_suite name)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_executable(${name}_tests ${_src})
  target_link_libraries(${name}_tests PRIVATE dqpose::test_support GTest::gtest_main ${ARGN} dqpose::warnings
                        dqpose::options)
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
